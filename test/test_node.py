"""
Integration tests of the mount_analysis node, run as its own process.

The test talks to the node only through topics, services and parameters. One node process
serves the whole module (started with config/focalized_hydraulic.yaml, whose damping is
non-proportional); the shutdown tests start their own.
"""

import json
import math
import signal
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from mount_analysis.ros.client import MountAnalysisClient, MountAnalysisClientError
from mount_analysis.analysis import analyse
from mount_analysis.documents import modes_document, tra_document
from mount_analysis.logs.reader import read_log
from mount_analysis.params import configuration_from_parameters, default_config_path
from mount_analysis.params import load_configuration, load_parameters_file
import numpy as np
import pytest
from rcl_interfaces.srv import DescribeParameters, GetParameters, SetParameters
from rcl_interfaces.srv import SetParametersAtomically
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rostest_utils import CONFIG_DIR, domain_id, RosProcess, start_node, TestClient
from rostest_utils import node_and_client, wait_for_service_process
from scipy.linalg import expm
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger

pytestmark = pytest.mark.ros

PARAMS_FILE = CONFIG_DIR / 'focalized_hydraulic.yaml'
NODE = '/mount_analysis'
MOUNTS = ['m1', 'm2', 'm3', 'm4']
STREAM_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


class Harness:
    """The test-side node: torque publisher, response and force subscribers, helpers."""

    def __init__(self, client, process):
        self.client = client
        self.process = process
        node = client.node
        self.torque = node.create_publisher(WrenchStamped, '/torque', STREAM_QOS)
        self.responses = []
        self.forces = {name: [] for name in MOUNTS + ['m5']}
        self.diagnostics = []
        self.subscriptions = [
            node.create_subscription(JointState, f'{NODE}/response', self.responses.append,
                                     STREAM_QOS),
            node.create_subscription(DiagnosticArray, '/diagnostics', self.diagnostics.append,
                                     10),
        ] + [
            node.create_subscription(WrenchStamped, f'{NODE}/mounts/{name}/force',
                                     self.forces[name].append, STREAM_QOS)
            for name in self.forces]
        assert client.spin_until(lambda: self.torque.get_subscription_count() > 0
                                 and self.subscriptions[0].get_publisher_count() > 0
                                 and all(s.get_publisher_count() > 0
                                         for s in self.subscriptions[2:6]), 20.0)

    def trigger(self, name):
        """Call a Trigger service of the node and return the response."""
        return self.client.call(Trigger, f'{NODE}/{name}', Trigger.Request())

    def document(self, name):
        """Return the parsed JSON of a successful Trigger service."""
        response = self.trigger(name)
        assert response.success, response.message
        return json.loads(response.message)

    def set_atomically(self, values):
        """Set parameters in one call and return the SetParametersResult."""
        request = SetParametersAtomically.Request(parameters=[
            (value if isinstance(value, Parameter) else Parameter(name, value=value))
            .to_parameter_msg() for name, value in values.items()])
        return self.client.call(SetParametersAtomically,
                                f'{NODE}/set_parameters_atomically', request).result

    def get(self, names):
        """Return the parameter values (rclpy Parameter objects' values) of ``names``."""
        response = self.client.call(GetParameters, f'{NODE}/get_parameters',
                                    GetParameters.Request(names=names))
        return [parameter_value_to_python(value) for value in response.values]

    def reset(self):
        """Reset the simulation and forget the messages received so far."""
        assert self.trigger('reset').success
        self.client.spin_for(0.1)
        self.responses.clear()
        for values in self.forces.values():
            values.clear()

    def publish(self, stamps_ns, wrenches, frame_id='powertrain'):
        """Publish one torque message per stamp."""
        for stamp, wrench in zip(stamps_ns, wrenches):
            message = WrenchStamped()
            message.header.stamp.sec, message.header.stamp.nanosec = divmod(int(stamp), 10**9)
            message.header.frame_id = frame_id
            f = message.wrench.force
            t = message.wrench.torque
            f.x, f.y, f.z, t.x, t.y, t.z = (float(v) for v in wrench)
            self.torque.publish(message)

    def wait_responses(self, count, timeout=15.0):
        """Spin until ``count`` responses (and as many per-mount forces) arrived."""
        def arrived():
            return len(self.responses) >= count and all(
                len(self.forces[name]) >= count for name in MOUNTS)

        assert self.client.spin_until(arrived, timeout), \
            f'{len(self.responses)} of {count} responses'
        self.client.spin_for(0.1)
        assert len(self.responses) == count

    def response_arrays(self):
        """Return stamps (ns), positions, velocities, efforts of the received responses."""
        stamps = [r.header.stamp.sec * 10**9 + r.header.stamp.nanosec for r in self.responses]
        return (stamps, np.array([r.position for r in self.responses]),
                np.array([r.velocity for r in self.responses]),
                np.array([r.effort for r in self.responses]))


