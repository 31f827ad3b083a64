"""
What every ``mount-analysis`` subcommand module shares: exit codes, errors, common options.

:mod:`mount_analysis.cli.main` imports the subcommand modules (``design``, ``robustness``,
``replay``), so their shared pieces live here, where all of them can import them at the top.
The checked number types (``positive_float``, ``point_count``, ...) are ``argparse`` ``type=``
callables: each parses the text and raises ``argparse.ArgumentTypeError`` with the rule.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any, Callable

from mount_analysis.documents import json_ready
from mount_analysis.params import Configuration

PROG = 'mount-analysis'
EXIT_OK = 0
EXIT_COUPLED = 1
EXIT_BAD_INPUT = 2


class CliError(Exception):
    """Bad input to a command; the message is one line naming the option or parameter."""


def add_config_argument(parser: argparse.ArgumentParser) -> None:
    """Add the positional CONFIG (a ROS 2 parameters file)."""
    parser.add_argument('config', metavar='CONFIG',
                        help='ROS 2 parameters file (mount_analysis: ros__parameters: ...)')


def add_json_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--json`` (print the versioned JSON document instead of text)."""
    parser.add_argument('--json', action='store_true',
                        help='print the versioned JSON document (SI units) instead of text')


def print_warnings(config: Configuration) -> None:
    """Print the configuration's warnings on stderr, one line each."""
    for warning in config.warnings:
        print(f'{PROG}: warning: {warning}', file=sys.stderr)


def print_json(document: dict[str, Any]) -> None:
    """Print a document as strict JSON on stdout (non-finite numbers become null)."""
    json.dump(json_ready(document), sys.stdout, allow_nan=False)
    sys.stdout.write('\n')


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
point_count = _checked(int, lambda v: 2 <= v <= 100000, '2 to 100000', 'point_count')


def add_floor_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--floor FRACTION``: the plots' magnitude floor relative to their largest response."""
    parser.add_argument('--floor', type=fraction, default=1e-4, metavar='FRACTION',
                        help='magnitude floor of the plots as a fraction of the largest '
                             'response in the figure; curves below it are drawn as nothing '
                             '(default 1e-4; 0 draws everything)')
