"""
What every ``mount-analysis`` subcommand module shares: exit codes, errors, common options.

:mod:`mount_analysis.cli.main` imports the subcommand modules (``design``, ``robustness``,
``replay``), so their shared pieces live here, where all of them can import them at the top.
The checked number types (``positive_float``, ``point_count``, ...) are ``argparse`` ``type=``
callables: each parses the text and raises ``argparse.ArgumentTypeError`` with the rule.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any, Callable

from mount_analysis.documents import json_text
from mount_analysis.params import Configuration, ParameterError, spec_of

PROG = 'mount-analysis'
EXIT_OK = 0
EXIT_COUPLED = 1
EXIT_BAD_INPUT = 2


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
