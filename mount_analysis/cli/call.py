"""
``mount-analysis call SERVICE``: ask a running node and print its answer as the offline tables.

``mount-analysis call get_tra_status --node /left/mount_analysis`` prints the same verdict and
table as ``mount-analysis tra CONFIG``; ``get_modes`` the tables of ``modes``, ``decouple``
the summary of ``decouple``, ``reset`` the node's message. ``--json`` prints the node's JSON
document instead. rclpy is imported only when the command runs.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from mount_analysis.cli.common import add_json_argument, CliError, EXIT_OK, PROG, print_modes
from mount_analysis.cli.common import print_tra
from mount_analysis.cli.common import positive_float, print_json
from mount_analysis.service_table import shell_services

HELP = 'call a service of a running node and print the answer as tables (needs ROS)'
EXIT_NO_ANSWER = 1
DEFAULT_NODE = '/mount_analysis'
DEFAULT_TIMEOUT_S = 5.0
MAX_TIMEOUT_S = 3600.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add SERVICE, ``--node``, ``--json`` and ``--timeout``."""
    services = shell_services()
    parser.add_argument('service', metavar='SERVICE', choices=services,
                        help='one of ' + ', '.join(services))
    parser.add_argument('--node', default=DEFAULT_NODE, metavar='NAME',
                        help=f'fully qualified name of the node (default {DEFAULT_NODE})')
    add_json_argument(parser)
    parser.add_argument('--timeout', type=positive_float, default=DEFAULT_TIMEOUT_S,
                        metavar='S', help='how long to wait for the node to answer '
                        f'(s, default {DEFAULT_TIMEOUT_S:g}, at most {MAX_TIMEOUT_S:g})')


def print_answer(service: str, node: str, answer: Any) -> None:
    """Print a service's answer the way the offline command for it prints its result."""
    from mount_analysis.output.summaries import decouple_text

    if service == 'get_modes':
        print_modes(answer)
    elif service == 'get_tra_status':
        print_tra(node, answer)
    elif service == 'decouple':
        print(decouple_text(answer))
    elif isinstance(answer, dict):
        print_json(answer)
    else:
        print(answer)


def run(args: argparse.Namespace) -> int:
    """Call SERVICE of the node named by --node and print the answer (needs ROS)."""
    if args.timeout > MAX_TIMEOUT_S:
        raise CliError(f'--timeout: at most {MAX_TIMEOUT_S:g} s, got {args.timeout:g}')
    try:
        from mount_analysis.ros.shell_call import call_service, MountAnalysisClientError
        from mount_analysis.ros.shell_call import node_name_problem
    except ImportError as error:
        raise CliError(f'call needs ROS 2 (rclpy): {error}') from None
    problem = node_name_problem(args.node)
    if problem is not None:
        raise CliError(f'--node {args.node!r}: {problem}')
    try:
        answer = call_service(args.service, args.node, args.timeout)
    except MountAnalysisClientError as error:
        print(f'{PROG}: error: {error} (is the node running, under that name, on this '
              f'ROS_DOMAIN_ID?)', file=sys.stderr)
        return EXIT_NO_ANSWER
    if args.json:
        if isinstance(answer, dict):
            print_json(answer)
        else:
            print(json.dumps({'message': answer}))
        return EXIT_OK
    print_answer(args.service, args.node, answer)
    return EXIT_OK
