"""
The ``mount-analysis`` command: every analysis of a ROS 2 parameters file, without ROS.

Usage: ``mount-analysis COMMAND CONFIG.yaml [options]``; ``mount-analysis --help`` lists the
commands. Bad input exits with status 2 and one line on stderr naming the parameter.

Adding a command: write ``_NAME_arguments(parser)`` (its options, with the shared
``add_*_argument`` helpers) and ``run_NAME(args) -> int`` (with ``params.load_configuration``,
``print_json`` of :mod:`mount_analysis.cli.common` and ``write_plot``), and add one
:class:`Command` line to :data:`COMMANDS`. A command in a module of its own imports the shared
pieces from :mod:`mount_analysis.cli.common`; its text goes through :mod:`mount_analysis.output`
and a plotting library is imported inside ``run_NAME`` only.
Raise :class:`CliError` (or let a ``ParameterError`` through) for bad input.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
import inspect
import os
from pathlib import Path
import sys
from typing import Any, Callable, NoReturn, Sequence

from mount_analysis import __version__
from mount_analysis.cli import animate as cli_animate
from mount_analysis.cli import call as cli_call
from mount_analysis.cli import design as cli_design
from mount_analysis.cli import fit_mount as cli_fit_mount
from mount_analysis.cli import robustness as cli_robustness
from mount_analysis.cli import runup as cli_runup
from mount_analysis.cli import static as cli_static
from mount_analysis.cli import replay
from mount_analysis.cli import sweep as cli_sweep
from mount_analysis.cli import tra_band
from mount_analysis.cli.common import non_negative_float, point_count, positive_float
from mount_analysis.cli.common import add_config_argument, add_frequency_range_arguments
from mount_analysis.cli.common import add_json_argument, CliError
from mount_analysis.cli.common import add_floor_argument
from mount_analysis.cli.common import EXIT_BAD_INPUT, EXIT_COUPLED, EXIT_OK, PROG
from mount_analysis.cli.common import missing_module_message, print_json, print_warnings
from mount_analysis.cli.common import check_time_step, frequency_grid, write_plot
from mount_analysis.cli.common import print_modes, print_tra
from mount_analysis.output import tables
from mount_analysis.analysis import analyse
from mount_analysis.amplitude_response import HarmonicBalanceError
from mount_analysis.documents import amplitude_frf_document, impulse_document
from mount_analysis.documents import matrices_document, modes_document, tra_document
from mount_analysis.params import Configuration, load_configuration, ParameterError


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line, like every other error."""

    def error(self, message: str) -> NoReturn:
        raise CliError(f'{message} (see {self.prog} --help)')


@dataclass(frozen=True)
class Command:
    """
    One subcommand: its name, one-line help, its options and what it does.

    Attributes
    ----------
    name : str
    help : str
    add_arguments : callable
        Adds the command's arguments to its ``argparse`` sub-parser.
    run : callable
        Runs the command with the parsed arguments; returns the exit status.

    """

    name: str
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


# -- shared helpers -----------------------------------------------------------------------


def add_plot_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--plot FILE.png``, ``--compare OTHER.yaml`` and ``--title``."""
    parser.add_argument('--plot', metavar='FILE.png', help='write the six-panel figure (PNG)')
    parser.add_argument('--compare', metavar='OTHER.yaml', nargs='+', default=[],
                        help='overlay other designs in the plot: CONFIG dashed, OTHER solid '
                             '(several: one colour each)')
    parser.add_argument('--title', help='title of the figure (default: what and which designs)')
    parser.add_argument('--mount-plot', metavar='FILE.png',
                        help='write each mount\'s force along its p, q, r axes in dB re 1 N, '
                             'one panel per mount (PNG)')
    add_floor_argument(parser)


def add_band_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--f-min``, ``--f-max`` and ``--points`` (defaults from the config)."""
    add_frequency_range_arguments(parser, 'CONFIG')
    parser.add_argument('--points', type=point_count, metavar='N',
                        help='number of log-spaced frequencies (default: analysis.points)')