@pytest.fixture(scope='module')
def harness():
    """Start the node once for the module and connect the test node to it."""
    with node_and_client(domain_id(), PARAMS_FILE) as (process, client):
        yield Harness(client, process)


@pytest.fixture
def model(harness):
    """Yield the file's configuration and restore the file's parameters afterwards."""
    flat = load_parameters_file(PARAMS_FILE)
    yield configuration_from_parameters(flat)
    result = harness.set_atomically(flat)
    assert result.successful, result.reason


def augmented_step(matrices, dt_s):
    """Return expm([[A, B], [0, 0]] dt) of the first-order form, computed here."""
    M, K, C = matrices.M, matrices.K, matrices.C
    inverse = np.linalg.inv(M)
    augmented = np.zeros((18, 18))
    augmented[:6, 6:12] = np.eye(6)
    augmented[6:12, :6] = -inverse @ K
    augmented[6:12, 6:12] = -inverse @ C
    augmented[6:12, 12:] = inverse
    return expm(augmented * dt_s)


def expected_states(models, stamps, wrenches):
    """Simulate from rest; step k (from stamp k-1 to k) uses models[k]."""
    states = [np.zeros(12)]
    for k in range(1, len(stamps)):
        step = augmented_step(models[k], (stamps[k] - stamps[k - 1]) * 1e-9)
        states.append(step[:12, :12] @ states[-1] + step[:12, 12:] @ wrenches[k - 1])
    return np.array(states)


def inputs(count, seed, start_s=100):
    """Return irregular increasing stamps (ns) and random wrenches."""
    rng = np.random.default_rng(seed)
    steps = rng.choice([1_000_000, 1_000_000, 2_000_000, 333_333, 1_500_001], size=count - 1)
    stamps = [int(s) for s in start_s * 10**9 + np.concatenate([[0], np.cumsum(steps)])]
    wrenches = rng.normal(scale=[40.0, 40.0, 40.0, 30.0, 10.0, 10.0], size=(count, 6))
    return stamps, wrenches


def assert_close_relative(actual, expected, rtol=1e-9):
    """Assert |actual - expected| <= rtol * max|expected| per column."""
    scale = np.abs(expected).max(axis=0)
    excess = np.abs(actual - expected) - rtol * scale
    assert np.all(excess <= 0.0), f'largest excess {excess.max():.3g}, scale {scale}'


def check_against(harness, models, stamps, wrenches):
    """Check the received responses and mount forces against the independent simulation."""
    got_stamps, position, velocity, effort = harness.response_arrays()
    assert got_stamps == stamps
    expected = expected_states(models, stamps, wrenches)
    assert_close_relative(position, expected[:, :6])
    assert_close_relative(velocity, expected[:, 6:])
    np.testing.assert_array_equal(effort, wrenches)
    assert [list(r.name) for r in harness.responses[:1]] == [
        ['x', 'y', 'z', 'theta_x', 'theta_y', 'theta_z']]
    assert harness.responses[0].header.frame_id == 'powertrain'
    total = np.zeros((len(stamps), 6))
    for name in MOUNTS:
        forces = harness.forces[name]
        assert [f.header.stamp.sec * 10**9 + f.header.stamp.nanosec for f in forces] == stamps
        total += np.array([[f.wrench.force.x, f.wrench.force.y, f.wrench.force.z,
                            f.wrench.torque.x, f.wrench.torque.y, f.wrench.torque.z]
                           for f in forces])
    reaction = np.array([m.K @ x[:6] + m.C @ x[6:] for m, x in zip(models, expected)])
    assert_close_relative(total, reaction)


