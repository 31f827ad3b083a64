"""
The lifecycle node in its own process, driven through ``~/change_state`` from the test's.

Torque is simulated only between activate and deactivate (counted on ``~/response`` and in
``/diagnostics``), a recording opened by activate is complete and replays after deactivate,
cleanup releases the parameters (configure reads them again), and invalid parameters make
configure fail with the reason, the node staying unconfigured.
"""

from pathlib import Path
import signal

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
from mount_analysis.logs.check import check
from mount_analysis.logs.reader import read_log
import pytest
from rcl_interfaces.srv import ListParameters
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rostest_utils import domain_id, RosProcess, TestClient
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool

pytestmark = pytest.mark.ros

NODE = '/mount_analysis'
MODULE = 'mount_analysis.ros.lifecycle_node'
STREAM_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
STEP_NS = 2_000_000
ACTIVE_MESSAGES = 300
IDLE_MESSAGES = 50


class Managed:
    """The test side of one lifecycle node process: transitions, torque, counts."""

    def __init__(self, domain: int, arguments: list[str]) -> None:
        self.process = RosProcess(MODULE, ['--ros-args', *arguments], domain)
        self.client = TestClient(domain, 'lifecycle_tester')
        node = self.client.node
        self.change_client = node.create_client(ChangeState, f'{NODE}/change_state')
        ready = self.client.spin_until(
            lambda: self.change_client.service_is_ready() or self.process.returncode is not None,
            30.0)
        assert ready and self.process.returncode is None, self.process.stderr()
        self.torque = node.create_publisher(WrenchStamped, '/torque', STREAM_QOS)
        self.responses: list[JointState] = []
        self.diagnostics: list[DiagnosticArray] = []
        self.response_subscription = node.create_subscription(
            JointState, f'{NODE}/response', self.responses.append, STREAM_QOS)
        node.create_subscription(DiagnosticArray, '/diagnostics', self.diagnostics.append, 10)
        self.next_stamp_ns = 10**9

    def change(self, transition: int) -> bool:
        """Ask for ``transition``; return whether it succeeded."""
        future = self.change_client.call_async(
            ChangeState.Request(transition=Transition(id=transition)))
        assert self.client.spin_until(future.done, 30.0), 'change_state did not answer'
        return future.result().success

    def state(self) -> int:
        """Return the node's lifecycle state id."""
        return self.client.call(GetState, f'{NODE}/get_state', GetState.Request()) \
            .current_state.id

    def parameter_names(self) -> list[str]:
        """Return the names ``~/list_parameters`` answers."""
        return list(self.client.call(ListParameters, f'{NODE}/list_parameters',
                                     ListParameters.Request()).result.names)

    def send(self, count: int) -> None:
        """Publish ``count`` torque messages with increasing stamps."""
        for index in range(count):
            message = WrenchStamped()
            message.header.stamp.sec, message.header.stamp.nanosec = divmod(
                self.next_stamp_ns, 10**9)
            message.header.frame_id = 'powertrain'
            message.wrench.torque.x = 10.0 * ((index % 20) - 10)
            self.torque.publish(message)
            self.next_stamp_ns += STEP_NS

    def wait_subscribed(self, subscribed: bool) -> None:
        """Wait until the node's torque subscription is (or is no longer) matched."""
        assert self.client.spin_until(
            lambda: (self.torque.get_subscription_count() > 0) == subscribed, 20.0)

    def simulated_count(self, at_least: int) -> int:
        """Wait for a /diagnostics message counting ``at_least`` simulated; return its count."""
        def counted() -> int:
            if not self.diagnostics:
                return -1
            values = {kv.key: kv.value for kv in self.diagnostics[-1].status[0].values}
            return int(values['messages_simulated'])

        self.client.spin_until(lambda: counted() >= at_least, 10.0)
        return counted()

    def close(self) -> None:
        """Close the client and the process."""
        self.client.close()
        self.process.close()