def add_time_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--duration`` and ``--dt`` of a time response."""
    parser.add_argument('--duration', type=positive_float, default=1.0, metavar='S',
                        help='length of the response (s, default 1.0)')
    parser.add_argument('--dt', type=positive_float, default=1e-3, metavar='S',
                        help='time step (s, default 0.001); the response is exact at the steps')


def design_labels(*paths: str) -> list[str]:
    """Return legend labels for designs: the file stems, or the paths when stems clash."""
    stems = [Path(path).stem for path in paths]
    return stems if len(set(stems)) == len(stems) else list(paths)


# -- commands -----------------------------------------------------------------------------

MATRIX_UNITS = {
    'M': 'kg; kg m^2',
    'K': 'N/m, N/rad; N m/m, N m/rad',
    'C': 'N s/m, N s/rad; N m s/m, N m s/rad',
}


def _matrices_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_argument(parser)
    add_json_argument(parser)


def run_matrices(args: argparse.Namespace) -> int:
    """Print the mass, stiffness and damping matrices and the unit torque vector."""
    config = load_configuration(args.config)
    document = matrices_document(config)
    if args.json:
        print_json(document)
        return EXIT_OK
    print_warnings(config)
    for key, units in MATRIX_UNITS.items():
        print(f'{key} ({units}):')
        print(tables.matrix_table(document[key]).text('  '))
        print()
    print(f'T (unit torque, N m): {tables.vector(document["T"], 4)}')
    return EXIT_OK


def _modes_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_argument(parser)
    add_json_argument(parser)


def run_modes(args: argparse.Namespace) -> int:
    """Print the undamped and damped modes, KED and the non-proportionality index."""
    config = load_configuration(args.config)
    document = modes_document(analyse(config))
    if args.json:
        print_json(document)
        return EXIT_OK
    print_modes(document)
    return EXIT_OK


def _tra_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_argument(parser)
    add_json_argument(parser)
    parser.add_argument('--check', action='store_true',
                        help=f'exit with status {EXIT_COUPLED} when the TRA is not decoupled')
    parser.add_argument('--over-band', action='store_true',
                        help='both residuals at every frequency of the band, from K = Re K* '
                             'and C = Im K* / w of frequency-dependent mounts')
    parser.add_argument('--plot', metavar='FILE.png',
                        help='with --over-band: plot the residuals against frequency (PNG)')
    parser.add_argument('--title', help='title of the --over-band figure')
    add_torque_amplitude_argument(parser)
    add_band_arguments(parser)


def run_tra(args: argparse.Namespace) -> int:
    """Print the torque-roll-axis decoupling status."""
    config = load_configuration(args.config)
    if args.over_band:
        return tra_band.run(args, config, frequency_grid(args, config), write_plot,
                            torque_amplitude(args, config))
    if args.plot:
        raise CliError('--plot: needs --over-band')
    if args.torque_amplitude is not None:
        raise CliError('--torque-amplitude: needs --over-band')
    document = tra_document(analyse(config))
    if args.json:
        print_json(document)
    else:
        print_warnings(config)
        print_tra(Path(args.config).stem, document)
    return EXIT_COUPLED if args.check and not document['decoupled'] else EXIT_OK


AddArguments = Callable[[argparse.ArgumentParser], None]


def _response_arguments(add_range: AddArguments) -> AddArguments:
    """Return the options of a response command: CONFIG, --json, the plot's, ``add_range``'s."""
    def add(parser: argparse.ArgumentParser) -> None:
        add_config_argument(parser)
        add_json_argument(parser)
        add_plot_arguments(parser)
        add_range(parser)
    return add


def _designs_to_plot(args: argparse.Namespace, config: Configuration, document: dict[str, Any],
                     make_document: Callable[[Configuration], dict[str, Any]]
                     ) -> list[tuple[str, Configuration, dict[str, Any]]]:
    """Return (legend label, configuration, document) of CONFIG and of each --compare file."""
    designs = [(config, document)]
    for path in args.compare:
        other = load_configuration(path)
        designs.append((other, make_document(other)))
    labels = design_labels(args.config, *args.compare)
    return [(label, c, d) for label, (c, d) in zip(labels, designs)]


def _print_response(args: argparse.Namespace, config: Configuration, document: dict[str, Any],
                    text: Callable[[], list[str]]) -> int:
    """Print the document (--json) or the warnings, the text's lines and where the plot went."""
    if args.json:
        print_json(document)
        return EXIT_OK
    print_warnings(config)
    print('\n'.join(text()))
    if args.plot:
        print(f'plot written to {args.plot}')
    if args.mount_plot:
        print(f'mount force plot written to {args.mount_plot}')
    return EXIT_OK


def _plot_title(args: argparse.Namespace, what: str, series: Sequence[Any]) -> str:
    """Return --title, or what is drawn and the designs' labels."""
    return args.title or f'{what}: ' + ' vs '.join(s.label for s in series)


