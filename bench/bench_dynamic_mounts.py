"""
Cost of frequency-dependent mounts: exact K*(w) FRF and the augmented ZOH step.

For config/focalized_hydraulic_dynamic.yaml (tracks on mounts 1 and 2: 16 states instead of
12), against the same engine with constant mounts (config/focalized_hydraulic.yaml), measured
in the same run:

- FRF at 2,000 frequencies: ``mount_dynamics.dynamic_frequency_response`` (batched solve with
  each mount's K*(w)) vs ``response.frequency_response`` with method 'solve' (constant mounts);
- one exact ZOH step of the event-driven simulation (cached transition matrix): 16 vs 12 states.

No target: the figures say what the augmented model costs.

Usage: ``python bench/bench_dynamic_mounts.py [--frequencies N] [--steps S] [--repeat R]``
"""

import argparse
from pathlib import Path

from benchtools import BenchRun, compare, format_time, machine
from mount_analysis.mount_dynamics import dynamic_frequency_response
from mount_analysis.params import load_configuration
from mount_analysis.response import frequency_response
from mount_analysis.simulation import Simulation
import numpy as np

REPO_ROOT = Path(__file__).resolve().parents[1]


def stepper(design, steps):
    """Return a function that feeds ``steps`` messages 1 ms apart to a new simulation."""
    stamps = [10 ** 18 + 1_000_000 * k for k in range(steps)]
    wrench = [0.0, 0.0, 0.0, 10.0, 0.0, 0.0]

    def run():
        simulation = Simulation(design, 'powertrain')
        for stamp in stamps:
            simulation.accept(stamp, '', wrench)

    return run


def main() -> None:
    """Print the costs and the ratios dynamic / constant."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--frequencies', type=int, default=2000)
    parser.add_argument('--steps', type=int, default=20000)
    parser.add_argument('--repeat', type=int, default=5)
    args = parser.parse_args()
    run = BenchRun(__file__)
    dynamic = load_configuration(REPO_ROOT / 'config' / 'focalized_hydraulic_dynamic.yaml')
    constant = load_configuration(REPO_ROOT / 'config' / 'focalized_hydraulic.yaml')
    omega = 2 * np.pi * np.geomspace(1.0, 200.0, args.frequencies)
    design, matrices = dynamic.system.design(), constant.system.design().matrices()
    frf = compare(lambda: frequency_response(matrices.M, matrices.K, matrices.C, matrices.T,
                                             omega, method='solve'), omega.size,
                  lambda: dynamic_frequency_response(design, omega), omega.size, args.repeat)
    step = compare(stepper(constant.system.design(), args.steps), args.steps,
                   stepper(design, args.steps), args.steps, args.repeat)
    print(machine())
    print(f'FRF per frequency: constant mounts {format_time(frf.baseline_s)}, exact K*(w) '
          f'{format_time(frf.candidate_s)} (dynamic costs {1 / frf.ratio:.2f}x)')
    print(f'ZOH step per message: 12 states {format_time(step.baseline_s)}, 16 states '
          f'{format_time(step.candidate_s)} (dynamic costs {1 / step.ratio:.2f}x)')
    run.compared('frf_constant_vs_dynamic', frf)
    run.compared('zoh_step_constant_vs_dynamic', step)
    run.write()


if __name__ == '__main__':
    main()
