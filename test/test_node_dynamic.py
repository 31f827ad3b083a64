"""The node with frequency-dependent (hydraulic) mounts: parameters, streaming, documents."""

import json
import signal

from diagnostic_msgs.msg import DiagnosticArray
from dynamic_utils import augmented_system
from geometry_msgs.msg import WrenchStamped
from mount_analysis.analysis import analyse
from mount_analysis.documents import tra_document
from mount_analysis.params import load_configuration
import numpy as np
import pytest
from rcl_interfaces.srv import GetParameters
from rclpy.parameter import parameter_value_to_python
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rostest_utils import CONFIG_DIR, domain_id, start_node, TestClient
from rostest_utils import wait_for_service_process
from scipy.linalg import expm
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

pytestmark = pytest.mark.ros

PARAMS_FILE = CONFIG_DIR / 'focalized_hydraulic_dynamic.yaml'
NODE = '/mount_analysis'
MOUNTS = ('m1', 'm2', 'm3', 'm4')
QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


@pytest.fixture(scope='module')
def node():
    """Start the node on the hydraulic example; yield the test client, stop it after."""
    domain = domain_id(7)
    process = start_node(domain, PARAMS_FILE)
    client = TestClient(domain)
    try:
        wait_for_service_process(client, f'{NODE}/get_modes', process)
        yield client
        assert process.stop(signal.SIGINT) == 0, process.stderr()
        assert 'Traceback' not in process.stderr()
    finally:
        client.close()
        process.close()


def test_new_mount_parameters_are_declared(node):
    """The branch parameters and the evaluation frequency are node parameters."""
    names = ['mounts.m1.track', 'mounts.m3.track', 'mounts.m1.maxwell_stiffness',
             'mounts.m1.maxwell_damping', 'analysis.evaluation_hz']
    response = node.call(GetParameters, f'{NODE}/get_parameters',
                         GetParameters.Request(names=names))
    values = [parameter_value_to_python(value) for value in response.values]
    assert list(values[0]) == [400000.0, 4000.0, 100.0]
    assert list(values[1]) == [] and list(values[2]) == [] and list(values[3]) == []
    assert values[4] == 25.0


def test_modes_service_lists_internal_modes(node):
    """~/get_modes answers with the rigid-body and the labelled internal modes."""
    response = node.call(Trigger, f'{NODE}/get_modes', Trigger.Request())
    assert response.success, response.message
    document = json.loads(response.message)
    assert len(document['damped']) == 6
    assert [mode['label'].count('track') > 0 for mode in document['internal_modes']] == [True] * 2


def test_tra_status_and_diagnostics_say_where_the_verdict_holds(node):
    """~/get_tra_status and the TRA status on /diagnostics: at 25 Hz, linear, both bands."""
    response = node.call(Trigger, f'{NODE}/get_tra_status', Trigger.Request())
    assert response.success, response.message
    holds = json.loads(response.message)['holds']
    assert holds == json.loads(json.dumps(
        tra_document(analyse(load_configuration(PARAMS_FILE)))['holds']))
    assert holds['evaluation_hz'] == 25.0 and holds['linear']
    statuses = []
    subscription = node.node.create_subscription(
        DiagnosticArray, '/diagnostics',
        lambda array: statuses.extend(s for s in array.status
                                      if s.name == f'{NODE}: TRA decoupling'), 10)
    try:
        assert node.spin_until(lambda: statuses, timeout=10.0)
    finally:
        node.node.destroy_subscription(subscription)
    values = {item.key: item.value for item in statuses[0].values}
    assert values['evaluation_hz'] == '25' and values['torque_amplitude_nm'] == '0'
    assert np.allclose(json.loads(values['residual_decoupled_bands_hz']),
                       holds['residual_decoupled_bands_hz'], rtol=1e-5)
    assert ' at 25 Hz (residuals < 0.01 over ' in statuses[0].message


def publish(publisher, stamps, wrenches):
    """Publish one WrenchStamped per stamp (ns)."""
    for stamp, wrench in zip(stamps, wrenches):
        message = WrenchStamped()
        message.header.stamp.sec, message.header.stamp.nanosec = divmod(int(stamp), 10 ** 9)
        message.header.frame_id = 'powertrain'
        force, torque = message.wrench.force, message.wrench.torque
        force.x, force.y, force.z, torque.x, torque.y, torque.z = (float(v) for v in wrench)
        publisher.publish(message)


