"""
What every ``mount-analysis`` subcommand module shares: exit codes, errors, common options.

:mod:`mount_analysis.cli` imports the subcommand modules (``cli_design``, ``cli_robustness``),
so their shared pieces live here, where all of them can import them at the top.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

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