def test_torque_is_simulated_and_recorded_only_while_active(tmp_path: Path) -> None:
    managed = Managed(domain_id(83), ['-p', f'record.path:={tmp_path}',
                                      '-p', f'record.directory:={tmp_path}'])
    try:
        assert managed.state() == State.PRIMARY_STATE_UNCONFIGURED
        assert 'body.mass' not in managed.parameter_names()
        assert managed.change(Transition.TRANSITION_CONFIGURE), managed.process.stderr()
        assert managed.state() == State.PRIMARY_STATE_INACTIVE
        assert 'body.mass' in managed.parameter_names()
        refused = managed.client.call(SetBool, f'{NODE}/record', SetBool.Request(data=True))
        assert not refused.success and 'not active' in refused.message
        assert managed.client.spin_until(
            lambda: managed.response_subscription.get_publisher_count() > 0, 20.0)
        managed.send(IDLE_MESSAGES)  # before activate: nobody takes them

        assert managed.change(Transition.TRANSITION_ACTIVATE), managed.process.stderr()
        managed.wait_subscribed(True)
        managed.send(ACTIVE_MESSAGES)
        assert managed.client.spin_until(
            lambda: len(managed.responses) >= ACTIVE_MESSAGES, 20.0)
        assert managed.simulated_count(ACTIVE_MESSAGES) == ACTIVE_MESSAGES
        assert len(managed.responses) == ACTIVE_MESSAGES

        assert managed.change(Transition.TRANSITION_DEACTIVATE), managed.process.stderr()
        assert managed.state() == State.PRIMARY_STATE_INACTIVE
        (first,) = tmp_path.glob('*.mcap')
        log = read_log(first, topics=[])
        assert not log.truncated and log.problems == [], log.problems
        assert log.channels['/torque'].count == ACTIVE_MESSAGES
        replayed = check(log)
        assert replayed['ok'], replayed
        assert replayed['compared'] == ACTIVE_MESSAGES

        managed.wait_subscribed(False)
        managed.send(IDLE_MESSAGES)  # after deactivate: nobody takes them
        assert managed.change(Transition.TRANSITION_ACTIVATE), managed.process.stderr()
        managed.wait_subscribed(True)
        managed.diagnostics.clear()
        managed.send(1)
        assert managed.client.spin_until(
            lambda: len(managed.responses) >= ACTIVE_MESSAGES + 1, 20.0)
        assert managed.simulated_count(ACTIVE_MESSAGES + 1) == ACTIVE_MESSAGES + 1
        assert len(managed.responses) == ACTIVE_MESSAGES + 1

        assert managed.change(Transition.TRANSITION_DEACTIVATE)
        (second,) = set(tmp_path.glob('*.mcap')) - {first}
        log = read_log(second, topics=[])
        assert not log.truncated and log.channels['/torque'].count == 1
        assert check(log)['ok']

        assert managed.change(Transition.TRANSITION_CLEANUP), managed.process.stderr()
        assert managed.state() == State.PRIMARY_STATE_UNCONFIGURED
        names = managed.parameter_names()
        assert 'body.mass' not in names and 'record.directory' in names  # read-only: kept
        assert managed.change(Transition.TRANSITION_CONFIGURE), managed.process.stderr()
        assert 'body.mass' in managed.parameter_names()
        assert managed.change(Transition.TRANSITION_INACTIVE_SHUTDOWN)
        assert managed.state() == State.PRIMARY_STATE_FINALIZED
        assert managed.process.stop(signal.SIGINT) == 0, managed.process.stderr()
        stderr = managed.process.stderr()
        assert 'Traceback' not in stderr
        assert 'lost in transport' not in stderr, stderr  # the idle torque was not lost
    finally:
        managed.close()


def test_invalid_parameters_make_configure_fail_with_the_reason() -> None:
    managed = Managed(domain_id(84), ['-p', 'excitation.torque_axis:=[0.0, 0.0, 0.0]'])
    try:
        assert not managed.change(Transition.TRANSITION_CONFIGURE)
        assert managed.state() == State.PRIMARY_STATE_UNCONFIGURED
        assert 'body.mass' not in managed.parameter_names()
        stderr = managed.process.stderr()
        assert 'configure failed: invalid parameters' in stderr, stderr
        assert 'excitation.torque_axis' in stderr and 'zero vector' in stderr, stderr
        assert managed.process.stop(signal.SIGINT) == 0, managed.process.stderr()
        assert 'Traceback' not in managed.process.stderr()
    finally:
        managed.close()


def test_shutdown_from_active_closes_the_recording_complete(tmp_path: Path) -> None:
    managed = Managed(domain_id(85), ['-p', f'record.path:={tmp_path}',
                                      '-p', f'record.directory:={tmp_path}'])
    try:
        assert managed.change(Transition.TRANSITION_CONFIGURE), managed.process.stderr()
        assert managed.change(Transition.TRANSITION_ACTIVATE), managed.process.stderr()
        managed.wait_subscribed(True)
        managed.send(20)
        assert managed.client.spin_until(lambda: len(managed.responses) >= 20, 20.0)
        assert managed.change(Transition.TRANSITION_ACTIVE_SHUTDOWN), managed.process.stderr()
        assert managed.state() == State.PRIMARY_STATE_FINALIZED
        (path,) = tmp_path.glob('*.mcap')
        log = read_log(path, topics=[])
        assert not log.truncated and log.channels['/torque'].count == 20
        assert check(log)['ok']
        assert 'body.mass' not in managed.parameter_names()
        assert managed.process.stop(signal.SIGINT) == 0, managed.process.stderr()
        assert 'Traceback' not in managed.process.stderr()
    finally:
        managed.close()
