"""
The node with real-clock stamps, and its publishing settings (publish.decimation, .mount_forces).

The node runs as its own process (config/focalized_hydraulic.yaml); its responses are compared
with an independent matrix-exponential simulation written in test_node.
"""

import json
import signal
import time

from mount_analysis.cli import replay
from mount_analysis.params import configuration_from_parameters, load_parameters_file
import numpy as np
import pytest
from rostest_utils import domain_id, node_and_client, start_node, TestClient
from rostest_utils import wait_for_service_process
from test_node import assert_close_relative, check_against, expected_states, Harness
from test_node import MOUNTS, NODE, PARAMS_FILE

pytestmark = pytest.mark.ros


@pytest.fixture(scope='module')
def harness():
    """Start a node for this module and connect the test node to it."""
    with node_and_client(domain_id(offset=41), PARAMS_FILE) as (process, client):
        yield Harness(client, process)


@pytest.fixture
def model(harness):
    """Yield the file's model; restore the file's parameters and publishing defaults after."""
    flat = load_parameters_file(PARAMS_FILE)
    yield configuration_from_parameters(flat)
    result = harness.set_atomically({**flat, 'publish.decimation': 1,
                                     'publish.mount_forces': True})
    assert result.successful, result.reason


def clock_stamped(harness, count, rng):
    """Publish ``count`` random wrenches, each stamped with the test node's clock now()."""
    clock = harness.client.node.get_clock()
    stamps, wrenches = [], rng.normal(scale=[40.0, 40.0, 40.0, 30.0, 10.0, 10.0],
                                      size=(count, 6))
    for wrench in wrenches:
        time.sleep(rng.uniform(0.0, 2e-3))
        stamps.append(clock.now().nanoseconds)
        harness.publish(stamps[-1:], [wrench])
    return stamps, wrenches


def test_real_clock_stamps_match_an_independent_expm_simulation(harness, model):
    harness.reset()
    stamps, wrenches = clock_stamped(harness, 300, np.random.default_rng(21))
    steps = np.diff(stamps)
    assert len(set(steps.tolist())) > 0.9 * len(steps)      # every step a different length
    harness.wait_responses(len(stamps))
    matrices = model.system.matrices()
    check_against(harness, [matrices] * len(stamps), stamps, wrenches)


def test_decimation_publishes_every_nth_step_and_mount_forces_can_be_off(harness, model):
    result = harness.set_atomically({'publish.decimation': 10, 'publish.mount_forces': False})
    assert result.successful, result.reason
    harness.reset()
    stamps, wrenches = clock_stamped(harness, 95, np.random.default_rng(22))
    assert harness.client.spin_until(lambda: len(harness.responses) >= 10, 15.0)
    harness.client.spin_for(0.3)
    got_stamps, position, velocity, effort = harness.response_arrays()
    assert got_stamps == stamps[::10]
    assert all(not harness.forces[name] for name in MOUNTS)
    expected = expected_states([model.system.matrices()] * len(stamps), stamps, wrenches)
    assert_close_relative(position, expected[::10, :6])
    assert_close_relative(velocity, expected[::10, 6:])
    np.testing.assert_array_equal(effort, wrenches[::10])


def test_mount_forces_back_on_publish_every_step(harness, model):
    assert harness.set_atomically({'publish.mount_forces': False}).successful
    assert harness.set_atomically({'publish.mount_forces': True}).successful
    harness.reset()
    stamps, wrenches = clock_stamped(harness, 20, np.random.default_rng(23))
    harness.wait_responses(len(stamps))
    check_against(harness, [model.system.matrices()] * len(stamps), stamps, wrenches)


@pytest.mark.parametrize('value', [0, -3, 2.5, 'ten'])
def test_bad_decimation_is_rejected(harness, model, value):
    result = harness.set_atomically({'publish.decimation': value})
    assert not result.successful
    if isinstance(value, int):
        assert 'publish.decimation' in result.reason, result.reason


def test_diagnostics_report_the_stepping(harness, model):
    harness.diagnostics.clear()
    assert harness.client.spin_until(lambda: harness.diagnostics, 5.0)
    values = {item.key: item.value for item in harness.diagnostics[-1].status[0].values}
    assert values['simulation_stepping'] == 'modal', values