def test_streamed_response_equals_augmented_expm(node):
    """The response and mount forces = a hand-built expm of the 16-state augmented system."""
    client = node.node
    torque = client.create_publisher(WrenchStamped, '/torque', QOS)
    responses, forces = [], {name: [] for name in MOUNTS}
    subscriptions = [client.create_subscription(JointState, f'{NODE}/response',
                                                responses.append, QOS)] + [
        client.create_subscription(WrenchStamped, f'{NODE}/mounts/{name}/force',
                                   forces[name].append, QOS) for name in MOUNTS]
    assert node.spin_until(lambda: torque.get_subscription_count() > 0 and all(
        s.get_publisher_count() > 0 for s in subscriptions), 20.0)
    rng = np.random.default_rng(11)
    count = 200
    steps = rng.choice([1_000_000, 2_000_000, 333_333, 1_500_001], size=count - 1)
    stamps = [int(s) for s in 50 * 10 ** 9 + np.concatenate([[0], np.cumsum(steps)])]
    wrenches = rng.normal(scale=[40.0, 40.0, 40.0, 30.0, 10.0, 10.0], size=(count, 6))
    publish(torque, stamps, wrenches)
    assert node.spin_until(lambda: len(responses) >= count and all(
        len(values) >= count for values in forces.values()), 30.0), len(responses)
    system, inputs, wrench = augmented_system(load_configuration(PARAMS_FILE))
    size = system.shape[0]
    expected = [np.zeros(size)]
    for k in range(1, count):
        block = np.zeros((size + 6, size + 6))
        block[:size, :size], block[:size, size:] = system, inputs
        step = expm(block * (stamps[k] - stamps[k - 1]) * 1e-9)
        expected.append(step[:size, :size] @ expected[-1] + step[:size, size:] @ wrenches[k - 1])
    expected = np.array(expected)
    position = np.array([r.position for r in responses])
    velocity = np.array([r.velocity for r in responses])
    for actual, reference in ((position, expected[:, :6]), (velocity, expected[:, 6:12])):
        assert np.all(np.abs(actual - reference) <= 1e-9 * np.abs(reference).max(axis=0))
    total = sum(np.array([[f.wrench.force.x, f.wrench.force.y, f.wrench.force.z,
                           f.wrench.torque.x, f.wrench.torque.y, f.wrench.torque.z]
                          for f in forces[name]]) for name in MOUNTS)
    reaction = expected @ wrench.T
    assert np.all(np.abs(total - reaction) <= 1e-9 * np.abs(reaction).max(axis=0))


def test_branch_parameters_change_at_runtime(node):
    """A negative track is refused naming it; removing both tracks is accepted and applied."""
    from rcl_interfaces.srv import SetParametersAtomically
    from rclpy.parameter import Parameter

    def set_atomically(values):
        request = SetParametersAtomically.Request(parameters=[  # [] needs its type
            Parameter(name, Parameter.Type.DOUBLE_ARRAY, value).to_parameter_msg()
            for name, value in values.items()])
        return node.call(SetParametersAtomically, f'{NODE}/set_parameters_atomically',
                         request).result

    refused = set_atomically({'mounts.m1.track': [1.0, -2.0, 3.0]})
    assert not refused.successful and 'mounts.m1.track' in refused.reason
    original = load_configuration(PARAMS_FILE).system.mounts[0].track.tolist()
    try:
        assert set_atomically({'mounts.m1.track': [0.5 * v for v in original]}).successful
        document = json.loads(node.call(Trigger, f'{NODE}/get_modes', Trigger.Request()).message)
        assert len(document['internal_modes']) == 2
        assert set_atomically({'mounts.m1.track': [], 'mounts.m2.track': []}).successful
        document = json.loads(node.call(Trigger, f'{NODE}/get_modes', Trigger.Request()).message)
        assert 'internal_modes' not in document
    finally:
        assert set_atomically({'mounts.m1.track': original,
                               'mounts.m2.track': original}).successful
