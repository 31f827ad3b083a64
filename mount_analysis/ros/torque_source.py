"""
The ``torque_source`` node: publishes a crank-torque signal on ``torque``, then exits.

``ros2 run mount_analysis torque_source --ros-args -p mode:=engine_order -p rpm:=800.0`` (or
``python -m mount_analysis.ros.torque_source ...``). It waits (up to ``wait_for_subscriber_s``) for
a subscriber so that no sample is lost, then publishes ``duration * rate_hz`` samples of
geometry_msgs/WrenchStamped (torque about ``torque_axis``, zero force; reliable, keep-last 1000)
stamped ``start + k * period`` from the node clock, where the period is ``1 / rate_hz`` rounded to
whole nanoseconds so that every step has the same size. Samples go out in real time; after the last
one it waits for the subscribers' acknowledgements and exits with 0. Signals: see
:mod:`mount_analysis.torque_signals`.
"""

from __future__ import annotations

import array

import sys
from typing import Any

from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import ParameterDescriptor
import rclpy
from rclpy.duration import Duration
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from mount_analysis import torque_signals
from mount_analysis.ros.spinning import shut_down, stop_on_signals
from mount_analysis.ros.usage import print_usage_if_asked, torque_source_usage

PARAMETERS: tuple[tuple[str, Any, str], ...] = (
    ('mode', 'harmonic', 'Signal: harmonic, sweep, impulse or engine_order.'),
    ('rate_hz', 1000.0, 'Sample rate (Hz).'),
    ('duration', 5.0, 'Length of the signal (s); also the sweep length.'),
    ('amplitude', 50.0, 'Torque amplitude (N m): harmonic, sweep, engine_order fundamental.'),
    ('frequency_hz', 10.0, 'Frequency of the harmonic torque (Hz).'),
    ('f0_hz', 5.0, 'Start frequency of the sweep (Hz).'),
    ('f1_hz', 100.0, 'End frequency of the sweep (Hz).'),
    ('impulse', 1.0, 'Impulse (N m s), sent as one sample of impulse * rate_hz.'),
    ('rpm', 800.0, 'Engine speed for engine_order (rev/min).'),
    ('cylinders', 6, 'Cylinders of the four-stroke engine for engine_order.'),
    ('order', 0.0, 'Fundamental engine order (per revolution); 0: the firing order '
                   'cylinders / 2.'),
    ('harmonics', 1, 'Harmonics of the engine order to add (amplitude / h each).'),
    ('torque_axis', [1.0, 0.0, 0.0], 'Axis of the torque in the body frame (normalised).'),
    ('frame_id', 'powertrain', 'frame_id of the published messages.'),
    ('wait_for_subscriber_s', 10.0, 'How long to wait for a subscriber before starting (s).'),
)
MAX_TIMER_HZ = 500.0
ACK_TIMEOUT_S = 5.0
SPIN_POLL_S = 0.1


def _as_declared(name: str, default: Any, value: Any) -> Any:
    """
    Return ``value`` in the type of ``default``: integers are accepted for doubles.

    Raises
    ------
    ValueError
        Naming the parameter and the expected type, for a value of another type.

    """
    def number(item: Any) -> bool:
        return isinstance(item, (int, float)) and not isinstance(item, bool)

    if isinstance(default, float) and number(value):
        return float(value)
    if isinstance(default, list) and isinstance(value, (list, tuple, array.array)) and \
            all(number(item) for item in value):
        return [float(item) for item in value]
    if type(value) is type(default):
        return value
    raise ValueError(f'{name} must be of type {type(default).__name__}, got {value!r}')


class TorqueSource(Node):
    """
    Publish one torque signal in real time and report when done.

    Raises
    ------
    ValueError
        At construction, for parameters that make no signal.

    """

    def __init__(self) -> None:
        super().__init__('torque_source')
        values = {}
        for name, default, description in PARAMETERS:
            declared = self.declare_parameter(
                name, default, ParameterDescriptor(description=description, dynamic_typing=True))
            values[name] = _as_declared(name, default, declared.value)
        rate = float(values['rate_hz'])
        if not rate > 0.0 or not values['duration'] > 0.0:
            raise ValueError('rate_hz and duration must be positive')
        count = max(1, int(round(values['duration'] * rate)))
        self._samples = torque_signals.signal(values['mode'], count, rate, values).tolist()
        axis = [float(v) for v in values['torque_axis']]
        norm = sum(v * v for v in axis) ** 0.5
        if len(axis) != 3 or norm == 0.0:
            raise ValueError('torque_axis must be a non-zero 3-vector')
        self._axis = [v / norm for v in axis]
        self._period_ns = int(round(1e9 / rate))
        self._wait_ns = int(values['wait_for_subscriber_s'] * 1e9)
        self._message = WrenchStamped()
        self._message.header.frame_id = values['frame_id']
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                         reliability=ReliabilityPolicy.RELIABLE)
        self._publisher = self.create_publisher(WrenchStamped, 'torque', qos)
        self._created_ns = self.get_clock().now().nanoseconds
        self._start_ns: int | None = None
        self._next = 0
        self.done = False
        self._timer = self.create_timer(1.0 / min(rate, MAX_TIMER_HZ), self._tick)
        self.get_logger().info(
            f'{values["mode"]}: {count} samples at {rate:g} Hz, waiting for a subscriber')

    @property
    def published(self) -> int:
        """Return the number of samples published so far."""
        return self._next

    def _tick(self) -> None:
        """Start once a subscriber is there, then publish every sample that is due."""
        now = self.get_clock().now().nanoseconds
        if self._start_ns is None:
            if (self._publisher.get_subscription_count() == 0
                    and now - self._created_ns < self._wait_ns):
                return
            if self._publisher.get_subscription_count() == 0:
                self.get_logger().warning('no subscriber on torque; publishing anyway')
            self._start_ns = now
        due = min(len(self._samples), (now - self._start_ns) // self._period_ns + 1)
        message, axis = self._message, self._axis
        for k in range(self._next, due):
            stamp = self._start_ns + k * self._period_ns
            message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp, 10**9)
            value = self._samples[k]
            torque = message.wrench.torque
            torque.x, torque.y, torque.z = value * axis[0], value * axis[1], value * axis[2]
            self._publisher.publish(message)
        self._next = max(self._next, due)
        if self._next == len(self._samples):
            self._timer.cancel()
            acked = self._publisher.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT_S))
            if not acked:
                self.get_logger().warning('not every sample was acknowledged')
            self.get_logger().info(f'published {self._next} samples')
            self.done = True


def main(args: list[str] | None = None) -> int:
    """Publish the configured signal and exit (0 when done or interrupted, 1 on bad input)."""
    if print_usage_if_asked(args, lambda: torque_source_usage(PARAMETERS)):
        return 0
    stop = stop_on_signals()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    code = 0
    try:
        node = TorqueSource()
        while not (node.done or stop.is_set()):
            rclpy.spin_once(node, timeout_sec=SPIN_POLL_S)
    except (ValueError, ParameterException) as error:
        rclpy.logging.get_logger('torque_source').error(f'invalid parameters: {error}')
        code = 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        shut_down(node)
    return code


if __name__ == '__main__':
    sys.exit(main())
