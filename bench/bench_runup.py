"""
Run-up cost: 1,000 engine speeds x 3 orders on the V6 against the FRF of the same frequencies.

- candidate: ``load_documents.config_run_up`` on config/v6_diesel.yaml, 1,000 speeds from
  600 to 6,000 rpm and orders 1.5, 3 and 4.5 (3,000 excitation frequencies): the forces of
  each order and speed, one batched response with a force per frequency, the mounts' wrenches
  and their forces along p, q, r, the complex modes and the Campbell crossings;
- baseline: the FRF of ``frf`` at the same 3,000 frequencies (``response.frequency_response``
  to the unit torque and ``response.mount_wrench_response``), in the same run.

Target: the run-up costs at most 1.5x the FRF.

Usage: ``python bench/bench_runup.py [--speeds N] [--repeat R]``
"""

import argparse
from pathlib import Path

from benchtools import BenchRun, compare, format_time, machine
from mount_analysis.load_documents import config_run_up
from mount_analysis.mount_axes import mount_frames
from mount_analysis.params import load_configuration
from mount_analysis.response import frequency_response, mount_wrench_response
from mount_analysis.runup import order_frequencies_hz
import numpy as np

REPO_ROOT = Path(__file__).resolve().parents[1]
TARGET = 1.5
ORDERS = (1.5, 3.0, 4.5)


def main() -> None:
    """Print the run-up's and the FRF's cost per frequency and their ratio."""
    record = BenchRun(__file__)
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--config', default=str(REPO_ROOT / 'config' / 'v6_diesel.yaml'))
    parser.add_argument('--speeds', type=int, default=1000)
    parser.add_argument('--repeat', type=int, default=7)
    args = parser.parse_args()
    config = load_configuration(args.config)
    design = config.system.design()
    matrices = design.matrices()
    rpm = np.linspace(600.0, 6000.0, args.speeds)
    omega = 2.0 * np.pi * order_frequencies_hz(rpm, ORDERS).reshape(-1)
    count = omega.size

    def frf() -> np.ndarray:
        response = frequency_response(matrices.M, matrices.K, matrices.C, matrices.T, omega)
        return mount_wrench_response(design.mount_stiffness_matrices(),
                                     design.mount_damping_matrices(), response, omega)

    def runup() -> object:
        return config_run_up(config, rpm, ORDERS)

    result = runup()
    frames = mount_frames(design)[0]
    reference = np.einsum('mji,fmj->fmi', frames, frf()[0, :, :, :3]).reshape(
        result.local_forces.shape)
    # With a unit torque per order (the default) the run-up's forces are the FRF's, turned.
    agreement = float(np.max(np.abs(result.local_forces - reference))
                      / np.max(np.abs(reference)))
    timing = record.compared('frf_vs_runup', compare(frf, count, runup, count, args.repeat))
    ratio = 1.0 / timing.ratio  # compare() gives baseline / candidate time: FRF / run-up
    met = ratio <= TARGET
    record.figures.update({'frequencies': count, 'speeds': args.speeds, 'orders': ORDERS,
                           'runup_over_frf': ratio, 'target': TARGET, 'met': met,
                           'agreement': agreement})
    print(f'# bench_runup ({machine()})')
    print(f'{args.speeds} speeds x {len(ORDERS)} orders = {count} frequencies, '
          f'{Path(args.config).name}; median of {args.repeat} alternating rounds')
    print(f'run-up {format_time(timing.candidate_s)}/frequency vs FRF '
          f'{format_time(timing.baseline_s)}/frequency: {ratio:.2f}x the FRF '
          f'(target at most {TARGET}x: {"met" if met else "NOT met"})')
    print(f'agreement of the mount forces with the FRF: {agreement:.1e} (max |difference| / '
          'max |F|)')
    record.write()


if __name__ == '__main__':
    main()
