"""
A paced torque publisher process for the fault tests and the soak bench.

Run as ``python test/torque_stream.py --count N --rate HZ [options]`` with ROS_DOMAIN_ID and
ROS_AUTOMATIC_DISCOVERY_RANGE set (see :func:`rostest_utils.ros_environment`). It waits for a
subscriber on ``--topic``, publishes ``N`` geometry_msgs/WrenchStamped messages (reliable,
keep-last 1000, the node's stream QoS) with stamps ``start + k * step`` and a harmonic roll
torque, paced at ``HZ`` messages per second (0: as fast as possible), waits until every
message is acknowledged by the subscribers and prints one JSON line on stdout::

    {"sent": N, "seconds": publish time, "rate_hz": achieved rate, "acked": true}

``--duration S`` streams for ``S`` seconds instead of a count (the soak bench). SIGINT or
SIGTERM stop the stream early; the summary is printed all the same. Separate from the test
process so that publishing and counting the responses run on two cores.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import time

NANOSECONDS = 1_000_000_000


def parse(arguments: list[str] | None = None) -> argparse.Namespace:
    """Return the command-line options."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--count', type=int, default=0, help='messages to send')
    parser.add_argument('--duration', type=float, default=0.0,
                        help='seconds to stream (instead of --count)')
    parser.add_argument('--rate', type=float, default=0.0, help='messages/s, 0: no pacing')
    parser.add_argument('--start-ns', type=int, default=1000 * NANOSECONDS,
                        help='first stamp (ns)')
    parser.add_argument('--step-ns', type=int, default=1_000_000, help='stamp step (ns)')
    parser.add_argument('--frame', default='powertrain', help='header frame_id')
    parser.add_argument('--topic', default='/torque')
    parser.add_argument('--wait-s', type=float, default=20.0,
                        help='longest wait for a subscriber and for the acknowledgements')
    return parser.parse_args(arguments)


class Stream:
    """
    Publish paced torque messages on one topic.

    Parameters
    ----------
    options : argparse.Namespace
        From :func:`parse`.

    """

    def __init__(self, options: argparse.Namespace) -> None:
        import rclpy
        from geometry_msgs.msg import WrenchStamped
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
        from rclpy.signals import SignalHandlerOptions

        self.options = options
        self.context = rclpy.Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(f'torque_stream_{os.getpid()}', context=self.context)
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                         reliability=ReliabilityPolicy.RELIABLE)
        self.publisher = self.node.create_publisher(WrenchStamped, options.topic, qos)
        self.message = WrenchStamped()
        self.message.header.frame_id = options.frame
        self.sent = 0
        self.stopped = False

    def wait_for_subscriber(self) -> bool:
        """Wait up to ``--wait-s`` for a subscriber; return whether one is there."""
        end = time.monotonic() + self.options.wait_s
        while self.publisher.get_subscription_count() == 0:
            if time.monotonic() > end or self.stopped:
                return False
            time.sleep(0.05)
        time.sleep(0.3)  # let the reliable match complete on both sides
        return True

    def publish_one(self) -> None:
        """Publish message number ``self.sent``."""
        options = self.options
        stamp = options.start_ns + self.sent * options.step_ns
        header = self.message.header.stamp
        header.sec, header.nanosec = divmod(stamp, NANOSECONDS)
        self.message.wrench.torque.x = 50.0 * math.sin(2.0 * math.pi * 30.0 * stamp * 1e-9)
        self.publisher.publish(self.message)
        self.sent += 1

    def run(self) -> dict[str, object]:
        """Publish the stream and return the summary."""
        options = self.options
        if not self.wait_for_subscriber():
            return {'sent': 0, 'seconds': 0.0, 'rate_hz': 0.0, 'acked': False,
                    'error': 'no subscriber'}
        start = time.monotonic()
        end = start + options.duration if options.duration > 0 else math.inf
        count = options.count if options.count > 0 else sys.maxsize
        while self.sent < count and not self.stopped:
            now = time.monotonic()
            if now >= end:
                break
            if options.rate > 0:
                due = min(count, int((now - start) * options.rate) + 1)
                if self.sent >= due:
                    time.sleep(min(0.001, (self.sent + 1) / options.rate - (now - start)))
                    continue
                while self.sent < due:
                    self.publish_one()
            else:
                self.publish_one()
        seconds = time.monotonic() - start
        acked = self.publisher.wait_for_all_acked(rclpy_duration(options.wait_s))
        return {'sent': self.sent, 'seconds': seconds,
                'rate_hz': self.sent / seconds if seconds > 0 else 0.0, 'acked': bool(acked)}

    def close(self) -> None:
        """Destroy the node and shut the context down."""
        import rclpy

        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def rclpy_duration(seconds: float) -> object:
    """Return an rclpy Duration of ``seconds``."""
    from rclpy.duration import Duration

    return Duration(nanoseconds=int(seconds * NANOSECONDS))


def main(arguments: list[str] | None = None) -> int:
    """Publish the stream, print the summary JSON and return 0 (1 without a subscriber)."""
    options = parse(arguments)
    stream = Stream(options)

    def stop(signum: int, frame: object) -> None:
        stream.stopped = True

    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    try:
        summary = stream.run()
    finally:
        stream.close()
    print(json.dumps(summary), flush=True)
    return 0 if summary['sent'] else 1


if __name__ == '__main__':
    sys.exit(main())
