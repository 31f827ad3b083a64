"""
The node in this process, fed torque messages directly: for the benches of its callback.

:func:`in_process_node` makes one :class:`~mount_analysis.ros.node.MountAnalysisNode` on its own
context (publishing to no subscriber) and yields it with a function that sends it the next
torque message, 1 ms after the previous one, through the torque callback exactly as rclpy
would (its CDR bytes, as the raw subscription takes them, with the message info of a single
publisher).
"""

from __future__ import annotations

from contextlib import contextmanager
import os
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np
import rclpy

STEP_NS = 1_000_000


@contextmanager
def in_process_node(path: Path, domain_offset: int) -> Iterator[tuple[Any, Callable[[], None]]]:
    """Yield (node, feed): the node on ``path`` and a call that sends it one torque message."""
    from mount_analysis.ros.node import MountAnalysisNode

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=1 + (os.getpid() + domain_offset) % 100,
               args=['--ros-args', '--params-file', str(path), '--log-level', 'warn'])
    node = MountAnalysisNode(context=context)
    from mount_analysis.ros.cdr import wrench_stamped_encoder

    encoder = wrench_stamped_encoder('powertrain')
    wrench = np.array([0.0, 0.0, 0.0, 10.0, 0.0, 0.0])
    sent = {'count': 0}

    def feed() -> None:
        sent['count'] += 1
        stamp_ns = 1 + sent['count'] * STEP_NS
        message = encoder.encode(*divmod(stamp_ns, 10**9), wrench)
        node._on_torque(message, {'publication_sequence_number': sent['count']})

    try:
        yield node, feed
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)
