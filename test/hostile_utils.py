"""
Helpers of the hostile-input tests: a node process with a raw torque publisher and watchers.

:class:`HostileRig` starts the node as its own process (optionally recording under a test
directory) and gives the test side a torque publisher that sends stamps exactly as given
(negative seconds, unnormalised nanoseconds), the response stamps received, the services and
the diagnostics.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
import signal
from typing import Any, Mapping, Sequence

from fault_utils import DiagnosticsWatcher, NODE, NodeServices
from geometry_msgs.msg import WrenchStamped
from mount_analysis.params import load_configuration
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rostest_utils import domain_id, start_node, TestClient, wait_for_service_process
from sensor_msgs.msg import JointState

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'focalized_hydraulic.yaml'
RELIABLE = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)


def isolated_context(offset: int) -> Any:
    """Return an initialised rclpy context on this test's own domain, loopback only."""
    import rclpy

    domain = domain_id(offset)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ['ROS_DOMAIN_ID'] = str(domain)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    return context


def recording_arguments(directory: str | Path, path: str | Path = '') -> list[str]:
    """Return the ``-p`` options of a node recording to ``path`` under ``directory``."""
    arguments = ['-p', f'record.directory:={directory}']
    if path:
        arguments += ['-p', f'record.path:={path}']
    return arguments


def decouple_variables(fields: Sequence[str] = ('position', 'stiffness')) -> list[str]:
    """Return ~/decouple variables: every component of ``fields`` of every mount, +-20 %."""
    config = load_configuration(CONFIG)
    variables = []
    for mount in config.system.mounts:
        for field in fields:
            for index, value in enumerate(getattr(mount, field)):
                spread = max(abs(float(value)) * 0.2, 0.01 if field == 'position' else 1.0)
                low, high = float(value) - spread, float(value) + spread
                if field in ('stiffness', 'damping'):
                    low = max(low, 0.0)
                variables.append(f'mounts.{mount.name}.{field}[{index}]={low:.6g}:{high:.6g}')
    return variables


class HostileRig:
    """
    The node as its own process, and a test client that talks to it.

    Parameters
    ----------
    offset : int
        Domain offset (each test its own).
    extra : sequence of str
        More ``--ros-args`` of the node.
    params_file : path, optional
        Default: the focalized hydraulic engine.

    """

    def __init__(self, offset: int, extra: Sequence[str] = (),
                 params_file: str | Path | None = CONFIG) -> None:
        self.domain = domain_id(offset)
        self.process = start_node(self.domain, params_file, list(extra))
        self.client = TestClient(self.domain, f'hostile_tester{offset}')
        try:
            wait_for_service_process(self.client, f'{NODE}/reset', self.process)
            self.services = NodeServices(self.client)
            self.diagnostics = DiagnosticsWatcher(self.client.node)
            node = self.client.node
            self.torque = node.create_publisher(WrenchStamped, '/torque', RELIABLE)
            self.stamps: list[int] = []
            self.subscription = node.create_subscription(
                JointState, f'{NODE}/response', self._on_response, RELIABLE)
            assert self.client.spin_until(
                lambda: self.torque.get_subscription_count() > 0
                and self.subscription.get_publisher_count() > 0, 20.0)
        except BaseException:
            self.close()
            raise

    def _on_response(self, message: JointState) -> None:
        stamp = message.header.stamp
        self.stamps.append(stamp.sec * 1_000_000_000 + stamp.nanosec)

    def send(self, sec: int, nanosec: int, torque: float = 1.0) -> None:
        """Publish one torque message with exactly these stamp fields."""
        message = WrenchStamped()
        message.header.stamp.sec, message.header.stamp.nanosec = sec, nanosec
        message.header.frame_id = 'powertrain'
        message.wrench.torque.x = float(torque)
        self.torque.publish(message)

    def send_ns(self, stamps_ns: Sequence[int]) -> None:
        """Publish well-formed messages at these stamps (ns)."""
        for stamp in stamps_ns:
            self.send(*divmod(int(stamp), 1_000_000_000))

    def wait_responses(self, count: int, timeout: float = 20.0) -> bool:
        """Spin until ``count`` responses have arrived."""
        return self.client.spin_until(lambda: len(self.stamps) >= count, timeout)

    def diagnostic_values(self, predicate: Any = None, timeout: float = 10.0) -> Mapping[str, str]:
        """Return the diagnostics key-values (the first status satisfying ``predicate``)."""
        return self.diagnostics.wait_for(self.client, predicate or (lambda found: True),
                                         timeout)

    def document(self, name: str) -> dict[str, Any]:
        """Return the JSON of a successful Trigger service."""
        response = self.services.trigger(name)
        assert response.success, response.message
        return json.loads(response.message)

    def stop(self) -> int:
        """SIGINT the node; return its exit status."""
        return self.process.stop(signal.SIGINT)

    def close(self) -> None:
        """Close the client and the node process."""
        self.client.close()
        self.process.close()