def test_services_match_cli_documents(harness, model):
    analysis = analyse(model)
    assert harness.document('get_modes') == json.loads(json.dumps(modes_document(analysis)))
    assert harness.document('get_tra_status') == json.loads(json.dumps(tra_document(analysis)))
    assert harness.document('get_modes')['schema'] == 'mount_analysis/modes/1'


def test_modes_topic_is_latched(harness, model):
    received = []
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    subscription = harness.client.node.create_subscription(
        String, f'{NODE}/modes', received.append, qos)
    try:
        assert harness.client.spin_until(lambda: received, 10.0)
        assert json.loads(received[-1].data) == harness.document('get_modes')
    finally:
        harness.client.node.destroy_subscription(subscription)


def test_response_matches_independent_simulation(harness, model):
    harness.reset()
    stamps, wrenches = inputs(200, seed=11)
    harness.publish(stamps, wrenches)
    harness.wait_responses(len(stamps))
    matrices = model.system.matrices()
    check_against(harness, [matrices] * len(stamps), stamps, wrenches)


def test_bad_change_is_rejected_and_simulation_goes_on(harness, model):
    harness.reset()
    stamps, wrenches = inputs(120, seed=12)
    before = harness.document('get_tra_status')
    harness.publish(stamps[:60], wrenches[:60])
    harness.wait_responses(60)
    result = harness.set_atomically({'mounts.m1.stiffness': [-1.0, 336000.0, 336000.0]})
    assert not result.successful
    assert 'mounts.m1.stiffness' in result.reason and 'negative' in result.reason
    result = harness.set_atomically({'body.mass': 'heavy'})
    assert not result.successful
    harness.publish(stamps[60:], wrenches[60:])
    harness.wait_responses(120)
    check_against(harness, [model.system.matrices()] * 120, stamps, wrenches)
    assert harness.document('get_tra_status') == before
    assert harness.get(['mounts.m1.stiffness'])[0] == [840000.0, 336000.0, 336000.0]


def test_runtime_change_takes_effect_in_next_step_and_services(harness, model):
    harness.reset()
    stamps, wrenches = inputs(100, seed=13)
    harness.publish(stamps[:50], wrenches[:50])
    harness.wait_responses(50)
    flat = load_parameters_file(PARAMS_FILE)
    flat['body.mass'] = 65.0
    flat['mounts.m2.damping'] = [1500.0, 100.0, 100.0]
    changed = configuration_from_parameters(flat)
    result = harness.set_atomically({'body.mass': 65.0,
                                     'mounts.m2.damping': [1500.0, 100.0, 100.0]})
    assert result.successful, result.reason
    harness.publish(stamps[50:], wrenches[50:])
    harness.wait_responses(100)
    old, new = model.system.matrices(), changed.system.matrices()
    check_against(harness, [old] * 50 + [new] * 50, stamps, wrenches)
    assert harness.document('get_modes') == json.loads(
        json.dumps(modes_document(analyse(changed))))