def _write_mount_plot(args: argparse.Namespace, document: dict[str, Any], what: str,
                      x: Sequence[float], xlabel: str, component: str) -> None:
    """Write ``--mount-plot``: each mount's local force (``component`` of each entry)."""
    if not args.mount_plot:
        return
    from mount_analysis.output.force_plots import local_force_figure

    forces = {name: entry[component] for name, entry in document['mount_force_local'].items()}
    title = args.title or f'{what}: force of each mount along its p, q, r axes, ' \
        f'{Path(args.config).stem}'
    write_plot(local_force_figure(x, forces, title, xlabel,
                                  log_x=component == 'magnitude'), args.mount_plot,
               '--mount-plot')


def add_torque_amplitude_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--torque-amplitude T0`` (N m; 0, the default: linear)."""
    parser.add_argument('--torque-amplitude', type=non_negative_float, metavar='T0',
                        help='torque amplitude (N m) of the harmonic balance of '
                        'amplitude-dependent mounts (default: analysis.torque_amplitude_nm, '
                        '0: linear)')


def torque_amplitude(args: argparse.Namespace, config: Configuration) -> float:
    """Return --torque-amplitude, else the config's analysis.torque_amplitude_nm."""
    if args.torque_amplitude is None:
        return float(config.settings.torque_amplitude_nm)
    return float(args.torque_amplitude)


def _frf_arguments(parser: argparse.ArgumentParser) -> None:
    _response_arguments(add_band_arguments)(parser)
    add_torque_amplitude_argument(parser)


def run_frf(args: argparse.Namespace) -> int:
    """Compute the frequency response to a unit torque about the torque axis."""
    config = load_configuration(args.config)
    frequency = frequency_grid(args, config)

    def make_document(design: Configuration) -> dict[str, Any]:
        torque = torque_amplitude(args, design)
        try:
            return amplitude_frf_document(design, frequency, torque)
        except HarmonicBalanceError as error:
            raise CliError(f'torque amplitude {torque:g} N m: {error}') from None

    document = make_document(config)
    if args.plot:
        from mount_analysis.output.plots import frf_figure, FrfSeries

        designs = _designs_to_plot(args, config, document, make_document)
        series = [FrfSeries.from_documents(label, frf, modes_document(analyse(c)))
                  for label, c, frf in designs]
        write_plot(frf_figure(series, _plot_title(args, 'Response to a unit crank torque',
                                                  series), args.floor), args.plot)
    _write_mount_plot(args, document, 'Unit crank torque', frequency, 'frequency (Hz)',
                      'magnitude')
    return _print_response(args, config, document, lambda: [
        f'FRF to a unit torque, {frequency[0]:g}-{frequency[-1]:g} Hz, {frequency.size} points:',
        tables.frf_peaks_table(document).text('  '),
        'Peak force into the chassis per mount:',
        tables.mount_force_table(document).text('  ')] + _amplitude_lines(document))


def _amplitude_lines(document: dict[str, Any]) -> list[str]:
    """Return the harmonic balance's summary lines (none for a linear FRF)."""
    amplitude = document.get('amplitude')
    if amplitude is None:
        return []
    peaks = ', '.join(f'{name} {1e3 * max(values):.3g} mm'
                      for name, values in amplitude['mount_amplitude_m'].items())
    return [f'Harmonic balance at {amplitude["torque_nm"]:g} N m: at most '
            f'{max(amplitude["iterations"])} iterations, residual '
            f'{amplitude["max_residual"]:.2g}; peak compression amplitude {peaks}']


def run_impulse(args: argparse.Namespace) -> int:
    """Compute the response to a 1 N m s torque impulse about the torque axis."""
    check_time_step(args)
    config = load_configuration(args.config)
    document = impulse_document(config, args.duration, args.dt)
    if args.plot:
        from mount_analysis.output.plots import time_figure, TimeSeries

        designs = _designs_to_plot(args, config, document,
                                   lambda other: impulse_document(other, args.duration, args.dt))
        series = [TimeSeries.from_document(label, impulse) for label, _, impulse in designs]
        write_plot(time_figure(series, _plot_title(args, 'Response to a 1 N m s torque impulse',
                                                   series), args.floor), args.plot)
    _write_mount_plot(args, document, '1 N m s torque impulse', document['t'], 'time (s)',
                      'value')
    return _print_response(args, config, document, lambda: [
        f'Impulse response (1 N m s), {args.duration:g} s in steps of {args.dt:g} s:',
        tables.impulse_peaks_table(document).text('  ')])


def _report_arguments(parser: argparse.ArgumentParser) -> None:
    add_config_argument(parser)
    parser.add_argument('--out', required=True, metavar='DIR',
                        help='directory for report.md, report.html and the figures')
    add_floor_argument(parser)
    add_band_arguments(parser)
    add_time_arguments(parser)


