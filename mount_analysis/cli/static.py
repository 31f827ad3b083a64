"""
``mount-analysis static``: the body's deflection and the mount loads under weight and torque.

``mount-analysis static CONFIG [--torque T ...] [--gravity X Y Z] [--json]`` solves the gravity
load case and one case per static crank torque (default ``static.torques``), and prints each
mount's deflection and force along its own axes p, q, r, its share of the weight and the sum
check, then the static screw of the eTRA.
"""

from __future__ import annotations

import argparse

from mount_analysis.cli.common import add_config_argument, add_json_argument, CliError
from mount_analysis.cli.common import EXIT_OK, parameter_type, print_json, print_warnings
from mount_analysis.load_documents import static_document
from mount_analysis.output.load_tables import displacement_text, load_case_table
from mount_analysis.output.tables import screw_rows, Table
from mount_analysis.params import load_configuration

HELP = 'static load cases: sag under the weight, deflection under crank torque, mount loads'


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the static command's arguments."""
    add_config_argument(parser)
    parser.add_argument('--torque', type=float, nargs='+', metavar='T',
                        help='static crank torques about the torque axis (N m; default '
                             'static.torques)')
    parser.add_argument('--gravity', type=parameter_type('static.gravity'), nargs=3,
                        metavar=('X', 'Y', 'Z'),
                        help='gravity in the body frame (m/s^2; default static.gravity)')
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    """Solve the static load cases: gravity and each crank torque."""
    config = load_configuration(args.config)
    if args.gravity is not None and not any(args.gravity):
        raise CliError('--gravity: must not be the zero vector')
    for torque in args.torque or ():
        if not abs(torque) < float('inf'):
            raise CliError(f'--torque: must be finite, got {torque!r}')
    try:
        document = static_document(config, args.torque, args.gravity)
    except ValueError as error:
        raise CliError(f'static: {error}') from None
    if args.json:
        print_json(document)
        return EXIT_OK
    print_warnings(config)
    print(f'Weight {document["weight_n"]:.5g} N along gravity '
          f'[{", ".join(f"{g:g}" for g in document["gravity"])}] m/s^2; deflection (d) and '
          'force on the chassis (F) along each mount\'s p, q, r axes:')
    for case in document['load_cases']:
        print()
        print(f'{case["name"]}: CG {displacement_text(case["displacement"])}')
        print(load_case_table(case).text('  '))
        print(f'  sum of the mount wrenches - load: {case["equilibrium_residual"]:.2g} '
              'of the load')
    print()
    print('Static screw of the eTRA (the body\'s motion under a crank torque):')
    screw = document['etra_screw']
    rows = [['direction', '[' + ', '.join(f'{v:.4g}' for v in screw['direction']) + ']',
             'unit rotation part of K^-1 T']] + screw_rows(screw)
    print(Table.build(['quantity', 'value', 'note'], rows, [False, True, False]).text('  '))
    return EXIT_OK
