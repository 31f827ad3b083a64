"""
What every ``mount-analysis`` subcommand module shares: exit codes, errors, common options.

:mod:`mount_analysis.cli.main` imports the subcommand modules (``design``, ``robustness``,
``replay``), so their shared pieces live here, where all of them can import them at the top.
The checked number types (``positive_float``, ``point_count``, ...) are ``argparse`` ``type=``
callables: each parses the text and raises ``argparse.ArgumentTypeError`` with the rule.
The frequency grid, the time-step check, writing a figure and printing the modes and TRA
documents are shared the same way (``call`` prints a node's answers as ``modes`` and ``tra`` do).
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any, Callable

import numpy as np

from mount_analysis.documents import json_text
from mount_analysis.output import tables
from mount_analysis.params import Configuration, ParameterError, spec_of

PROG = 'mount-analysis'
EXIT_OK = 0
EXIT_COUPLED = 1
EXIT_BAD_INPUT = 2
MAX_TIME_STEPS = 1_000_000  # time steps of one time response, at most


# Modules only some commands import (lazily), and what to install when one is missing.
OPTIONAL_MODULES = {
    'matplotlib': 'pip install matplotlib',
    'tqdm': 'pip install tqdm',
    'dask': 'pip install "mount_analysis[dask]"',
    'distributed': 'pip install "mount_analysis[dask]"',
    'rclpy': 'ROS 2 Jazzy: pip install "mount_analysis[ros]" or source a ROS install',
}


class CliError(Exception):
    """Bad input to a command; the message is one line naming the option or parameter."""


def missing_module_message(error: ModuleNotFoundError) -> str | None:
    """
    Return one line saying what to install for a missing optional module, else None.

    Parameters
    ----------
    error : ModuleNotFoundError
        Raised by a command's lazy import.

    Returns
    -------
    str or None
        ``needs NAME, which is not installed: INSTALL``; None for any other module (a bug).

    """
    root = (error.name or '').split('.')[0]
    if root not in OPTIONAL_MODULES:
        return None
    return f'needs {root}, which is not installed: {OPTIONAL_MODULES[root]}'


def add_config_argument(parser: argparse.ArgumentParser) -> None:
    """Add the positional CONFIG (a ROS 2 parameters file)."""
    parser.add_argument('config', metavar='CONFIG',
                        help='ROS 2 parameters file (/**: or mount_analysis: ros__parameters)')


def add_json_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--json`` (print the versioned JSON document instead of text)."""
    parser.add_argument('--json', action='store_true',
                        help='print the versioned JSON document (SI units) instead of text')


def add_frequency_range_arguments(parser: argparse.ArgumentParser, source: str,
                                  used_by: str = '') -> None:
    """Add ``--f-min`` and ``--f-max`` (Hz; defaults: ``analysis.band_hz`` of ``source``)."""
    for option, end, index in (('--f-min', 'lowest', 0), ('--f-max', 'highest', 1)):
        parser.add_argument(option, type=band_frequency, metavar='HZ',
                            help=f'{end} frequency{used_by} (default: analysis.band_hz[{index}] '
                                 f'of {source})')


def print_warnings(config: Configuration) -> None:
    """Print the configuration's warnings on stderr, one line each."""
    for warning in config.warnings:
        print(f'{PROG}: warning: {warning}', file=sys.stderr)


def print_json(document: dict[str, Any]) -> None:
    """Print a document as strict JSON on stdout (non-finite numbers become null)."""
    sys.stdout.write(json_text(document) + '\n')


def _checked(parse: Callable[[str], float], accept: Callable[[float], bool], rule: str,
             name: str) -> Callable[[str], float]:
    """Return an argparse type that parses with ``parse`` and requires ``accept``."""
    kind = 'an integer' if parse is int else 'a number'

    def convert(text: str) -> float:
        try:
            value = parse(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'not {kind}: {text!r}') from None
        if not (math.isfinite(value) and accept(value)):
            shown = value if parse is int else repr(text)
            raise argparse.ArgumentTypeError(f'must be {rule}, got {shown}')
        return value

    convert.__name__ = name
    convert.__doc__ = f'Parse {kind} that must be {rule} (an ``argparse`` type).'
    return convert


positive_float = _checked(float, lambda v: v > 0.0, 'a positive number', 'positive_float')
non_negative_float = _checked(float, lambda v: v >= 0.0, 'a non-negative number',
                              'non_negative_float')
fraction = _checked(float, lambda v: 0.0 <= v < 1.0, 'in [0, 1)', 'fraction')
positive_int = _checked(int, lambda v: v >= 1, 'a positive integer', 'positive_int')
non_negative_int = _checked(int, lambda v: v >= 0, 'non-negative', 'non_negative_int')


