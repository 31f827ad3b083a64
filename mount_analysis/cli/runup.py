"""
``mount-analysis runup``: the steady-state response to engine orders from idle to red line.

``mount-analysis runup CONFIG --rpm 600:6000 [--step 25] [--orders 1.5,3] [--torque-map F.csv]
[--plot F.png] [--json]`` computes, at every engine speed and order, the body's response and
each mount's force along its own axes from the exact FRF, and the Campbell diagram's
crossings of the order lines with the damped natural frequencies. With amplitude-dependent
mounts each order at each speed is solved by the harmonic balance at its own torque amplitude
(the torque map's, or ``excitation.torque_amplitude``).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from mount_analysis.amplitude_response import HarmonicBalanceError
from mount_analysis.cli.common import add_config_argument, add_json_argument, CliError
from mount_analysis.cli.common import EXIT_OK, print_json, print_warnings, write_plot
from mount_analysis.load_documents import config_run_up, runup_document
from mount_analysis.output.load_tables import crossings_table, runup_peaks_table
from mount_analysis.params import Configuration, load_configuration
from mount_analysis.torque_map import read_torque_map, TorqueMap, TorqueMapError

HELP = 'engine run-up: response and mount forces per order against rpm, Campbell diagram'
MAX_SPEEDS = 100_000


def _rpm_range(text: str) -> tuple[float, float]:
    """Parse ``LOW:HIGH`` (rpm, 0 < LOW < HIGH)."""
    parts = text.split(':')
    try:
        low, high = (float(part) for part in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected LOW:HIGH in rpm, got {text!r}') from None
    if not (math.isfinite(low) and math.isfinite(high) and 0.0 < low < high):
        raise argparse.ArgumentTypeError(f'must be 0 < LOW < HIGH, got {text!r}')
    return low, high


def _orders(text: str) -> tuple[float, ...]:
    """Parse a comma-separated list of distinct positive engine orders."""
    try:
        orders = tuple(float(part) for part in text.split(','))
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected orders like 1.5,3, got {text!r}') from None
    if not all(math.isfinite(o) and o > 0.0 for o in orders) or len(set(orders)) != len(orders):
        raise argparse.ArgumentTypeError(f'orders must be distinct positive numbers, got '
                                         f'{text!r}')
    return orders


def _step(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not a number: {text!r}') from None
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f'must be a positive number, got {text!r}')
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the run-up's arguments."""
    add_config_argument(parser)
    parser.add_argument('--rpm', type=_rpm_range, required=True, metavar='LOW:HIGH',
                        help='engine speed range (rpm), e.g. 600:6000')
    parser.add_argument('--step', type=_step, default=25.0, metavar='RPM',
                        help='speed step (rpm, default 25)')
    parser.add_argument('--orders', type=_orders, metavar='K1,K2',
                        help='engine orders, e.g. 1.5,3 (default excitation.orders)')
    parser.add_argument('--torque-map', metavar='FILE.csv',
                        help='crank-torque map (default excitation.torque_map)')
    parser.add_argument('--plot', metavar='FILE.png',
                        help='write the Campbell diagram, the response and the mount forces')
    parser.add_argument('--title', help='title of the figure')
    add_json_argument(parser)


def _speeds(args: argparse.Namespace) -> np.ndarray:
    low, high = args.rpm
    count = int(math.floor((high - low) / args.step + 1e-9)) + 1
    if count > MAX_SPEEDS:
        raise CliError(f'--step: {count} speeds is too many (at most {MAX_SPEEDS})')
    if count < 2:
        raise CliError(f'--step: {args.step:g} rpm leaves one speed in {low:g}-{high:g} rpm')
    return low + args.step * np.arange(count)


def _torque_map(args: argparse.Namespace, config: Configuration) -> tuple[TorqueMap | None, str]:
    """Return the torque map (or None) and how the torque is given, for the document."""
    if args.torque_map:
        option, path = '--torque-map', Path(args.torque_map)
    elif config.loads.torque_map:
        option, path = 'excitation.torque_map', Path(config.loads.torque_map)
        if not path.is_absolute():
            path = Path(args.config).resolve().parent / path
    else:
        return None, 'constant'
    try:
        return read_torque_map(path), f'map:{path}'
    except TorqueMapError as error:
        raise CliError(f'{option} {path}: {error}') from None
    except OSError as error:
        raise CliError(f'{option} {path}: cannot read: {error.strerror or error}') from None


def run(args: argparse.Namespace) -> int:
    """Compute the run-up: response and mount forces per engine order against rpm."""
    config = load_configuration(args.config)
    rpm = _speeds(args)
    orders = args.orders or config.loads.default_orders()
    if not orders:
        raise CliError('runup: no engine orders: give --orders or set excitation.orders (or '
                       'engine.cylinders)')
    torque_map, source = _torque_map(args, config)
    try:
        result = config_run_up(config, rpm, orders, torque_map)
    except HarmonicBalanceError as error:
        raise CliError(f'runup: {error} (excitation frequencies k rpm / 60)') from None
    except ValueError as error:
        where = '--torque-map' if args.torque_map else 'excitation.torque_map' \
            if torque_map is not None else 'excitation.torque_amplitude'
        raise CliError(f'{where}: {error}') from None
    document = runup_document(config, result, source)
    if args.plot:
        from mount_analysis.output.force_plots import runup_figure

        title = args.title or f'Run-up of {Path(args.config).stem}'
        write_plot(runup_figure(document, title), args.plot)
    if args.json:
        print_json(document)
        return EXIT_OK
    print_warnings(config)
    balance = ('; harmonic balance at each order\'s torque amplitude'
               if 'amplitude' in document else '')
    print(f'Run-up {rpm[0]:g}-{rpm[-1]:g} rpm in steps of {args.step:g} rpm ({rpm.size} '
          f'speeds), orders {", ".join(f"{o:g}" for o in orders)}; crank torque: {source}'
          f'{balance}')
    print('Largest force into the chassis along each mount\'s p, q, r axes:')
    print(runup_peaks_table(document).text('  '))
    print('Campbell crossings (order line k rpm / 60 = damped natural frequency):')
    print(crossings_table(document).text('  '))
    if args.plot:
        print(f'plot written to {args.plot}')
    return EXIT_OK
