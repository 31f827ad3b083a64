"""
What the node's CDR bytes path and its own warning throttle save, measured in this process.

Run: ``python bench/bench_codec.py [--messages 20000] [--rounds 5] [--calls 500]
[--params-file FILE] [--clock cpu|wall]``.

Torque path, per message, with everything published (``~/response`` and every mount force, to
no subscriber), BLAS limited to one thread, every message stamped with the clock:

- baseline: the path through rclpy's message conversion, as a node with a typed subscription
  and message publishers runs it: the torque message's CDR bytes deserialised to a
  ``WrenchStamped`` (what rclpy does for a subscription that is not raw), its fields read, the
  same simulation step of the same node, a ``JointState`` and one ``WrenchStamped`` per mount
  filled and published as message objects (rclpy converts and serialises them);
- candidate: the node's own torque path (``MountAnalysisNode._simulate``): the bytes decoded by
  ``ros/cdr.py``, the outputs encoded from fixed-layout templates and published as bytes.

Throttled warning, per suppressed call: rclpy's ``logger.warning(...,
throttle_duration_sec=5)`` after its first, logged, call (rclpy finds the caller before it
looks at the throttle) against ``ros/throttle.py``'s ``Throttle.due`` (no logger call when it
says no).

The two sides of each figure run in alternating rounds of the same process
(``benchtools.compare``); the figures are medians over the rounds, in CPU time of this process
by default (``--clock wall``: wall time), which a shared machine's load disturbs less.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import sys
import time
from typing import Any, Callable

from benchtools import BenchRun, Comparison, compare, format_time, machine
from geometry_msgs.msg import WrenchStamped
from mount_analysis.model import DOF_NAMES
import numpy as np
import rclpy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from threadpoolctl import threadpool_limits

REPO_ROOT = Path(__file__).resolve().parents[1]
DEFAULT_ENGINE = REPO_ROOT / 'config' / 'focalized_hydraulic.yaml'
NANOSECONDS = 10**9
THROTTLE_S = 5.0
CLOCKS = {'cpu': time.process_time, 'wall': time.perf_counter}


def message_objects_path(node: Any) -> Callable[[bytes], None]:
    """
    Return the baseline torque path on ``node``: rclpy's message conversions at both ends.

    Each call takes one torque message as CDR bytes, converts it to a message object, steps
    the node's simulation and publishes the outputs as filled message objects.
    """
    response = JointState()
    response.header.frame_id = node._config.node.frame_id
    response.name = list(DOF_NAMES)
    forces = [WrenchStamped() for _ in node._mount_outputs]
    for force in forces:
        force.header.frame_id = node._config.node.frame_id

    def take(data: bytes) -> None:
        message = deserialize_message(data, WrenchStamped)
        stamp, force, torque = message.header.stamp, message.wrench.force, message.wrench.torque
        wrench = (force.x, force.y, force.z, torque.x, torque.y, torque.z)
        stamp_ns = stamp.sec * NANOSECONDS + stamp.nanosec
        simulation = node._simulation
        if simulation.check(stamp_ns, message.header.frame_id, wrench) is not None:
            raise RuntimeError('the baseline was given a message the node drops')
        result = simulation.accept(stamp_ns, message.header.frame_id, wrench)
        response.header.stamp = stamp
        response.position = result.position.tolist()
        response.velocity = result.velocity.tolist()
        response.effort = result.effort.tolist()
        node._response_publisher.publish(response)
        for publisher, output, row in zip(node._mount_outputs, forces,
                                          result.mount_wrenches.tolist()):
            output.header.stamp = stamp
            output.wrench.force.x, output.wrench.force.y, output.wrench.force.z = row[:3]
            output.wrench.torque.x, output.wrench.torque.y, output.wrench.torque.z = row[3:]
            publisher.publish(output)

    return take


def torque_path_costs(path: Path, messages: int, rounds: int,
                      clock: Callable[[], float]) -> Comparison:
    """Return the torque path's Comparison (baseline: message objects; candidate: bytes)."""
    from mount_analysis.ros.cdr import wrench_stamped_encoder
    from mount_analysis.ros.node import MountAnalysisNode

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=150 + os.getpid() % 80,
               args=['--ros-args', '--params-file', str(path), '--log-level', 'warn'])
    try:
        node = MountAnalysisNode(context=context)
        encoder = wrench_stamped_encoder(node._config.node.frame_id)
        wrench = np.array([0.0, 0.0, 0.0, 10.0, 0.0, 0.0])
        ros_clock = node.get_clock()
        baseline_take = message_objects_path(node)

        def stamped() -> bytes:
            return encoder.encode(*divmod(ros_clock.now().nanoseconds, NANOSECONDS), wrench)

        def baseline() -> None:
            for _ in range(messages):
                baseline_take(stamped())

        def candidate() -> None:
            for _ in range(messages):
                node._simulate(stamped())

        with threadpool_limits(limits=1):
            result = compare(baseline, messages, candidate, messages, rounds, clock)
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    return result


