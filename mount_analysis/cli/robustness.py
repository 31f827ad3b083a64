"""
The ``mount-analysis robustness`` command: a tolerance study of one design.

``mount-analysis robustness CONFIG --tolerance 0.1 (--corners | --samples N) [--seed S]
[--per-mount] [--position-tolerance M] [--angle-tolerance DEG] [--damping-tolerance F]
[--distribution uniform|normal] [--json] [--plot FILE.png] [--dask ADDRESS|local]
[--chunk-size N] [--quiet]``. See :mod:`mount_analysis.studies.tolerance` for the tolerance box,
the sampling and what counts as a failed design.
"""

from __future__ import annotations

import argparse
from mount_analysis.cli.common import fraction, non_negative_float, non_negative_int
from mount_analysis.cli.common import positive_int
from mount_analysis.cli.common import add_config_argument, add_json_argument, EXIT_OK
from mount_analysis.cli.common import print_json, print_warnings
from mount_analysis.output.summaries import robustness_text
from mount_analysis.params import load_configuration, ParameterError
from mount_analysis.studies.tolerance import DEFAULT_CHUNK_SIZE, DISTRIBUTIONS
from mount_analysis.studies.statistics import robustness_document
from mount_analysis.studies.tolerance import make_plan, run_study, Tolerances

HELP = 'tolerance study (corners or Monte Carlo) of the modes and the TRA'


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``robustness`` to its sub-parser ``parser``."""
    add_config_argument(parser)
    parser.add_argument('--tolerance', type=fraction, required=True, metavar='F',
                        help='relative stiffness tolerance, e.g. 0.1 for +-10 %% on every '
                             'k_a, k_b, k_c of every mount')
    method = parser.add_mutually_exclusive_group(required=True)
    method.add_argument('--corners', action='store_true',
                        help='every corner of the tolerance box (2^factors designs)')
    method.add_argument('--samples', type=positive_int, metavar='N',
                        help='Monte Carlo study of N random designs')
    parser.add_argument('--seed', type=non_negative_int, metavar='S',
                        help='Monte Carlo seed (default: random, reported in the output)')
    parser.add_argument('--distribution', choices=DISTRIBUTIONS, default='uniform',
                        help='Monte Carlo: uniform in the box (default) or normal with '
                             'sigma = tolerance / 3')
    parser.add_argument('--per-mount', action='store_true',
                        help='one stiffness (and damping) scale per mount instead of one '
                             'per rate (2^n corners instead of 2^(3n))')
    parser.add_argument('--position-tolerance', type=non_negative_float, default=0.0, metavar='M',
                        help='mount position tolerance per axis (m, default 0)')
    parser.add_argument('--angle-tolerance', type=non_negative_float, default=0.0, metavar='DEG',
                        help='mount orientation tolerance per Euler angle (deg, default 0)')
    parser.add_argument('--damping-tolerance', type=fraction, default=0.0, metavar='F',
                        help='relative tolerance on every c_a, c_b, c_c (default 0; needs '
                             'damping.model mount)')
    parser.add_argument('--track-frequency-tolerance', type=fraction, default=0.0, metavar='F',
                        help='relative tolerance on the inertia-track resonance sqrt(k_t/m_t) '
                             'of every mount with a track (default 0)')
    add_json_argument(parser)
    parser.add_argument('--plot', metavar='FILE.png',
                        help='write histograms of the natural frequencies and residuals')
    parser.add_argument('--dask', metavar='ADDRESS',
                        help='run the chunks on a dask scheduler (tcp://host:8786), or '
                             '"local" for an in-process cluster; needs mount_analysis[dask]')
    parser.add_argument('--chunk-size', type=positive_int, default=DEFAULT_CHUNK_SIZE, metavar='N',
                        help=f'designs per batched evaluation (default {DEFAULT_CHUNK_SIZE})')
    parser.add_argument('--quiet', action='store_true', help='no progress bar')


def run(args: argparse.Namespace) -> int:
    """Run a tolerance study (corners or Monte Carlo) of the design's modes and TRA."""
    # Errors are raised as ParameterError, which cli.main reports as bad input.
    config = load_configuration(args.config)
    try:
        tolerances = Tolerances(stiffness=args.tolerance, position_m=args.position_tolerance,
                                angle_deg=args.angle_tolerance, damping=args.damping_tolerance,
                                per_mount=args.per_mount,
                                track_frequency=args.track_frequency_tolerance)
        plan = make_plan(config, tolerances, 'corners' if args.corners else 'monte_carlo',
                         args.samples, args.seed, args.distribution)
    except ValueError as error:
        raise ParameterError('robustness', str(error)) from None
    progress = not args.quiet
    if args.dask:
        from mount_analysis.studies.cluster import run_study_dask

        try:
            results = run_study_dask(plan, args.dask, args.chunk_size, progress)
        except (RuntimeError, OSError) as error:
            raise ParameterError(f'--dask {args.dask}', str(error)) from None
        engine = f'dask {args.dask}'
    else:
        results = run_study(plan, args.chunk_size, progress)
        engine = 'in-process'
    document = robustness_document(plan, results,
                                   {'engine': engine, 'chunk_size': args.chunk_size})
    if args.plot:
        from mount_analysis.output.plots import robustness_figure, save_figure

        try:
            save_figure(robustness_figure(results, document), args.plot)
        except OSError as error:
            raise ParameterError(f'--plot {args.plot}',
                                 f'cannot write: {error.strerror or error}') from None
    if args.json:
        print_json(document)
        return EXIT_OK
    print_warnings(config)
    print(robustness_text(document))
    if args.plot:
        print(f'plot written to {args.plot}')
    return EXIT_OK