def test_add_and_remove_a_mount_at_runtime(harness, model):
    rejected = harness.set_atomically({'mount_names': MOUNTS + ['m5']})
    assert not rejected.successful and 'mounts.m5.position' in rejected.reason
    modes_before = harness.document('get_modes')
    dormant = harness.set_atomically({'mounts.m6.position': [0.0, 0.0, 0.0]})
    assert dormant.successful, dormant.reason  # a mount not listed: kept, dormant
    assert harness.document('get_modes') == modes_before
    assert harness.get(['mount_names'])[0] == MOUNTS
    added = {'mount_names': MOUNTS + ['m5'], 'mounts.m5.position': [0.0, 0.0, -0.2],
             'mounts.m5.stiffness': [200000.0, 80000.0, 80000.0]}
    result = harness.set_atomically(added)
    assert result.successful, result.reason
    flat = dict(load_parameters_file(PARAMS_FILE), **added)
    assert harness.document('get_modes') == json.loads(
        json.dumps(modes_document(analyse(configuration_from_parameters(flat)))))
    assert harness.get(['mounts.m5.orientation_deg'])[0] == [0.0, 0.0, 0.0]
    described = harness.client.call(
        DescribeParameters, f'{NODE}/describe_parameters',
        DescribeParameters.Request(names=['mounts.m5.position'])).descriptors[0]
    assert '(m)' in described.description and described.dynamic_typing
    assert described.additional_constraints == '3 elements; each -100 to 100 m'
    harness.reset()
    assert harness.client.spin_until(
        lambda: harness.subscriptions[-1].get_publisher_count() > 0, 10.0)
    stamps, wrenches = inputs(30, seed=14)
    harness.publish(stamps, wrenches)
    assert harness.client.spin_until(lambda: len(harness.forces['m5']) == 30, 10.0)
    result = harness.set_atomically({'mount_names': ['m1', 'm2', 'm3', 'm4']})
    assert result.successful, result.reason
    names = harness.client.call(GetParameters, f'{NODE}/get_parameters',
                                GetParameters.Request(names=['mounts.m5.position'])).values
    assert parameter_value_to_python(names[0]) == [0.0, 0.0, -0.2]  # dormant, kept
    assert harness.document('get_modes') == json.loads(json.dumps(modes_document(analyse(model))))


def test_parameters_are_declared_with_descriptors(harness, model):
    names = ['body.mass', 'mounts.m1.stiffness', 'torque_qos', 'mount_names']
    descriptors = harness.client.call(
        DescribeParameters, f'{NODE}/describe_parameters',
        DescribeParameters.Request(names=names)).descriptors
    by_name = dict(zip(names, descriptors))
    assert '(kg)' in by_name['body.mass'].description
    assert by_name['body.mass'].type == Parameter.Type.DOUBLE.value
    assert '(N/m)' in by_name['mounts.m1.stiffness'].description
    assert by_name['mounts.m1.stiffness'].type == Parameter.Type.DOUBLE_ARRAY.value
    assert by_name['torque_qos'].read_only
    assert by_name['mount_names'].type == Parameter.Type.STRING_ARRAY.value
    request = SetParameters.Request(
        parameters=[Parameter('torque_qos', value='best_effort').to_parameter_msg()])
    result = harness.client.call(SetParameters, f'{NODE}/set_parameters', request).results[0]
    assert not result.successful


def test_bad_messages_are_dropped_and_counted(harness, model):
    harness.reset()
    harness.diagnostics.clear()
    assert harness.client.spin_until(lambda: harness.diagnostics, 5.0)
    before = diagnostic_values(harness.diagnostics[-1])
    base = 200 * 10**9
    good = [base, base + 10**6, base + 2 * 10**6]
    zero = [0.0] * 6
    harness.publish(good[:2], [zero, zero])
    harness.publish([base + 3 * 10**6], [[0.0, math.nan, 0, 0, 0, 0]])
    harness.publish([base + 3 * 10**6], [[0.0, 0, 0, math.inf, 0, 0]])
    harness.publish([base + 10**6], [zero])
    harness.publish([base], [zero])
    harness.publish([base + 3 * 10**6], [zero], frame_id='chassis')
    harness.publish([0], [zero])
    harness.publish(good[2:], [zero])
    harness.wait_responses(3)

    def counted():
        values = diagnostic_values(harness.diagnostics[-1]) if harness.diagnostics else before
        return (int(values['messages_dropped']) - int(before['messages_dropped']) == 6
                and int(values['messages_simulated']) - int(before['messages_simulated']) == 3)

    assert harness.client.spin_until(counted, 5.0)
    after = diagnostic_values(harness.diagnostics[-1])
    for reason, count in (('non_finite', 2), ('not_later', 2), ('wrong_frame', 1),
                          ('zero_stamp', 1)):
        key = f'messages_dropped_{reason}'
        assert int(after[key]) - int(before[key]) == count, key
    status = harness.diagnostics[-1].status[0]
    assert status.name == '/mount_analysis: TRA decoupling'
    assert status.hardware_id == 'mount_analysis'
    tra = harness.document('get_tra_status')
    assert status.level == (DiagnosticStatus.OK if tra['decoupled'] else DiagnosticStatus.WARN)
    assert float(after['stiffness_residual']) == pytest.approx(tra['stiffness_residual'],
                                                               rel=1e-5)
    assert float(after['stiffness_residual']) >= 0.0
    assert float(after['tra_etra_angle_deg']) == pytest.approx(tra['tra_etra_angle_deg'],
                                                               rel=1e-5, abs=1e-9)
    assert 'first_natural_frequency_hz' in after and 'tolerance' in after
    assert harness.process.returncode is None


