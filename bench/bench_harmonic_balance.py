"""
Cost of the harmonic balance: the FRF at a torque amplitude against the linear FRF.

For config/focalized_hydraulic_dynamic.yaml with a free decoupler of 0.3 mm half-gap on its
two hydraulic mounts (``mounts.<n>.decoupler_gap_m``) and Payne softening of the rubber mounts
(``mounts.<n>.payne``), over 400 log-spaced frequencies of 1-80 Hz, measured in the same run:

- baseline: the linear FRF with each mount's exact K*(w) and the mount wrenches
  (``mount_dynamics.dynamic_frequency_response`` and ``dynamic_mount_wrenches``);
- candidate: ``amplitude_response.harmonic_balance`` (response and wrenches) at idle-like
  (20 N m: most compressions within the gap) and shake-like (300 N m) torque amplitudes.

Target: the harmonic balance costs at most 10x the linear FRF.

Usage: ``python bench/bench_harmonic_balance.py [--points N] [--repeat R]``
"""

import argparse
from pathlib import Path

from benchtools import BenchRun, compare, format_time, machine
from mount_analysis.amplitude_response import harmonic_balance
from mount_analysis.mount_dynamics import dynamic_frequency_response, dynamic_mount_wrenches
from mount_analysis.params import configuration_from_parameters, load_parameters_file
import numpy as np

REPO_ROOT = Path(__file__).resolve().parents[1]
TORQUES_NM = (20.0, 300.0)
TARGET = 10.0


def decoupled_example():
    """Return the hydraulic example with decouplers on m1, m2 and Payne softening on m3, m4."""
    params = load_parameters_file(REPO_ROOT / 'config' / 'focalized_hydraulic_dynamic.yaml')
    for name in ('m1', 'm2'):
        params[f'mounts.{name}.decoupler_gap_m'] = 3e-4
    for name in ('m3', 'm4'):
        params[f'mounts.{name}.payne'] = [0.6, 2e-4, 0.6]
    return configuration_from_parameters(params)


def main() -> None:
    """Print the per-frequency costs and the ratios harmonic balance / linear."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--points', type=int, default=400)
    parser.add_argument('--repeat', type=int, default=7)
    args = parser.parse_args()
    run = BenchRun(__file__)
    config = decoupled_example()
    design = config.system.design()
    omega = 2 * np.pi * np.geomspace(1.0, 80.0, args.points)

    def linear():
        response = dynamic_frequency_response(design, omega)
        dynamic_mount_wrenches(design, response, omega)

    print(machine())
    worst = 0.0
    for torque in TORQUES_NM:
        balance = harmonic_balance(config.system, omega, torque)
        result = compare(linear, omega.size,
                         lambda: harmonic_balance(config.system, omega, torque), omega.size,
                         args.repeat)
        cost = 1.0 / result.ratio
        worst = max(worst, cost)
        print(f'{torque:g} N m: linear FRF {format_time(result.baseline_s)} per frequency, '
              f'harmonic balance {format_time(result.candidate_s)} ({cost:.2f}x; Newton '
              f'iterations mean {balance.iterations.mean():.2f}, max '
              f'{balance.iterations.max()})')
        run.compared(f'linear_vs_harmonic_balance_{torque:g}_nm', result)
        run.figures[f'iterations_{torque:g}_nm'] = {
            'mean': float(balance.iterations.mean()), 'max': int(balance.iterations.max())}
    print(f'worst cost {worst:.2f}x the linear FRF (target at most {TARGET:g}x: '
          f'{"met" if worst <= TARGET else "not met"})')
    run.figures['points'] = args.points
    run.figures['worst_cost_ratio'] = worst
    run.write()


if __name__ == '__main__':
    main()