def parameter_type(name: str) -> Callable[[str], Any]:
    """
    Return an argparse type for a number that follows the rules of parameter ``name``.

    The rules (bounds, integer or not) are the parameter table's, so an option and the
    parameter it stands for accept the same values; for an array parameter whose elements
    share their bounds (``analysis.band_hz``), those of one element.
    """
    spec = spec_of(name)
    parse = int if spec.kind == 'integer' else float
    kind = 'an integer' if parse is int else 'a number'
    elements = spec.length if spec.kind == 'double_array' else None

    def convert(text: str) -> Any:
        try:
            value = parse(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'not {kind}: {text!r}') from None
        try:
            if elements is not None:  # an element of an array whose elements share bounds
                return spec.check([value] * elements)[0]
            return spec.check(value)
        except ParameterError as error:
            raise argparse.ArgumentTypeError(
                error.rule.removeprefix('element 0 ')) from None

    convert.__name__ = name.replace('.', '_')
    convert.__doc__ = f'Parse {kind} that follows the rules of parameter {name}.'
    return convert


point_count = parameter_type('analysis.points')
band_frequency = parameter_type('analysis.band_hz')


def add_floor_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--floor FRACTION``: the plots' magnitude floor relative to their largest response."""
    parser.add_argument('--floor', type=fraction, default=1e-4, metavar='FRACTION',
                        help='magnitude floor of the plots as a fraction of the largest '
                             'response in the figure; curves below it are drawn as nothing '
                             '(default 1e-4; 0 draws everything)')


def write_plot(figure: Any, path: str, option: str = '--plot') -> None:
    """Write a figure as PNG, or raise :class:`CliError` naming ``option``."""
    from mount_analysis.output.plots import save_figure

    try:
        save_figure(figure, path)
    except OSError as error:
        raise CliError(f'{option} {path}: cannot write: {error.strerror or error}') from None


def frequency_grid(args: argparse.Namespace, config: Configuration) -> np.ndarray:
    """Return the log-spaced frequencies (Hz) of ``--f-min/--f-max/--points`` or the config."""
    settings = config.settings
    low = settings.band_hz[0] if args.f_min is None else args.f_min
    high = settings.band_hz[1] if args.f_max is None else args.f_max
    if not low < high:
        raise CliError(f'--f-min/--f-max: must be f-min < f-max, got {low:g} and {high:g} Hz')
    return np.geomspace(low, high, settings.points if args.points is None else args.points)


def check_time_step(args: argparse.Namespace) -> None:
    """Check that ``--dt`` fits ``--duration`` and the number of steps is reasonable."""
    if args.dt > args.duration:
        raise CliError(f'--dt: must not exceed --duration ({args.dt:g} > {args.duration:g} s)')
    if args.duration / args.dt > MAX_TIME_STEPS:
        raise CliError(f'--dt: {args.duration / args.dt:.3g} steps is too many '
                       f'(at most {MAX_TIME_STEPS}); use a larger --dt or shorter --duration')


def print_modes(document: dict[str, Any]) -> None:
    """Print a ``mount_analysis/modes/1`` document as the ``modes`` command's tables."""
    print('Undamped modes (K u = w^2 M u); KED = kinetic-energy distribution:')
    print(tables.undamped_modes_table(document).text('  '))
    print()
    print(f'Damped (complex) modes, damping model {document["damping_model"]}:')
    print(tables.damped_modes_table(document).text('  '))
    print()
    if 'internal_modes' in document:
        print(f'Internal modes of the mounts\' branches (TRA figures at '
              f'{document["evaluation_hz"]:g} Hz; 0: static):')
        print(tables.internal_modes_table(document).text('  '))
        print()
    print('Mode shapes as the paper\'s Table 3 prints them (|entry| in mm and deg, divided by '
          'the largest), undamped (zeta = u^T C u / 2w):')
    print(tables.table3_table(document, 'undamped').text('  '))
    print('and complex:')
    print(tables.table3_table(document, 'damped').text('  '))
    print()
    print(f'Non-proportionality index sigma (Eq. 31, SI): '
          f'{document["nonproportionality_index"]:.4g}; normalised: '
          f'{document["nonproportionality_index_normalised"]:.4g} (0 = proportional, max 1)')
    if not document['stable']:
        print('UNSTABLE: a damped pole has a positive real part')
    warnings = document['warnings']
    print('Warnings: ' + ('none' if not warnings else ''))
    for warning in warnings:
        print(f'  {warning}')


def print_tra(label: str, document: dict[str, Any]) -> None:
    """Print a ``mount_analysis/tra/1`` document as the ``tra`` command's verdict and table."""
    print(f'{label}: {tables.tra_verdict(document)} '
          f'(tolerance {document["tolerance"]:g}, damping model {document["damping_model"]})')
    print(tables.tra_table(document).text('  '))