def diagnostic_values(array):
    """Return the key-values of the node's diagnostic status."""
    return {kv.key: kv.value for kv in array.status[0].values}


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_signals_end_the_node_cleanly(signum):
    """SIGINT and SIGTERM end a running node with exit code 0 and no traceback."""
    domain = domain_id(offset=31 + int(signum))
    process = start_node(domain, PARAMS_FILE)
    client = TestClient(domain, name='signal_tester')
    try:
        wait_for_service_process(client, f'{NODE}/get_modes', process)
        assert client.spin_until(lambda: 'simulating' in process.stderr(), 10.0)
        assert process.stop(signum) == 0, process.stderr()
        assert 'Traceback' not in process.stderr()
    finally:
        client.close()
        process.close()


@pytest.mark.parametrize('gap_s', [0.002, 0.02, 0.1])
def test_a_second_sigint_during_shutdown_is_ignored(tmp_path, gap_s):
    """
    A second SIGINT a few ms after the first ends neither executable abnormally.

    Ctrl-C in a launch terminal reaches each node twice (from the terminal, then forwarded by
    launch): the node and the torque source still exit with 0 and no traceback, and the
    recording keeps its footer. (Before, the second SIGINT hit Python's finalisation and
    ended both with -2, the torque source with a KeyboardInterrupt.)
    """
    domain = domain_id(offset=37)
    node = start_node(domain, PARAMS_FILE, ['-p', f'record.directory:={tmp_path}',
                                            '-p', 'record.path:=run.mcap'])
    source = RosProcess('mount_analysis.ros.torque_source',
                        ['--ros-args', '-p', 'duration:=60.0'], domain)
    client = TestClient(domain, name='double_sigint_tester')
    try:
        diagnostics = []
        client.node.create_subscription(DiagnosticArray, '/diagnostics', diagnostics.append, 10)
        wait_for_service_process(client, f'{NODE}/get_modes', node)

        def streaming():
            """Return whether the node's /diagnostics counted more than 100 messages."""
            return any(int(diagnostic_values(array).get('messages_simulated', 0)) > 100
                       for array in diagnostics
                       if array.status[0].name == f'{NODE}: TRA decoupling')

        assert client.spin_until(streaming, 30.0), node.stderr() + source.stderr()
        for signals in range(2):
            for process in (node, source):
                process.process.send_signal(signal.SIGINT)
            time.sleep(gap_s)
        assert node.wait() == 0, node.stderr()
        assert source.wait() == 0, source.stderr()
        assert 'Traceback' not in node.stderr() + source.stderr()
    finally:
        client.close()
        node.close()
        source.close()
    log = read_log(tmp_path / 'run.mcap')
    assert not log.truncated
    assert log.channels['/torque'].count > 100


