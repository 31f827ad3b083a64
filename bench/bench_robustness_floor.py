"""
Benchmark the tolerance study against its floor: numpy's batched eigh of the same pencils.

Run: ``python bench/bench_robustness_floor.py [--samples 200000] [--rounds 5]
[--params-file FILE] [--profile]``.

The study (``studies.run_study`` and its ``robustness_document``, what ``mount-analysis
robustness`` runs: a Monte Carlo stiffness study, 10 % on every rate, chunks of 10,000)
generates each design, builds its M, K, C, solves K u = w^2 M u, evaluates the TRA status,
and takes the statistics. Its floor is the one thing it cannot avoid: the
eigen-solution of the 6x6 pencils. The baseline is ``numpy.linalg.eigh`` of the same pencils,
already mass-normalised (L^-1 K L^-T), in the same chunks. Both are timed in alternating
rounds; the figure is the study's cost per design over eigh's. ``--profile`` adds a cProfile
of one study run (top functions by own time). Wall and CPU time are both reported: on a
loaded machine the CPU time is the steadier of the two.
"""

from __future__ import annotations

import argparse
import cProfile
from pathlib import Path
import pstats
import sys
import time

import numpy as np

from benchtools import BenchRun, compare, format_time, machine
from mount_analysis.params import load_configuration
from mount_analysis.studies.statistics import robustness_document
from mount_analysis.studies.tolerance import make_plan, run_study, Tolerances

REPO_ROOT = Path(__file__).resolve().parent.parent

DEFAULT_ENGINE = REPO_ROOT / 'config' / 'focalized_hydraulic.yaml'
CHUNK = 10000


def pencils(plan, samples: int) -> list[np.ndarray]:
    """Return the mass-normalised stiffness matrices L^-1 K L^-T of the study, per chunk."""
    chunks = []
    for start, stop in plan.chunks(CHUNK):
        if start >= samples:
            break
        matrices = plan.designs(start, stop).matrices()
        inverse = np.linalg.inv(np.linalg.cholesky(matrices.M))
        chunks.append(np.ascontiguousarray(inverse @ matrices.K @ np.swapaxes(inverse, -1, -2)))
    return chunks


def main() -> int:
    """Print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--samples', type=int, default=200000)
    parser.add_argument('--rounds', type=int, default=5)
    parser.add_argument('--params-file', default=str(DEFAULT_ENGINE))
    parser.add_argument('--profile', action='store_true')
    arguments = parser.parse_args()
    run = BenchRun(__file__)
    config = load_configuration(arguments.params_file)
    plan = make_plan(config, Tolerances(stiffness=0.1), 'monte_carlo',
                     samples=arguments.samples, seed=1)
    chunks = pencils(plan, arguments.samples)
    print(machine())
    print(f'engine: {arguments.params_file}; {arguments.samples} designs in chunks of {CHUNK}')

    def floor() -> None:
        for chunk in chunks:
            np.linalg.eigh(chunk)

    def study() -> None:
        robustness_document(plan, run_study(plan, chunk_size=CHUNK))

    for clock, name in ((time.perf_counter, 'wall'), (time.process_time, 'CPU')):
        result = run.compared(f'{name.lower()}_eigh_floor_vs_study', compare(
            floor, arguments.samples, study, arguments.samples, repeat=arguments.rounds,
            clock=clock))
        print(f'{name} time: robustness study {format_time(result.candidate_s)}/design, numpy '
              f'batched eigh of the same pencils {format_time(result.baseline_s)}/design: the '
              f'study costs {1.0 / result.ratio:.2f}x its floor (median of per-round ratios)')
    if arguments.profile:
        profile = cProfile.Profile()
        profile.runcall(run_study, plan, CHUNK)
        pstats.Stats(profile).sort_stats('tottime').print_stats(15)
    run.figures['samples'] = arguments.samples
    run.write()
    return 0


if __name__ == '__main__':
    sys.exit(main())
