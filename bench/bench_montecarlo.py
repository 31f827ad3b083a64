"""
Designs per second of a 100,000-sample Monte Carlo tolerance study: batched vs per-design loops.

The study (+-10 % on every mount rate of the focalized engine, uniform samples) computes, per
design, the undamped modes with KED purity and the TRA residuals and decoupled flag.

- candidate: ``studies.run_study`` (sample generation, perturbation and batched analyses in
  chunks of 10,000 designs) on all samples;
- baseline 1: the same package code called one design at a time (N = 1) in a Python loop;
- baseline 2: a straightforward per-design scipy implementation (bench/scipy_reference.py)
  in a Python loop.

The loops run on the first ``--loop-designs`` samples and are extrapolated per design.
Target: batched at least 20x faster than the per-design loop.

Usage: ``python bench/bench_montecarlo.py [--samples N] [--loop-designs N] [--repeat R]``
"""

import argparse
from pathlib import Path

from benchtools import BenchRun, compare, machine
from mount_analysis.params import load_configuration
from mount_analysis.studies.tolerance import analyse_designs, make_plan, run_study, Tolerances
import numpy as np
import scipy_reference

REPO_ROOT = Path(__file__).resolve().parents[1]
TARGET = 20.0


def main() -> None:
    """Print designs/s of the batched study and of both loops, and the ratios."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--config', default=str(REPO_ROOT / 'config' / 'focalized_hydraulic.yaml'))
    parser.add_argument('--samples', type=int, default=100000)
    parser.add_argument('--loop-designs', type=int, default=2000)
    parser.add_argument('--repeat', type=int, default=5)
    args = parser.parse_args()
    run = BenchRun(__file__)
    config = load_configuration(args.config)
    plan = make_plan(config, Tolerances(0.1), 'monte_carlo', args.samples, seed=1)
    loop_count = min(args.loop_designs, args.samples)
    designs = plan.designs(0, loop_count)
    singles = [plan.designs(i, i + 1) for i in range(loop_count)]
    references = [scipy_reference.design_of(designs, i) for i in range(loop_count)]
    tolerance = plan.tra_tolerance

    def package_loop() -> None:
        for single in singles:
            analyse_designs(single, tolerance)

    def scipy_loop() -> None:
        for design in references:
            scipy_reference.study_analysis(design, tolerance)

    def batched() -> None:
        run_study(plan)

    # The three implementations agree on the looped designs.
    results = run_study(plan)
    worst = 0.0
    for i in range(0, loop_count, 10):
        reference = scipy_reference.study_analysis(references[i], tolerance)
        worst = max(worst, float(np.max(np.abs(results.frequency_hz[i]
                                               / reference['frequency_hz'] - 1.0))),
                    abs(results.stiffness_residual[i] - reference['stiffness_residual']))
        assert results.decoupled[i] == reference['decoupled']

    versus_package = compare(package_loop, loop_count, batched, args.samples, args.repeat)
    versus_scipy = compare(scipy_loop, loop_count, batched, args.samples, args.repeat)
    print(f'# bench_montecarlo ({machine()})')
    print(f'{args.samples} Monte Carlo designs batched (chunks of 10000) vs per-design loops '
          f'over {loop_count} designs, extrapolated; median of {args.repeat} alternating rounds')
    for name, result in (('package N=1 loop', versus_package), ('scipy loop', versus_scipy)):
        met = 'met' if result.ratio >= TARGET else 'NOT met'
        print(f'batched {1.0 / result.candidate_s:,.0f} designs/s vs {name} '
              f'{1.0 / result.baseline_s:,.0f} designs/s: {result.ratio:.1f}x '
              f'(target {TARGET:.0f}x: {met})')
    print(f'agreement with scipy: {worst:.1e} (frequencies rel, residuals abs)')
    run.compared('package_loop_vs_batched', versus_package)
    run.compared('scipy_loop_vs_batched', versus_scipy)
    run.figures.update(samples=args.samples, agreement=worst)
    run.write()


if __name__ == '__main__':
    main()