@pytest.mark.parametrize('replace, expected', [
    (('mass: 50.5', 'mass: -2.0'), 'body.mass'),
    (('mass: 50.5', 'mass: heavy'), 'body.mass'),
    (('stiffness: [840000.0, 336000.0, 336000.0]', 'stiffness: [840000.0, 336000.0]'),
     'mounts.m1.stiffness'),
])
def test_bad_parameters_file_exits_with_reason(tmp_path, replace, expected):
    text = PARAMS_FILE.read_text()
    assert replace[0] in text
    bad = tmp_path / 'bad.yaml'
    bad.write_text(text.replace(replace[0], replace[1], 1))
    process = RosProcess('mount_analysis.ros.node', ['--ros-args', '--params-file', str(bad)],
                         domain_id(offset=57))
    try:
        code = process.wait(timeout=30.0)
        stderr = process.stderr()
        assert code != 0
        assert expected in stderr and 'Traceback' not in stderr
        assert len([line for line in stderr.splitlines() if 'ERROR' in line]) == 1
    finally:
        process.close()


def test_client_returns_documents_and_raises_on_failure(harness, model):
    client = MountAnalysisClient(harness.client.node, NODE, timeout_s=5.0)
    try:
        modes_future = client.get_modes_async()
        assert harness.client.spin_until(modes_future.done, 10.0)
        assert modes_future.result() == harness.document('get_modes')
        status_future = client.get_tra_status_async()
        assert harness.client.spin_until(status_future.done, 10.0)
        assert status_future.result()['schema'] == 'mount_analysis/tra/1'
        decoupled = client.decouple_async()
        assert harness.client.spin_until(decoupled.done, 30.0)
        assert decoupled.result()['schema'] == 'mount_analysis/decouple/1'
        assert decoupled.result()['success'] and not decoupled.result()['applied']
        assert client.record(False) == 'not recording'
        assert client.get_tra_status() == harness.document('get_tra_status')
        assert 'reset' in client.reset()
        infeasible = harness.set_atomically(
            {'decouple.variables': ['mounts.m1.damper_position[2]=-0.03:-0.02']})
        assert infeasible.successful, infeasible.reason
        with pytest.raises(MountAnalysisClientError, match='not decoupled within the bounds'):
            client.decouple()
        restored = harness.set_atomically({'decouple.variables': Parameter(
            'decouple.variables', Parameter.Type.STRING_ARRAY, [])})
        assert restored.successful, restored.reason
        missing = MountAnalysisClient(harness.client.node, '/nobody', timeout_s=0.3)
        future = missing.get_modes_async()
        assert harness.client.spin_until(future.done, 5.0)
        with pytest.raises(MountAnalysisClientError, match='no answer'):
            future.result()
        missing.destroy()
    finally:
        client.destroy()


def test_torque_source_feeds_the_node_with_constant_steps(harness, model):
    harness.reset()
    rate, duration = 500.0, 0.6
    source = RosProcess('mount_analysis.ros.torque_source', [
        '--ros-args', '-p', 'mode:=harmonic', '-p', f'rate_hz:={rate}',
        '-p', f'duration:={duration}', '-p', 'amplitude:=20.0', '-p', 'frequency_hz:=40.0'],
        harness.client.node.context.get_domain_id())
    try:
        count = int(rate * duration)
        assert harness.client.spin_until(
            lambda: len(harness.responses) >= count and source.returncode is not None, 20.0)
        assert source.returncode == 0, source.stderr()
        harness.client.spin_for(0.1)
        stamps, _, _, effort = harness.response_arrays()
        assert len(stamps) == count
        assert set(np.diff(stamps)) == {int(1e9 / rate)}
        t = np.arange(count) / rate
        np.testing.assert_allclose(effort[:, 3], 20.0 * np.sin(2 * np.pi * 40.0 * t),
                                   atol=1e-9)
        assert np.all(effort[:, [0, 1, 2, 4, 5]] == 0.0)
    finally:
        source.close()


