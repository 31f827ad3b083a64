"""
Per-design cost of the full analysis: modes, KED, complex modes and the TRA status.

Baseline: a straightforward per-design scipy implementation (bench/scipy_reference.py:
``scipy.linalg.eigh(K, M)``, ``scipy.linalg.eig`` of the state matrix, the residuals from
their definition). Candidates: the package's batched core for one design (N = 1) and the same
core on a batch of designs (cost per design). The TRA status is evaluated without the FRF
coupling sweep on both sides (one static frequency for the package; see bench_frf.py).

Usage: ``python bench/bench_analysis.py [--config FILE] [--batch N] [--repeat R]``
"""

import argparse
from dataclasses import replace
from pathlib import Path

from benchtools import BenchRun, compare, machine
from mount_analysis.modal import complex_modes, undamped_modes
from mount_analysis.params import load_configuration
from mount_analysis.tra import tra_status
import numpy as np
import scipy_reference

REPO_ROOT = Path(__file__).resolve().parents[1]
STATIC = np.zeros(1)


def package_analysis(designs, tolerance: float):
    """Run the package's full analysis on a batch (N designs, N = 1 for one)."""
    matrices = designs.matrices()
    modes = undamped_modes(matrices.M, matrices.K)
    damped = complex_modes(matrices.M, matrices.K, matrices.C)
    status = tra_status(matrices, designs.damping_model, tolerance, STATIC, modes=modes)
    return modes, damped, status


def main() -> None:
    """Print the per-design costs and ratios."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--config', default=str(REPO_ROOT / 'config' / 'focalized_hydraulic.yaml'))
    parser.add_argument('--batch', type=int, default=1000)
    parser.add_argument('--repeat', type=int, default=5)
    args = parser.parse_args()
    run = BenchRun(__file__)
    config = load_configuration(args.config)
    tolerance = config.settings.tolerance
    one = config.system.design()
    rng = np.random.default_rng(0)
    batch = one.repeat(args.batch)
    scale = rng.uniform(0.9, 1.1, batch.stiffness.shape)
    batch = replace(batch, stiffness=batch.stiffness * scale)
    reference_one = scipy_reference.design_of(one, 0)
    references = [scipy_reference.design_of(batch, i) for i in range(args.batch)]

    # Agreement of the two implementations on the batch.
    modes, damped, status = package_analysis(batch, tolerance)
    worst = {'frequency': 0.0, 'pole': 0.0, 'residual': 0.0}
    for i, design in enumerate(references[:200]):
        result = scipy_reference.full_analysis(design, tolerance)
        worst['frequency'] = max(worst['frequency'], float(np.max(np.abs(
            modes.frequency_hz[i] / result['frequency_hz'] - 1.0))))
        worst['pole'] = max(worst['pole'], float(np.max(np.abs(
            damped.poles[i] - result['poles']) / np.abs(result['poles']))))
        worst['residual'] = max(worst['residual'], abs(
            status.stiffness_residual[i] - result['stiffness_residual']),
            abs(status.damping_residual[i] - result['damping_residual']))

    def scipy_loop() -> None:
        for design in references:
            scipy_reference.full_analysis(design, tolerance)

    single = run.compared('one_design_scipy_vs_package', compare(
        lambda: scipy_reference.full_analysis(reference_one, tolerance), 1,
        lambda: package_analysis(one, tolerance), 1, args.repeat))
    batched = run.compared('batch_scipy_loop_vs_package', compare(
        scipy_loop, args.batch, lambda: package_analysis(batch, tolerance), args.batch,
        args.repeat))
    print(f'# bench_analysis ({machine()})')
    print(f'baseline: straightforward per-design scipy (eigh(K, M), eig(A)); config '
          f'{Path(args.config).name}; median of {args.repeat} alternating rounds')
    print('full analysis, one design: package N=1 '
          f'{single.candidate_s * 1e6:.0f} us, scipy {single.baseline_s * 1e6:.0f} us: '
          f'ratio {single.ratio:.2f}x (>1: package faster)')
    print(f'full analysis, batch of {args.batch}: package '
          f'{batched.candidate_s * 1e6:.1f} us/design, scipy loop '
          f'{batched.baseline_s * 1e6:.0f} us/design: ratio {batched.ratio:.1f}x')
    print(f'agreement with scipy (200 designs): frequencies {worst["frequency"]:.1e} rel, '
          f'poles {worst["pole"]:.1e} rel, residuals {worst["residual"]:.1e} abs')
    run.figures.update(batch=args.batch, config=Path(args.config).name, agreement=worst)
    run.write()


if __name__ == '__main__':
    main()