def run_report(args: argparse.Namespace) -> int:
    """Write the design-review report (Markdown, HTML and figures)."""
    from mount_analysis.output.report import write_report

    check_time_step(args)
    config = load_configuration(args.config)
    frequency = frequency_grid(args, config)
    try:
        files = write_report(config, args.config, args.out, frequency, args.duration, args.dt,
                             args.floor)
    except OSError as error:
        raise CliError(f'--out {args.out}: cannot write the report: '
                       f'{error.strerror or error}') from None
    except HarmonicBalanceError as error:
        raise CliError(f'analysis.torque_amplitude_nm '
                       f'{config.settings.torque_amplitude_nm:g} N m: {error}') from None
    print_warnings(config)
    print(f'report written to {files.markdown} and {files.html}')
    print('figures: ' + ', '.join(str(path) for path in files.figures))
    return EXIT_OK


COMMANDS: tuple[Command, ...] = (
    Command('matrices', 'print M, K, C (SI)', _matrices_arguments, run_matrices),
    Command('modes', 'undamped and damped modes, KED, non-proportionality', _modes_arguments,
            run_modes),
    Command('tra', 'torque-roll-axis decoupling status', _tra_arguments, run_tra),
    Command('frf', 'frequency response to a unit crank torque (and mount forces)',
            _frf_arguments, run_frf),
    Command('impulse', 'response to a 1 N m s torque impulse',
            _response_arguments(add_time_arguments), run_impulse),
    Command('report', 'design-review report (Markdown + HTML + PNG)', _report_arguments,
            run_report),
    Command('robustness', cli_robustness.HELP, cli_robustness.add_arguments,
            cli_robustness.run),
    Command('decouple', cli_design.DECOUPLE_HELP, cli_design.add_decouple_arguments,
            cli_design.run_decouple),
    Command('identify', cli_design.IDENTIFY_HELP, cli_design.add_identify_arguments,
            cli_design.run_identify),
    Command('replay', replay.HELP, replay.add_arguments, replay.run),
    Command('fit-mount', cli_fit_mount.HELP, cli_fit_mount.add_arguments, cli_fit_mount.run),
    Command('animate', cli_animate.HELP, cli_animate.add_arguments, cli_animate.run),
    Command('call', cli_call.HELP, cli_call.add_arguments, cli_call.run),
    Command('sweep', cli_sweep.HELP, cli_sweep.add_arguments, cli_sweep.run),
    Command('static', cli_static.HELP, cli_static.add_arguments, cli_static.run),
    Command('runup', cli_runup.HELP, cli_runup.add_arguments, cli_runup.run),
)


# -- entry point --------------------------------------------------------------------------


def summary_of(function: Callable[..., Any]) -> str:
    """Return the first paragraph of a function's docstring (not its numpydoc sections)."""
    return inspect.cleandoc(function.__doc__ or '').split('\n\n')[0]


def build_parser(commands: Sequence[Command] = COMMANDS) -> argparse.ArgumentParser:
    """Return the argument parser with one sub-parser per command."""
    parser = _Parser(
        prog=PROG,
        description='Analyse a powertrain mounting system (rigid body on 3-6 mounts) from a '
                    'ROS 2 parameters file: modes, TRA decoupling, FRF, time response. '
                    'No ROS needed.',
        epilog=f'"{PROG} COMMAND --help" describes a command. Exit status: 0 ok, '
               f'{EXIT_BAD_INPUT} bad input.')
    parser.add_argument('--version', action='version', version=f'%(prog)s {__version__}')
    subparsers = parser.add_subparsers(title='commands', metavar='COMMAND', required=True)
    for command in commands:
        sub = subparsers.add_parser(command.name, help=command.help,
                                    description=summary_of(command.run))
        command.add_arguments(sub)
        sub.set_defaults(command=command)
    return parser


def _fail(message: str) -> int:
    print(f'{PROG}: error: {" ".join(message.split())}', file=sys.stderr)
    return EXIT_BAD_INPUT


def main(argv: Sequence[str] | None = None) -> int:
    """
    Run the command line; return the exit status.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        0 on success, 1 for ``tra --check`` of a coupled design, 2 for bad input.

    """
    args = None
    try:
        args = build_parser().parse_args(argv)
        return args.command.run(args)
    except SystemExit as exit_request:  # --help and --version
        return exit_request.code if isinstance(exit_request.code, int) else EXIT_OK
    except (CliError, ParameterError) as error:
        return _fail(str(error))
    except ModuleNotFoundError as error:  # an optional module a command imports lazily
        message = missing_module_message(error)
        if message is None:
            raise
        return _fail(f'{args.command.name if args else PROG} {message}')
    except BrokenPipeError:  # e.g. piped into head: stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK


if __name__ == '__main__':
    sys.exit(main())
