"""
``mount-analysis sweep``: several designs analysed in one batched call and compared.

``mount-analysis sweep CONFIG --vary NAME=V1,V2,V3 [--plot F.png] [--impulse-plot F.png]
[--json]`` (or ``sweep A.yaml B.yaml ...``, one design per file) tabulates each design's
natural frequencies, damping ratios, TRA residuals and the non-proportionality index sigma,
also relative to the largest sigma of the sweep, and overlays the FRFs (and impulse responses)
in the six-panel figures.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from mount_analysis.cli.common import add_floor_argument, add_json_argument, CliError, EXIT_OK
from mount_analysis.cli.common import check_time_step, frequency_grid, write_plot
from mount_analysis.cli.common import point_count, positive_float, print_json, print_warnings
from mount_analysis.output.tables import sweep_table
from mount_analysis.params import load_configuration
from mount_analysis.studies.sweep import parse_sweep, run_sweep, stacked_designs
from mount_analysis.studies.sweep import sweep_document, SweepResult, varied_designs

HELP = 'analyse several designs at once (a parameter sweep) and overlay their responses'


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the sweep's arguments."""
    parser.add_argument('configs', nargs='+', metavar='CONFIG',
                        help='ROS 2 parameters file(s): one with --vary, or one design each')
    parser.add_argument('--vary', nargs='+', action='extend', default=[], metavar='NAME=V,..',
                        help='a design variable and its values, e.g. '
                             'mounts.m1.damping_scale=1,3,10 (several lists are zipped)')
    add_json_argument(parser)
    parser.add_argument('--plot', metavar='FILE.png', help='overlay the FRFs (six panels)')
    parser.add_argument('--impulse-plot', metavar='FILE.png',
                        help='overlay the responses to a 1 N m s torque impulse')
    parser.add_argument('--title', help='title of the figures')
    add_floor_argument(parser)
    parser.add_argument('--f-min', type=positive_float, metavar='HZ',
                        help='lowest frequency (default: analysis.band_hz[0] of CONFIG)')
    parser.add_argument('--f-max', type=positive_float, metavar='HZ',
                        help='highest frequency (default: analysis.band_hz[1] of CONFIG)')
    parser.add_argument('--points', type=point_count, metavar='N',
                        help='number of log-spaced frequencies (default: analysis.points)')
    parser.add_argument('--duration', type=positive_float, default=1.0, metavar='S',
                        help='length of the impulse response (s, default 1.0)')
    parser.add_argument('--dt', type=positive_float, default=1e-3, metavar='S',
                        help='time step of the impulse response (s, default 0.001)')


def _designs(args: argparse.Namespace):
    configs = [load_configuration(path) for path in args.configs]
    if args.vary:
        if len(configs) > 1:
            raise CliError('--vary: give one CONFIG to vary (several CONFIGs are the designs)')
        labels, designs = varied_designs(configs[0], parse_sweep(args.vary, configs[0]))
    else:
        if len(configs) < 2:
            raise CliError('sweep: give --vary NAME=V1,V2,... or two or more CONFIGs')
        labels = [Path(path).stem for path in args.configs]
        if len(set(labels)) < len(labels):
            labels = list(args.configs)
        designs = stacked_designs(configs)
    return configs[0], labels, designs


def _plots(args: argparse.Namespace, result: SweepResult) -> None:
    from mount_analysis.output.plots import frf_figure, FrfSeries, time_figure, TimeSeries

    if args.plot:
        series = [FrfSeries(label, result.frequency_hz, result.response[k],
                            result.undamped.frequency_hz[k])
                  for k, label in enumerate(result.labels)]
        title = args.title or 'Response to a unit crank torque: sweep'
        write_plot(frf_figure(series, title, args.floor), args.plot)
    if args.impulse_plot:
        check_time_step(args)
        series = [TimeSeries(label, response.t, response.q) for label, response in
                  zip(result.labels, result.impulse_responses(args.duration, args.dt))]
        title = args.title or 'Response to a 1 N m s torque impulse: sweep'
        write_plot(time_figure(series, title, args.floor), args.impulse_plot, '--impulse-plot')


def run(args: argparse.Namespace) -> int:
    """Analyse the sweep's designs in one batch; print, plot, or print the JSON document."""
    config, labels, designs = _designs(args)
    settings = config.settings
    result = run_sweep(labels, designs, settings.tolerance, settings.band_omega(),
                       frequency_grid(args, config))
    _plots(args, result)
    if args.json:
        print_json(sweep_document(result))
        return EXIT_OK
    print_warnings(config)
    print(f'sweep of {len(labels)} designs (damping model {designs.damping_model}); '
          'sigma/max: sigma of Eq. (31) over the largest of the sweep:')
    print(sweep_table(sweep_document(result)).text('  '))
    for option in ('plot', 'impulse_plot'):
        if getattr(args, option):
            print(f'plot written to {getattr(args, option)}')
    return EXIT_OK
