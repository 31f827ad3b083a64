"""
Benchmark what tracking the mounts' compression amplitudes costs the node's torque path.

Run: ``python bench/bench_amplitude_tracking.py [--params-file FILE]``.

The ``operating amplitude`` status of ``/diagnostics`` needs each mount's compression range over
the window. The step's output product (modal outputs times the modal state) carries 2 n more
rows for it ([g_i^T q; -g_i^T q]) and one element-wise maximum keeps the range. In one process,
the same run:

1. the node's whole torque callback per message (message in, state out, response and mount
   forces published), which includes the tracking;
2. :meth:`Simulation.accept` per message (the exact step), which includes it too;
3. what the tracking adds to it: the output product with its 2 n compression rows against the
   same product without them, plus the maximum.

Printed: each per-call time, and the tracking as a share of the step and of the callback.
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys

from benchtools import BenchRun, median_per_call_us
import numpy as np

from mount_analysis.operating_point import operating_system
from mount_analysis.params import load_configuration
from mount_analysis.simulation import Simulation
from node_in_process import in_process_node

REPO_ROOT = Path(__file__).resolve().parents[1]
DEFAULT_ENGINE = REPO_ROOT / 'config' / 'focalized_hydraulic_dynamic.yaml'
STEP_NS = 1_000_000


def measure(path: Path) -> dict[str, float]:
    """Time the callback, the step and the tracking alone."""
    config = load_configuration(path)
    simulation = Simulation(operating_system(config).design(), config.node.frame_id)
    clock = {'stamp': 1}
    wrench = (0.0, 0.0, 0.0, 10.0, 0.0, 0.0)

    def step() -> None:
        clock['stamp'] += STEP_NS
        simulation.accept(clock['stamp'], '', wrench)

    extra = 2 * len(simulation.mount_names)
    outputs = simulation._modal_outputs  # (S + 6 n + 2 n, S), the modal route
    without = np.ascontiguousarray(outputs[:-extra])
    state = simulation._modal_state
    extremes = np.full(extra, -np.inf)
    computed = (outputs @ state).real

    def keep_range() -> None:
        np.maximum(extremes, computed[-extra:], out=extremes)

    figures = {'step_us': median_per_call_us(step, 20000),
               'product_us': median_per_call_us(lambda: (outputs @ state).real, 50000),
               'product_without_compression_us': median_per_call_us(
                   lambda: (without @ state).real, 50000),
               'maximum_us': median_per_call_us(keep_range, 50000),
               'mounts': len(simulation.mount_names)}
    figures['tracking_us'] = max(figures['product_us']
                                 - figures['product_without_compression_us'], 0.0) \
        + figures['maximum_us']
    with in_process_node(path, domain_offset=61) as (_, feed):
        figures['callback_us'] = median_per_call_us(feed, 5000)
    return figures


def main() -> int:
    """Print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--params-file', default=str(DEFAULT_ENGINE))
    arguments = parser.parse_args()
    path = Path(arguments.params_file)
    run = BenchRun(__file__)
    figures = measure(path)
    step, tracking, callback = (figures['step_us'], figures['tracking_us'],
                                figures['callback_us'])
    print(f'engine: {path.name} ({figures["mounts"]} mounts)')
    print(f'torque callback: {callback:.3g} us/message; exact step (Simulation.accept): '
          f'{step:.3g} us/message; both include the tracking')
    print(f'output product: {figures["product_us"]:.3g} us with the compression rows, '
          f'{figures["product_without_compression_us"]:.3g} us without; the maximum: '
          f'{figures["maximum_us"]:.3g} us')
    print(f'compression tracking: {tracking:.3g} us/message = {100 * tracking / step:.2g} % '
          f'of the step, {100 * tracking / callback:.2g} % of the callback')
    run.figures.update(figures, engine=path.name,
                       tracking_share_of_step=tracking / step,
                       tracking_share_of_callback=tracking / callback)
    run.write()
    return 0


if __name__ == '__main__':
    sys.exit(main())
