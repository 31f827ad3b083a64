"""
The node's forces along each mount's own axes, its static load cases and the eTRA screw.

One node process (config/v6_diesel.yaml: mounts inclined about two axes, so every component
of Theta matters). ``~/mounts/<name>/local_force`` is compared, message by message, with
Theta_i^T of the same step's ``~/mounts/<name>/force`` (Theta from Eq. (4) of the file's
angles); ``~/get_static`` and ``~/get_tra_status`` with the command line's documents.
"""

import contextlib
import io
import json

from geometry_msgs.msg import WrenchStamped
from mount_analysis.cli import main as cli
from mount_analysis.model import rotation_matrix
from mount_analysis.params import load_parameters_file
import numpy as np
import pytest
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rostest_utils import CONFIG_DIR, domain_id, node_and_client
from std_srvs.srv import Trigger

pytestmark = pytest.mark.ros

PARAMS_FILE = CONFIG_DIR / 'v6_diesel.yaml'
NODE = '/mount_analysis'
MOUNTS = ['m1', 'm2', 'm3', 'm4']
QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
COUNT = 50


def values(message: WrenchStamped) -> np.ndarray:
    """Return [force; torque] of a WrenchStamped."""
    f, t = message.wrench.force, message.wrench.torque
    return np.array([f.x, f.y, f.z, t.x, t.y, t.z])


def stamp_of(message: WrenchStamped) -> int:
    """Return the header stamp (ns)."""
    return message.header.stamp.sec * 10 ** 9 + message.header.stamp.nanosec


@pytest.fixture(scope='module')
def running():
    """Start the node on the V6 file and a test client; yield (client, received messages)."""
    with node_and_client(domain_id(offset=67), PARAMS_FILE) as (process, client):
        node = client.node
        received = {(name, kind): [] for name in MOUNTS for kind in ('force', 'local_force')}
        subscriptions = [node.create_subscription(WrenchStamped, f'{NODE}/mounts/{name}/{kind}',
                                                  messages.append, QOS)
                         for (name, kind), messages in received.items()]
        torque = node.create_publisher(WrenchStamped, '/torque', QOS)
        set_local(client, True)  # off by default
        assert client.spin_until(lambda: torque.get_subscription_count() > 0 and all(
            s.get_publisher_count() > 0 for s in subscriptions), 20.0)
        yield client, torque, received


def test_local_force_is_theta_transpose_times_the_mount_force(running) -> None:
    """Each local_force message is Theta_i^T f_i of the same step, zero moment, its frame."""
    client, torque, received = running
    rng = np.random.default_rng(5)
    for k in range(COUNT):
        message = WrenchStamped()
        message.header.stamp.sec, message.header.stamp.nanosec = 100, 1_000_000 * (k + 1)
        message.header.frame_id = 'powertrain'
        message.wrench.torque.x = float(rng.normal(scale=300.0))
        message.wrench.force.z = float(rng.normal(scale=100.0))
        torque.publish(message)
    assert client.spin_until(lambda: all(len(m) >= COUNT for m in received.values()), 30.0)
    params = load_parameters_file(PARAMS_FILE)
    for name in MOUNTS:
        theta = rotation_matrix(params[f'mounts.{name}.orientation_deg'])
        forces = {stamp_of(m): values(m) for m in received[(name, 'force')]}
        locals_ = received[(name, 'local_force')]
        assert len(locals_) == COUNT
        for message in locals_:
            assert message.header.frame_id == f'powertrain/{name}'
            local = values(message)
            expected = theta.T @ forces[stamp_of(message)][:3]
            np.testing.assert_allclose(local[:3], expected, rtol=1e-12,
                                       atol=1e-12 * max(np.abs(expected).max(), 1e-30))
            assert not np.any(local[3:])
        assert max(np.abs(values(m)).max() for m in locals_) > 1.0  # the forces are not zero


def cli_document(command: str) -> dict:
    """Return the command line's --json document of the node's file."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert cli.main([command, str(PARAMS_FILE), '--json']) == 0
    return json.loads(out.getvalue())


def test_get_static_and_the_screw_in_get_tra_status(running) -> None:
    """``~/get_static`` is the static/1 document of the file; get_tra_status has the screw."""
    client = running[0]
    answers = {}
    for service in ('get_static', 'get_tra_status'):
        response = client.call(Trigger, f'{NODE}/{service}', Trigger.Request())
        assert response.success, response.message
        answers[service] = json.loads(response.message)
    static = answers['get_static']
    assert static['schema'] == 'mount_analysis/static/1'
    expected = cli_document('static')
    assert [c['name'] for c in static['load_cases']] == [c['name'] for c in
                                                         expected['load_cases']]
    for got, want in zip(static['load_cases'], expected['load_cases']):
        np.testing.assert_allclose(got['displacement'], want['displacement'], rtol=1e-12)
    screw = answers['get_tra_status']['etra_screw']
    for key, value in cli_document('tra')['etra_screw'].items():
        np.testing.assert_allclose(screw[key], value, rtol=1e-12, atol=1e-15)
    assert 1e3 * screw['distance_m'] == pytest.approx(252.0, abs=0.5)


def test_local_forces_can_be_switched_off(running) -> None:
    """publish.local_forces:=false: the body-frame forces still come, the local ones do not."""
    client, torque, received = running
    set_local(client, False)
    try:
        for messages in received.values():
            messages.clear()
        for k in range(10):
            message = WrenchStamped()
            message.header.stamp.sec, message.header.stamp.nanosec = 200, 1_000_000 * (k + 1)
            message.header.frame_id = 'powertrain'
            message.wrench.torque.x = 50.0
            torque.publish(message)
        assert client.spin_until(
            lambda: all(len(received[(name, 'force')]) >= 10 for name in MOUNTS), 30.0)
        client.spin_for(0.3)
        assert all(not received[(name, 'local_force')] for name in MOUNTS)
    finally:
        set_local(client, True)


def set_local(client, value: bool) -> None:
    """Set publish.local_forces on the node."""
    request = SetParameters.Request(
        parameters=[Parameter('publish.local_forces', value=value).to_parameter_msg()])
    result = client.call(SetParameters, f'{NODE}/set_parameters', request).results[0]
    assert result.successful, result.reason
