"""
Benchmark what ``~/markers`` costs the node, against the node's own torque callback.

Run: ``python bench/bench_markers.py [--params-file FILE] [--rate-hz 30]``.

In one process, one node (publishing to no subscriber), the same run:

1. the node's whole torque callback per message (message in, state out, response and mount
   forces published), which includes the markers' per-message hook;
2. that hook alone (:meth:`MarkerPublisher.step`, keeping the latest state);
3. one marker frame: the MarkerArray of the scene (the moving markers built, the static ones
   of the model restamped) and published (serialised), as the timer does at
   ``visualization.rate_hz``;
4. the same frame with the static markers built anew, for comparison.

Printed: each per-call time, the hook as a share of the callback, and the frames' share of one
core at the given rate against the callback's share at 2,000 messages/s.
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys

from benchtools import BenchRun, median_per_call_us
import numpy as np

from mount_analysis.params import default_config_path
from node_in_process import in_process_node

MESSAGE_RATE_HZ = 2000.0


def measure(path: Path) -> dict[str, float]:
    """Time the callback, the hook and a frame on one in-process node."""
    from mount_analysis.ros.markers import scene_markers

    with in_process_node(path, domain_offset=60) as (node, feed):
        markers = node._markers
        position = np.linspace(1e-4, 6e-4, 6)
        now = node.get_clock().now().to_msg()

        def frame():
            markers.publisher.publish(scene_markers(markers._scene, 20.0 * position, now,
                                                    static=markers._static))

        return {'callback_us': median_per_call_us(feed, 5000),
                'hook_us': median_per_call_us(lambda: markers.step(1, position), 20000),
                'frame_us': median_per_call_us(frame, 300),
                'uncached_frame_us': median_per_call_us(lambda: markers.publisher.publish(
                    scene_markers(markers._scene, 20.0 * position, now)), 300),
                'markers': len(scene_markers(markers._scene, position, now).markers)}


def main() -> int:
    """Print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--params-file', help='engine (default: the built-in one)')
    parser.add_argument('--rate-hz', type=float, default=30.0, help='marker rate (Hz)')
    arguments = parser.parse_args()
    path = Path(arguments.params_file) if arguments.params_file else default_config_path()
    run = BenchRun(__file__)
    figures = measure(path)
    callback, hook, frame = figures['callback_us'], figures['hook_us'], figures['frame_us']
    print(f'engine: {path.name}; one frame has {figures["markers"]} markers')
    print(f'torque callback: {callback:.3g} us/message (includes the marker hook)')
    print(f'marker hook: {hook:.3g} us/message = {100 * hook / callback:.2g} % of the callback')
    print(f'marker frame (build + publish): {frame:.3g} us = {frame / callback:.2g} callbacks; '
          f'static markers rebuilt every frame: {figures["uncached_frame_us"]:.3g} us '
          f'({figures["uncached_frame_us"] / frame:.2g}x)')
    frames_share = frame * 1e-6 * arguments.rate_hz
    messages_share = callback * 1e-6 * MESSAGE_RATE_HZ
    print(f'at {arguments.rate_hz:g} Hz: {100 * frames_share:.2g} % of a core, against '
          f'{100 * messages_share:.2g} % for {MESSAGE_RATE_HZ:g} torque messages/s '
          f'(ratio {frames_share / messages_share:.2g})')
    run.figures.update(figures, engine=path.name)
    run.write()
    return 0


if __name__ == '__main__':
    sys.exit(main())
