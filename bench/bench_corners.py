"""
The 512-corner tolerance study of a 3-mount system: batched vs a per-corner loop.

3 mounts x 3 rates (k_a, k_b, k_c) at +-10 % make 9 factors and 2^9 = 512 corners (the study
an open-source tool runs one eigen-solve at a time). The system is the focalized engine's
body on a three-point layout (two front mounts, one rear mount under the gearbox).

- candidate: ``studies.run_study`` of the corner plan (all 512 corners in one batch);
- baseline 1: the package code one corner at a time (N = 1) in a Python loop;
- baseline 2: a straightforward per-design scipy implementation (bench/scipy_reference.py).

Usage: ``python bench/bench_corners.py [--repeat R]``
"""

import argparse

from benchtools import BenchRun, compare, format_time, machine
from mount_analysis.model import Body, Mount, MountingSystem
from mount_analysis.params import AnalysisSettings, Configuration
from mount_analysis.studies.tolerance import analyse_designs, make_plan, run_study, Tolerances
import numpy as np
import scipy_reference


def three_mount_config() -> Configuration:
    """Return the focalized engine's body on three rubber mounts."""
    body = Body(50.5, np.diag([1.65, 2.43, 2.54]))
    mounts = (
        Mount('front_left', np.array([0.30, -0.20, -0.09]), np.array([30.0, 0.0, 0.0]),
              np.array([8.4e5, 3.36e5, 3.36e5]), np.array([300.0, 120.0, 120.0])),
        Mount('front_right', np.array([0.30, 0.20, -0.09]), np.array([-30.0, 0.0, 0.0]),
              np.array([8.4e5, 3.36e5, 3.36e5]), np.array([300.0, 120.0, 120.0])),
        Mount('rear', np.array([-0.35, 0.0, -0.12]), np.array([0.0, 0.0, 0.0]),
              np.array([1.2e6, 5.0e5, 5.0e5]), np.array([400.0, 160.0, 160.0])),
    )
    return Configuration(MountingSystem(body, mounts), AnalysisSettings())


def main() -> None:
    """Print the time of the 512-corner study, batched and looped, and the ratios."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--repeat', type=int, default=5)
    args = parser.parse_args()
    run = BenchRun(__file__)
    plan = make_plan(three_mount_config(), Tolerances(0.1), 'corners')
    assert plan.samples == 512
    corners = [plan.designs(i, i + 1) for i in range(plan.samples)]
    designs = plan.designs(0, plan.samples)
    references = [scipy_reference.design_of(designs, i) for i in range(plan.samples)]
    tolerance = plan.tra_tolerance

    def package_loop() -> None:
        for corner in corners:
            analyse_designs(corner, tolerance)

    def scipy_loop() -> None:
        for design in references:
            scipy_reference.study_analysis(design, tolerance)

    def batched() -> None:
        run_study(plan)

    results = run_study(plan)
    worst = max(float(np.max(np.abs(results.frequency_hz[i] / scipy_reference.study_analysis(
        references[i], tolerance)['frequency_hz'] - 1.0))) for i in range(plan.samples))
    versus_package = run.compared('package_loop_vs_batched',
                                  compare(package_loop, 1, batched, 1, args.repeat))
    versus_scipy = run.compared('scipy_loop_vs_batched',
                                compare(scipy_loop, 1, batched, 1, args.repeat))
    print(f'# bench_corners ({machine()})')
    print(f'512-corner study (3 mounts x 3 rates, +-10 %); median of {args.repeat} '
          'alternating rounds')
    for name, result in (('package N=1 per-corner loop', versus_package),
                         ('scipy per-corner loop', versus_scipy)):
        print(f'batched {format_time(result.candidate_s)} vs {name} '
              f'{format_time(result.baseline_s)} for all 512 corners: {result.ratio:.1f}x')
    print(f'agreement with scipy: frequencies {worst:.1e} rel; decoupled corners: '
          f'{int(results.decoupled.sum())} of 512')
    run.figures.update(agreement=worst, decoupled_corners=int(results.decoupled.sum()))
    run.write()


if __name__ == '__main__':
    main()
