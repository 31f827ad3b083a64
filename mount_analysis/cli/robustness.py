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
from typing import Any

from matplotlib.figure import Figure
import numpy as np

from mount_analysis.cli.common import fraction, non_negative_float, non_negative_int
from mount_analysis.cli.common import positive_int
from mount_analysis.cli.common import add_config_argument, add_json_argument, EXIT_OK
from mount_analysis.cli.common import print_json, print_warnings
from mount_analysis.params import load_configuration, ParameterError
from mount_analysis.studies.tolerance import DEFAULT_CHUNK_SIZE, DesignResults, DISTRIBUTIONS
from mount_analysis.studies.tolerance import make_plan, robustness_document, run_study, Tolerances

HISTOGRAM_BINS = 40
HELP = 'tolerance study (corners or Monte Carlo) of the modes and the TRA'


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """
    Add the options of ``robustness`` to its sub-parser.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's sub-parser.

    """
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
    from mount_analysis.output.plots import save_figure

    config = load_configuration(args.config)
    try:
        tolerances = Tolerances(stiffness=args.tolerance, position_m=args.position_tolerance,
                                angle_deg=args.angle_tolerance, damping=args.damping_tolerance,
                                per_mount=args.per_mount)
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
        try:
            save_figure(robustness_figure(results, document), args.plot)
        except OSError as error:
            raise ParameterError(f'--plot {args.plot}',
                                 f'cannot write: {error.strerror or error}') from None
    if args.json:
        print_json(document)
        return EXIT_OK
    print_warnings(config)
    print(summary_text(document))
    if args.plot:
        print(f'plot written to {args.plot}')
    return EXIT_OK


def _cell(stats: dict[str, float] | None, key: str, digits: int) -> str:
    return '-' if stats is None else f'{stats[key]:.{digits}f}'


def summary_text(document: dict[str, Any]) -> str:
    """
    Return the plain-text summary of a ``mount_analysis/robustness/1`` document.

    Parameters
    ----------
    document : dict
        The study's document.

    Returns
    -------
    str

    """
    from mount_analysis.output.tables import Table

    if document['method'] == 'corners':
        how = f'{document["designs"]} corners'
    else:
        how = (f'{document["designs"]} Monte Carlo samples ({document["distribution"]}, '
               f'seed {document["seed"]})')
    names = ', '.join(f['name'] for f in document['factors'][:6])
    more = len(document['factors']) - 6
    lines = [f'Tolerance study: {how} over {len(document["factors"])} factors ({names}'
             + (f', ... {more} more)' if more > 0 else ')'),
             f'valid designs: {document["valid"]}, failed: {document["failed"]}', '']
    rows = []
    for mode in document['modes']:
        f, purity = mode['frequency_hz'], mode['ked_purity_percent']
        kept = mode['dominant_dof_kept_fraction']
        rows.append([str(mode['mode']), mode['nominal_dominant_dof'] or '-',
                     f'{mode["nominal_frequency_hz"]:.2f}']
                    + [_cell(f, key, 2) for key in ('min', 'p5', 'mean', 'p95', 'max', 'std')]
                    + [_cell(purity, 'min', 1), _cell(purity, 'mean', 1),
                       '-' if kept is None else f'{100.0 * kept:.1f}'])
    headers = ['mode', 'dominant', 'nominal Hz', 'min', 'p5', 'mean', 'p95', 'max', 'std',
               'KED min %', 'KED mean %', 'same dof %']
    lines.append('Natural frequencies (Hz) and KED purity (largest KED entry) per mode:')
    lines.append(Table.build(headers, rows, [True, False] + [True] * 10).text('  '))
    tra = document['tra']
    rows = []
    for key, label in (('stiffness_residual', 'stiffness residual (30a)'),
                       ('damping_residual', 'damping residual (30b)'),
                       ('static_coupling_ratio', 'static coupling ratio'),
                       ('tra_mode_alignment', 'TRA mode alignment'),
                       ('tra_etra_angle_deg', 'TRA-eTRA angle (deg)')):
        stats = tra.get(key)
        rows.append([label] + ['-' if stats is None else f'{stats[k]:.4g}'
                               for k in ('min', 'p5', 'mean', 'p95', 'max')])
    lines += ['', f'TRA decoupling (tolerance {document["tra_tolerance"]:g}; nominal '
              f'{"decoupled" if tra["nominal_decoupled"] else "coupled"}: stiffness '
              f'residual {tra["nominal_stiffness_residual"]:.3g}, damping residual '
              f'{tra["nominal_damping_residual"]:.3g}):',
              Table.build(['', 'min', 'p5', 'mean', 'p95', 'max'], rows).text('  '),
              f'decoupled: {tra["decoupled_count"]} of {document["designs"]} designs '
              f'({100.0 * tra["decoupled_fraction"]:.2f} %; failed designs count as coupled)']
    return '\n'.join(lines)


def robustness_figure(results: DesignResults, document: dict[str, Any]) -> Figure:
    """
    Return histograms of each natural frequency and of the TRA residuals.

    Parameters
    ----------
    results : DesignResults
        The per-design results of the study.
    document : dict
        Its ``mount_analysis/robustness/1`` document (nominal values, tolerance).

    Returns
    -------
    matplotlib.figure.Figure

    """
    figure = Figure(figsize=(13.0, 6.5), layout='constrained')
    axes = figure.subplots(2, 4)
    valid = results.valid
    for r, mode in enumerate(document['modes']):
        axis = axes.flat[r]
        axis.hist(results.frequency_hz[valid, r], bins=HISTOGRAM_BINS, color='tab:blue')
        axis.axvline(mode['nominal_frequency_hz'], color='k', linestyle='--', label='nominal')
        axis.set_title(f'mode {r + 1} ({mode["nominal_dominant_dof"] or "-"})')
        axis.set_xlabel('natural frequency (Hz)')
        axis.set_ylabel('designs')
    tolerance = document['tra_tolerance']
    for axis, key, label in ((axes.flat[6], 'stiffness_residual', 'stiffness residual (30a)'),
                             (axes.flat[7], 'damping_residual', 'damping residual (30b)')):
        values = getattr(results, key)[valid]
        positive = values[values > 0.0]
        if positive.size:
            # The bins span the values and the tolerance, so that both show.
            span = np.log10([positive.min(), positive.max(), tolerance])
            bins = np.logspace(span.min() - 0.1, span.max() + 0.1, HISTOGRAM_BINS)
            axis.hist(positive, bins=bins, color='tab:orange')
            axis.set_xscale('log')
        axis.axvline(tolerance, color='tab:red', label=f'tolerance {tolerance:g}')
        nominal = document['tra'][f'nominal_{key}']
        if nominal > 0.0:
            axis.axvline(nominal, color='k', linestyle='--', label='nominal')
        axis.set_title(label)
        axis.set_xlabel('residual (sine of an angle)')
        axis.legend(fontsize='small')
    decoupled_fraction = document['tra']['decoupled_fraction']
    figure.suptitle(f'Tolerance study: {document["designs"]} designs '
                    f'({document["method"].replace("_", " ")}), {document["failed"]} failed, '
                    f'{100.0 * decoupled_fraction:.2f} % decoupled')
    return figure