def throttle_costs(calls: int, rounds: int, clock: Callable[[], float]) -> Comparison:
    """Return the suppressed warning's Comparison (baseline: rclpy's throttle; candidate: ours)."""
    from mount_analysis.ros.throttle import Throttle

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=150 + os.getpid() % 80)
    try:
        node = rclpy.create_node(f'bench_codec_{os.getpid()}', context=context)
        logger = node.get_logger()
        throttle = Throttle(THROTTLE_S)

        def rclpy_throttled() -> None:
            for _ in range(calls):
                logger.warning('dropped a torque message (bench)',
                               throttle_duration_sec=THROTTLE_S)

        def own_throttle() -> None:
            for _ in range(calls):
                if throttle.due('bench'):
                    logger.warning('dropped a torque message (bench)')

        result = compare(rclpy_throttled, calls, own_throttle, calls, rounds, clock)
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    return result


def main() -> int:
    """Print and record the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--messages', type=int, default=20000,
                        help='torque messages per round and side')
    parser.add_argument('--rounds', type=int, default=5)
    parser.add_argument('--calls', type=int, default=500,
                        help='suppressed warnings per round and side')
    parser.add_argument('--params-file', default=str(DEFAULT_ENGINE))
    parser.add_argument('--clock', choices=sorted(CLOCKS), default='cpu')
    arguments = parser.parse_args()
    run = BenchRun(__file__)
    path = Path(arguments.params_file)
    print(machine())
    print(f'engine: {path.name}; {arguments.messages} messages and {arguments.calls} '
          f'suppressed warnings per round, median of {arguments.rounds} alternating rounds; '
          f'{arguments.clock} time; load average '
          f'{" ".join(f"{v:.2f}" for v in os.getloadavg())}', flush=True)
    clock = CLOCKS[arguments.clock]
    path_result = torque_path_costs(path, arguments.messages, arguments.rounds, clock)
    print(f'torque path, everything published: message objects '
          f'{format_time(path_result.baseline_s)}/message, CDR bytes '
          f'{format_time(path_result.candidate_s)}/message: {path_result.ratio:.2f}x',
          flush=True)
    throttle_result = throttle_costs(arguments.calls, arguments.rounds, clock)
    print(f'suppressed warning: rclpy throttle_duration_sec '
          f'{format_time(throttle_result.baseline_s)}/call, ros/throttle.py '
          f'{format_time(throttle_result.candidate_s)}/call: {throttle_result.ratio:.0f}x')
    run.compared('torque_path_objects_vs_bytes', path_result)
    run.compared('suppressed_warning_rclpy_vs_throttle', throttle_result)
    run.figures.update(engine=path.name, messages=arguments.messages, calls=arguments.calls,
                       clock=arguments.clock)
    run.write()
    return 0


if __name__ == '__main__':
    sys.exit(main())