def test_best_effort_torque_qos_accepts_a_sensor_style_publisher():
    domain = domain_id(offset=71)
    process = start_node(domain, PARAMS_FILE, ['-p', 'torque_qos:=best_effort'])
    client = TestClient(domain, name='qos_tester')
    try:
        wait_for_service_process(client, f'{NODE}/get_modes', process)
        publisher = client.node.create_publisher(
            WrenchStamped, '/torque',
            QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
        responses = []
        subscription = client.node.create_subscription(
            JointState, f'{NODE}/response', responses.append, STREAM_QOS)
        assert client.spin_until(lambda: publisher.get_subscription_count() > 0
                                 and subscription.get_publisher_count() > 0, 10.0)
        client.spin_for(0.3)
        # Best effort may drop a sample (it is what the QoS allows): send with fresh stamps
        # until 20 have come back through the node, at most 100 sends.
        message = WrenchStamped()
        sent = 0
        while len(responses) < 20 and sent < 100:
            message.header.stamp.sec = 10 + sent
            publisher.publish(message)
            sent += 1
            client.spin_until(lambda: len(responses) >= min(sent, 20), 0.5)
        assert len(responses) >= 20, (len(responses), sent)
        value = client.call(GetParameters, f'{NODE}/get_parameters',
                            GetParameters.Request(names=['torque_qos'])).values[0]
        assert parameter_value_to_python(value) == 'best_effort'
        assert process.stop(signal.SIGINT) == 0
    finally:
        client.close()
        process.close()


def test_without_a_parameters_file_the_node_runs_the_default_engine():
    try:
        default = default_config_path()
    except FileNotFoundError:
        pytest.skip('the default engine (config/v6_diesel.yaml) is not there yet')
    domain = domain_id(offset=83)
    process = start_node(domain)
    client = TestClient(domain, name='default_tester')
    try:
        wait_for_service_process(client, f'{NODE}/get_modes', process)
        response = client.call(Trigger, f'{NODE}/get_modes', Trigger.Request())
        assert response.success
        expected = modes_document(analyse(load_configuration(default)))
        assert json.loads(response.message) == json.loads(json.dumps(expected))
        assert process.stop(signal.SIGTERM) == 0
    finally:
        client.close()
        process.close()


@pytest.mark.parametrize('arguments, code, text', [
    (['-p', 'mode:=square'], 1, 'mode'),
    (['-p', 'rate_hz:=abc'], 1, 'rate_hz'),
    (['-p', 'rate_hz:=100', '-p', 'wait_for_subscriber_s:=0.2', '-p', 'duration:=0.05'], 0,
     'no subscriber'),
    (['-p', 'wait_for_subscriber_s:=0.2', '-p', 'duration:=0.05'], 0, 'no subscriber'),
])
def test_torque_source_exit_codes(arguments, code, text):
    source = RosProcess('mount_analysis.ros.torque_source', ['--ros-args', *arguments],
                        domain_id(offset=91))
    try:
        assert source.wait(timeout=20.0) == code
        assert text in source.stderr() and 'Traceback' not in source.stderr()
    finally:
        source.close()


def test_frame_id_change_applies_to_inputs_and_outputs(harness, model):
    harness.reset()
    result = harness.set_atomically({'frame_id': 'engine'})
    assert result.successful, result.reason
    stamps, wrenches = inputs(4, seed=15)
    harness.publish(stamps[:2], wrenches[:2], frame_id='engine')
    harness.publish(stamps[2:3], wrenches[2:3], frame_id='powertrain')
    harness.publish(stamps[3:], wrenches[3:], frame_id='')
    assert harness.client.spin_until(lambda: len(harness.responses) == 3, 10.0)
    harness.client.spin_for(0.2)
    assert len(harness.responses) == 3
    assert {r.header.frame_id for r in harness.responses} == {'engine'}
    assert {f.header.frame_id for f in harness.forces['m1']} == {'engine'}


@pytest.mark.parametrize('values, named', [
    ({'mount_names': Parameter('mount_names', Parameter.Type.STRING_ARRAY, [])},
     'mount_names'),
    ({'mount_names': ['m1', 'm1', 'm2', 'm3']}, 'mount_names'),
    ({'mount_names': ['m1', 'bad name']}, 'mount_names'),
    ({'body.inertia': [1.0, 2.0]}, 'body.inertia'),
    ({'body.inertia': [1.0, 1.0, 5.0, 0.0, 0.0, 0.0]}, 'body.inertia'),
    ({'excitation.torque_axis': [0.0, 0.0, 0.0]}, 'excitation.torque_axis'),
    ({'damping.model': 'viscous'}, 'damping.model'),
    ({'tra.tolerance': 0.0}, 'tra.tolerance'),
    ({'analysis.band_hz': [50.0, 1.0]}, 'analysis.band_hz'),
    ({'mounts.m1.damper_position': [0.1]}, 'mounts.m1.damper_position'),
    ({'mounts.m1.stiffness': [0.0, 0.0, 0.0], 'mounts.m2.stiffness': [0.0, 0.0, 0.0],
      'mounts.m3.stiffness': [0.0, 0.0, 0.0], 'mounts.m4.stiffness': [0.0, 0.0, 0.0]},
     'mounts'),
    ({'mounts.m1.colour': 'red'}, 'mounts.m1.colour'),
    ({'no_such_parameter': 1.0}, 'no_such_parameter'),
])
def test_invalid_changes_are_rejected_naming_the_parameter(harness, model, values, named):
    before = harness.document('get_modes')
    result = harness.set_atomically(values)
    assert not result.successful
    # rclpy words the refusals of a descriptor range itself: "Parameter NAME out of range".
    assert result.reason.startswith((named, f'Parameter {named} ')), result.reason
    assert harness.document('get_modes') == before
    assert harness.process.returncode is None


def test_modes_are_republished_when_the_model_changes(harness, model):
    received = []
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    subscription = harness.client.node.create_subscription(
        String, f'{NODE}/modes', received.append, qos)
    try:
        assert harness.client.spin_until(lambda: received, 10.0)
        first = json.loads(received[-1].data)
        assert harness.set_atomically({'body.mass': 70.0}).successful
        assert harness.client.spin_until(lambda: len(received) >= 2, 10.0)
        second = json.loads(received[-1].data)
        assert second == harness.document('get_modes')
        assert second['undamped'][0]['frequency_hz'] < first['undamped'][0]['frequency_hz']
    finally:
        harness.client.node.destroy_subscription(subscription)


def test_client_blocking_call_after_the_node_left_an_executor(harness):
    """A node that rclpy.spin_once used (and left) still gets blocking answers."""
    node = rclpy.create_node('spun_once_client', context=harness.client.context)
    other = SingleThreadedExecutor(context=harness.client.context)
    try:
        other.add_node(node)
        other.spin_once(timeout_sec=0.01)
        other.remove_node(node)
        client = MountAnalysisClient(node, NODE, timeout_s=5.0)
        assert client.get_modes()['schema'] == 'mount_analysis/modes/1'
    finally:
        other.shutdown()
        node.destroy_node()


def test_integers_are_accepted_for_doubles_at_runtime_as_in_files(harness, model):
    """An int for body.mass and an int list for a position are widened, as a file's are."""
    mount = model.system.mount_names[0]
    result = harness.set_atomically({'body.mass': 60,
                                     f'mounts.{mount}.orientation_deg': [0, 0, 0]})
    assert result.successful, result.reason
    mass, angles = harness.get(['body.mass', f'mounts.{mount}.orientation_deg'])
    assert isinstance(mass, float) and mass == 60.0
    assert list(angles) == [0.0, 0.0, 0.0]
    modes = harness.document('get_modes')
    flat = load_parameters_file(PARAMS_FILE)
    flat.update({'body.mass': 60.0, f'mounts.{mount}.orientation_deg': [0.0, 0.0, 0.0]})
    expected = modes_document(analyse(configuration_from_parameters(flat)))
    assert modes == expected


def test_a_bad_mount_list_is_named_even_when_mount_parameters_change_too(harness, model):
    """mount_names = ['1bad', ...] with mounts.<old>.* in the same call blames mount_names."""
    mount = model.system.mount_names[0]
    result = harness.set_atomically({
        'mount_names': ['1bad'] + model.system.mount_names[1:],
        f'mounts.{mount}.stiffness': [1e5, 1e5, 1e5]})
    assert not result.successful
    assert result.reason.startswith('mount_names:'), result.reason