def test_recording_keeps_every_step_when_publishing_is_decimated(tmp_path, capsys):
    domain = domain_id(offset=47)
    target = tmp_path / 'decimated.mcap'
    process = start_node(domain, PARAMS_FILE, ['-p', f'record.directory:={tmp_path}',
                                               '-p', f'record.path:={target}',
                                               '-p', 'publish.decimation:=5',
                                               '-p', 'publish.mount_forces:=false'])
    client = TestClient(domain, 'decimated_tester')
    try:
        wait_for_service_process(client, f'{NODE}/get_modes', process)
        harness = Harness(client, process)
        stamps, _ = clock_stamped(harness, 50, np.random.default_rng(24))
        assert client.spin_until(lambda: len(harness.responses) >= 10, 15.0)
        client.spin_for(0.3)
        assert [r.header.stamp.sec * 10**9 + r.header.stamp.nanosec
                for r in harness.responses] == stamps[::5]
        assert process.stop(signal.SIGINT) == 0, process.stderr()
    finally:
        client.close()
        process.close()
    assert replay.main([str(target), '--check', '--json']) == 0
    check = json.loads(capsys.readouterr().out)['check']
    assert check['compared'] == check['accepted'] == check['messages'] == 50
    assert check['max_relative_deviation'] <= 1e-12


def test_best_effort_outputs_reach_best_effort_subscribers_only():
    """
    publish.reliability:=best_effort: every output is best effort (read-only at run time).

    A best-effort subscriber gets the responses and mount forces of every step; a reliable one
    cannot match the best-effort publishers (DDS's QoS rule) and gets none.
    """
    from geometry_msgs.msg import WrenchStamped
    from rcl_interfaces.srv import SetParametersAtomically
    from rclpy.parameter import Parameter
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    domain = domain_id(offset=48)
    process = start_node(domain, PARAMS_FILE, ['-p', 'publish.reliability:=best_effort'])
    client = TestClient(domain, 'best_effort_tester')
    try:
        wait_for_service_process(client, f'{NODE}/get_modes', process)
        best_effort = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)
        reliable = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        heard = {'best_effort': [], 'reliable': [], 'forces': []}
        node = client.node
        torque = node.create_publisher(WrenchStamped, '/torque', reliable)
        subscriptions = [
            node.create_subscription(JointState, f'{NODE}/response', heard['best_effort'].append,
                                     best_effort),
            node.create_subscription(WrenchStamped, f'{NODE}/mounts/{MOUNTS[0]}/force',
                                     heard['forces'].append, best_effort),
            node.create_subscription(JointState, f'{NODE}/response', heard['reliable'].append,
                                     reliable)]
        assert client.spin_until(lambda: torque.get_subscription_count() == 1 and all(
            s.get_publisher_count() == 1 for s in subscriptions[:2]), 20.0)
        assert subscriptions[2].get_publisher_count() == 0  # incompatible: never matched
        stamps = []
        message = WrenchStamped()
        message.header.frame_id = 'powertrain'
        for k in range(40):
            time.sleep(1e-3)
            stamps.append(node.get_clock().now().nanoseconds)
            message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamps[-1], 10**9)
            message.wrench.torque.x = float(k)
            torque.publish(message)
        assert client.spin_until(lambda: len(heard['best_effort']) >= 40
                                 and len(heard['forces']) >= 40, 15.0), heard
        client.spin_for(0.3)
        assert [r.header.stamp.sec * 10**9 + r.header.stamp.nanosec
                for r in heard['best_effort']] == stamps  # loopback: nothing lost
        assert heard['reliable'] == []
        request = SetParametersAtomically.Request(parameters=[
            Parameter('publish.reliability', value='reliable').to_parameter_msg()])
        change = client.call(SetParametersAtomically, f'{NODE}/set_parameters_atomically',
                             request).result
        assert not change.successful and 'publish.reliability' in change.reason, change.reason
        assert process.stop(signal.SIGINT) == 0, process.stderr()
    finally:
        client.close()
        process.close()
