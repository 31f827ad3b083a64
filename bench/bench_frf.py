"""
Frequency response at 10,000 frequencies: one batched solve vs a loop of solves.

Q(w) = (K - w^2 M + j w C)^-1 T for the focalized hydraulic engine (non-proportional damping)
on 10,000 log-spaced frequencies from 1 to 200 Hz.

- candidate: ``response.frequency_response`` with its default method ('auto': for this many
  frequencies one eigen-decomposition of the state matrix and a batched modal sum, guarded by
  the eigenvector condition number; a batched LU solve otherwise);
- baseline 1: a Python loop of ``numpy.linalg.solve``, one frequency at a time;
- baseline 2: a Python loop of ``scipy.linalg.solve``, one frequency at a time;
- also shown: the batched LU solve (``method='solve'``, what 'auto' falls back to for a
  nearly defective system), with its error.

Target: batched at least 20x faster than the loop of solves.

Usage: ``python bench/bench_frf.py [--frequencies N] [--repeat R]``
"""

import argparse
from pathlib import Path

from benchtools import BenchRun, compare, format_time, machine
from mount_analysis.params import load_configuration
from mount_analysis.response import frequency_response
import numpy as np
import scipy.linalg

REPO_ROOT = Path(__file__).resolve().parents[1]
TARGET = 20.0


def main() -> None:
    """Print the per-frequency costs and the ratios."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--config', default=str(REPO_ROOT / 'config' / 'focalized_hydraulic.yaml'))
    parser.add_argument('--frequencies', type=int, default=10000)
    parser.add_argument('--repeat', type=int, default=5)
    args = parser.parse_args()
    run = BenchRun(__file__)
    matrices = load_configuration(args.config).system.design().matrices()
    m, k, c, t = matrices.M[0], matrices.K[0], matrices.C[0], matrices.T[0]
    omega = 2.0 * np.pi * np.geomspace(1.0, 200.0, args.frequencies)
    count = omega.size

    def batched() -> np.ndarray:
        return frequency_response(matrices.M, matrices.K, matrices.C, matrices.T, omega)[0]

    def numpy_loop() -> np.ndarray:
        return np.array([np.linalg.solve(k - w * w * m + 1j * w * c, t) for w in omega])

    def scipy_loop() -> np.ndarray:
        return np.array([scipy.linalg.solve(k - w * w * m + 1j * w * c, t) for w in omega])

    def direct() -> np.ndarray:
        return frequency_response(matrices.M, matrices.K, matrices.C, matrices.T, omega,
                                  method='solve')[0]

    reference = numpy_loop()
    error = float(np.max(np.abs(batched() - reference)) / np.max(np.abs(reference)))
    versus_numpy = compare(numpy_loop, count, batched, count, args.repeat)
    versus_scipy = compare(scipy_loop, count, batched, count, args.repeat)
    solve_route = compare(numpy_loop, count, direct, count, args.repeat)
    solve_error = float(np.max(np.abs(direct() - reference)) / np.max(np.abs(reference)))
    print(f'# bench_frf ({machine()})')
    print(f'FRF of one design at {count} frequencies; median of {args.repeat} alternating '
          'rounds')
    for name, result in (('loop of numpy.linalg.solve', versus_numpy),
                         ('loop of scipy.linalg.solve', versus_scipy)):
        met = 'met' if result.ratio >= TARGET else 'NOT met'
        print(f'batched {format_time(result.candidate_s)}/frequency vs {name} '
              f'{format_time(result.baseline_s)}/frequency: {result.ratio:.1f}x '
              f'(target {TARGET:.0f}x: {met})')
    print(f'agreement with the loop: {error:.1e} (max |difference| / max |Q|)')
    print(f'batched LU solve {format_time(solve_route.candidate_s)}/frequency vs loop of '
          f'numpy.linalg.solve {format_time(solve_route.baseline_s)}/frequency: '
          f'{solve_route.ratio:.1f}x; its error {solve_error:.1e}')
    run.compared('numpy_loop_vs_batched', versus_numpy)
    run.compared('scipy_loop_vs_batched', versus_scipy)
    run.compared('numpy_loop_vs_batched_solve', solve_route)
    run.figures.update(frequencies=count, error=error, solve_error=solve_error)
    run.write()


if __name__ == '__main__':
    main()
