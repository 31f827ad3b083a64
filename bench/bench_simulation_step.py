"""
Benchmark the node's simulation step in-process: regular against real-clock (jittered) stamps.

Run: ``python bench/bench_simulation_step.py [--messages 20000] [--rounds 5]
[--params-file FILE]``.

A torque publisher that stamps with its clock (``get_clock().now()``) makes every step a few
microseconds different. The baseline is the cached augmented-matrix expm per step size
(``Simulation(stepping='expm')``, how every step was computed before the modal stepping):
it misses its cache on every jittered message. The candidate is the default (modal stepping,
one eigen-decomposition per model). Both run on the same stamps, in alternating rounds; the
figures are medians of wall and CPU time per message. 'BLAS free' is the baseline without a
thread limit (as the node ran before), the others run with BLAS limited to one thread as the
node does now.
"""

from __future__ import annotations

import argparse
from pathlib import Path
import statistics
import sys
import time

from benchtools import BenchRun
import numpy as np
from threadpoolctl import threadpool_limits

from mount_analysis.params import load_configuration
from mount_analysis.simulation import Simulation

REPO_ROOT = Path(__file__).resolve().parents[1]

DEFAULT_ENGINE = REPO_ROOT / 'config' / 'focalized_hydraulic.yaml'
STEP_NS = 10_000_000


def stamp_streams(count: int, seed: int = 0) -> dict[str, list[int]]:
    """Return regular 10 ms stamps and the same with 1-50 us of clock jitter."""
    regular = 1_700_000_000 * 10**9 + STEP_NS * np.arange(count, dtype=np.int64)
    jitter = np.random.default_rng(seed).integers(1_000, 50_000, count)
    return {'regular': regular.tolist(), 'jittered': (regular + jitter).tolist()}


def per_message(config, stamps: list[int], stepping: str) -> tuple[float, float]:
    """Return (wall, CPU) seconds per accepted message of a fresh simulation on ``stamps``."""
    simulation = Simulation(config.system.design(), config.node.frame_id, stepping=stepping)
    wrench = (0.0, 0.0, 0.0, 10.0, 0.0, 0.0)
    accept = simulation.accept
    frame = config.node.frame_id
    wall, cpu = time.perf_counter(), time.process_time()
    for stamp in stamps:
        accept(stamp, frame, wrench)
    return ((time.perf_counter() - wall) / len(stamps),
            (time.process_time() - cpu) / len(stamps))


# The thread-limited cases run first: OpenBLAS threads once woken keep spinning for a while,
# which would bill their CPU to whatever runs next.
CASES = (('expm cache', 'expm', 1), ('modal', 'auto', 1),
         ('expm cache, BLAS free', 'expm', None))


def measure(config, count: int, rounds: int) -> dict[tuple[str, str], tuple[float, float]]:
    """Return the median (wall, CPU) per message of every case and stamp stream."""
    streams = stamp_streams(count)
    times: dict[tuple[str, str], list[tuple[float, float]]] = {}
    for name, stepping, threads in CASES:
        with threadpool_limits(limits=threads):
            for _ in range(rounds):
                for kind, stamps in streams.items():
                    result = per_message(config, stamps, stepping)
                    times.setdefault((name, kind), []).append(result)
    return {key: (statistics.median(v[0] for v in values),
                  statistics.median(v[1] for v in values)) for key, values in times.items()}


def main() -> int:
    """Print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--messages', type=int, default=20000)
    parser.add_argument('--rounds', type=int, default=5)
    parser.add_argument('--params-file', default=str(DEFAULT_ENGINE))
    arguments = parser.parse_args()
    run = BenchRun(__file__)
    config = load_configuration(arguments.params_file)
    stepping = Simulation(config.system.design(), config.node.frame_id).stepping
    print(f'engine: {arguments.params_file} (stepping {stepping}); {arguments.messages} '
          f'messages, 10 ms steps, jitter 1-50 us; median of {arguments.rounds} rounds')
    figures = measure(config, arguments.messages, arguments.rounds)
    for name, _, _ in CASES:
        wall_regular, cpu_regular = figures[(name, 'regular')]
        wall_jitter, cpu_jitter = figures[(name, 'jittered')]
        print(f'{name:>22}: regular {wall_regular * 1e6:6.2f} us wall / {cpu_regular * 1e6:6.2f}'
              f' us CPU, jittered {wall_jitter * 1e6:6.2f} us wall / {cpu_jitter * 1e6:6.2f} us '
              f'CPU per message; jittered / regular {wall_jitter / wall_regular:.2f}x')
        run.figures[name] = {'regular_wall_s': wall_regular, 'regular_cpu_s': cpu_regular,
                             'jittered_wall_s': wall_jitter, 'jittered_cpu_s': cpu_jitter}
    old = figures[('expm cache, BLAS free', 'jittered')][0]
    new = figures[('modal', 'jittered')][0]
    print(f'jittered stamps: modal {old / new:.1f}x faster than the expm cache (BLAS free)')
    run.figures.update(stepping=stepping, messages=arguments.messages)
    run.write()
    return 0


if __name__ == '__main__':
    sys.exit(main())
