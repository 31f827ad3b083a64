"""
Recording tests with the node running as its own process, and ``replay --publish``.

One recorded session serves most tests: the node records config/focalized_hydraulic.yaml to a
directory while the test streams a 20 s torque sweep (stamped at 500 Hz, sent faster than real
time with flow control), changes ``body.mass``, stops and restarts recording with ``~/record``
and is stopped with SIGINT.  The other tests start their own node: SIGKILL mid-run and an
unwritable ``record.path``.
"""

import array
import dataclasses
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import time
import types

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from mount_analysis import __version__
from mount_analysis.cli import replay
from mount_analysis.analysis import analyse
from mount_analysis.documents import modes_document, tra_document
from mount_analysis.logs.format import INFO_RECORD, MODEL_RECORD
from mount_analysis.logs.reader import read_log
from mount_analysis.model import DOF_NAMES
from mount_analysis.params import load_configuration, NodeSettings, parameters_from_configuration
from mount_analysis.logs.writer import McapRecorder
from mount_analysis.logs.schemas import message_definition
from mount_analysis.ros.republish import message_class
from mount_analysis.torque_signals import sweep
import numpy as np
import pytest
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rostest_utils import CONFIG_DIR, domain_id, RosProcess, start_node, TestClient
from rostest_utils import wait_for_service_process
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool
import yaml

pytestmark = pytest.mark.ros

PARAMS_FILE = CONFIG_DIR / 'focalized_hydraulic.yaml'
NODE = '/mount_analysis'
MOUNTS = ['m1', 'm2', 'm3', 'm4']
STREAM_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
RATE_HZ = 500.0
SWEEP_S = 20.0
TYPES = {
    '/torque': 'geometry_msgs/msg/WrenchStamped',
    f'{NODE}/response': 'sensor_msgs/msg/JointState',
    f'{NODE}/modes': 'std_msgs/msg/String',
    f'{NODE}/markers': 'visualization_msgs/msg/MarkerArray',
    '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
    **{f'{NODE}/mounts/{name}/force': 'geometry_msgs/msg/WrenchStamped' for name in MOUNTS},
}


class Streamer:
    """The test side: torque publisher, response and diagnostics subscribers."""

    def __init__(self, client):
        self.client = client
        node = client.node
        self.torque = node.create_publisher(WrenchStamped, '/torque', STREAM_QOS)
        self.responses = []
        self.diagnostics = []
        self.response_subscription = node.create_subscription(
            JointState, f'{NODE}/response', self.responses.append, STREAM_QOS)
        node.create_subscription(DiagnosticArray, '/diagnostics', self.diagnostics.append, 10)
        assert client.spin_until(lambda: self.torque.get_subscription_count() > 0
                                 and self.response_subscription.get_publisher_count() > 0, 20.0)

    def send(self, stamp_ns, torque):
        message = WrenchStamped()
        message.header.stamp.sec, message.header.stamp.nanosec = divmod(int(stamp_ns), 10**9)
        message.header.frame_id = 'powertrain'
        message.wrench.torque.x = float(torque)
        self.torque.publish(message)

    def stream(self, stamps_ns, torques, batch=250, lag=500):
        """Publish faster than real time, never more than ``lag`` ahead of the responses."""
        target = len(self.responses) + len(stamps_ns)
        for start in range(0, len(stamps_ns), batch):
            for stamp, torque in zip(stamps_ns[start:start + batch],
                                     torques[start:start + batch]):
                self.send(stamp, torque)
            ahead = target - len(stamps_ns) + start + batch - lag
            assert self.client.spin_until(lambda: len(self.responses) >= ahead, 15.0)
        assert self.client.spin_until(lambda: len(self.responses) >= target, 15.0)

    def record(self, on):
        response = self.client.call(SetBool, f'{NODE}/record', SetBool.Request(data=on))
        return response

    def diagnostic_values(self):
        """Return the key-values of the latest /diagnostics message."""
        return {kv.key: kv.value for kv in self.diagnostics[-1].status[0].values}


def _stamps(count, first_ns):
    return first_ns + np.arange(count, dtype=np.int64) * round(1e9 / RATE_HZ)


@pytest.fixture(scope='module')
def session(tmp_path_factory):
    """Run the recorded session; return what the tests look at."""
    directory = tmp_path_factory.mktemp('records')
    domain = domain_id(41)
    wall_start = time.time_ns()
    process = start_node(domain, PARAMS_FILE, ['-p', f'record.path:={directory}',
                                               '-p', f'record.directory:={directory}'])
    client = TestClient(domain, 'recording_tester')
    try:
        wait_for_service_process(client, f'{NODE}/reset', process)
        streamer = Streamer(client)
        count = int(SWEEP_S * RATE_HZ)
        stamps = _stamps(count + 600, 10**9)
        torques = np.concatenate([sweep(np.arange(count) / RATE_HZ, 10.0, 0.5, 100.0, SWEEP_S),
                                  5.0 * np.sin(np.arange(600) * 0.1)])
        streamer.stream(stamps[:count], torques[:count])
        received_first = list(streamer.responses)
        change = client.call(SetParameters, f'{NODE}/set_parameters', SetParameters.Request(
            parameters=[Parameter('body.mass', value=60.0).to_parameter_msg()]))
        assert change.results[0].successful, change.results[0].reason
        streamer.stream(stamps[count:count + 200], torques[count:count + 200])
        stopped = streamer.record(False)
        streamer.stream(stamps[count + 200:count + 300], torques[count + 200:count + 300])
        restarted = streamer.record(True)
        streamer.diagnostics.clear()
        streamer.stream(stamps[count + 300:], torques[count + 300:])
        assert client.spin_until(lambda: streamer.diagnostics, 3.0)
        diagnostics = streamer.diagnostic_values()
        code = process.stop(signal.SIGINT)
        wall_end = time.time_ns()
        files = sorted(str(path) for path in Path(directory).glob('*.mcap'))
        yield {'files': files, 'stopped': stopped, 'restarted': restarted, 'code': code,
               'stderr': process.stderr(), 'received': received_first,
               'diagnostics': diagnostics, 'wall': (wall_start, wall_end), 'sweep': count}
    finally:
        client.close()
        process.close()


def _same(ros, other):
    """Compare an rclpy message with an mcap_ros2 decoded message field by field."""
    if hasattr(ros, 'get_fields_and_field_types'):
        return all(_same(getattr(ros, name), getattr(other, name))
                   for name in ros.get_fields_and_field_types())
    if isinstance(ros, (list, tuple, array.array, np.ndarray)):
        return len(ros) == len(other) and all(_same(a, b) for a, b in zip(ros, other))
    if isinstance(ros, bytes) and isinstance(other, int):  # a ROS byte: rclpy bytes, mcap int
        return ros == bytes([other])
    return ros == other


def test_session_makes_two_complete_files(session):
    assert session['code'] == 0, session['stderr']
    assert session['stopped'].success and session['restarted'].success
    first, second = session['files']
    assert first in session['stopped'].message and second in session['restarted'].message
    assert 'recorded' in session['stopped'].message
    for path in session['files']:
        log = read_log(path)
        assert not log.truncated and log.problems == [], log.problems
        with open(path, 'rb') as stream:
            statistics = make_reader(stream).get_summary().statistics
        assert log.message_count == statistics.message_count > 0
        assert {c.id: c.count for c in log.channels.values()} == \
            statistics.channel_message_counts
    assert session['diagnostics']['recording'] == 'on'
    assert session['diagnostics']['recording_file'] == second


def test_mcap_ros2_and_rclpy_decode_the_same_messages(session):
    counts = {}
    with open(session['files'][0], 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            ros = deserialize_message(message.data, message_class(schema.name))
            assert _same(ros, decoded), channel.topic
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    sweep_count = session['sweep']
    assert counts['/torque'] == counts[f'{NODE}/response'] == sweep_count + 200
    assert all(counts[f'{NODE}/mounts/{name}/force'] == sweep_count + 200 for name in MOUNTS)
    assert counts[f'{NODE}/modes'] == 2 and counts['/diagnostics'] >= 1
    # The recorded responses are what a subscriber received.
    log = read_log(session['files'][0], topics=[f'{NODE}/response'])
    recorded = log.decoded(f'{NODE}/response')[:sweep_count]
    for (_, _, message), received in zip(recorded, session['received']):
        assert _same(received, message)


def test_schemas_encodings_times_and_qos(session):
    log = read_log(session['files'][0])
    assert {topic: c.type_name for topic, c in log.channels.items()} == TYPES
    start, end = session['wall']
    for topic, channel in log.channels.items():
        assert channel.schema_encoding == 'ros2msg' and channel.message_encoding == 'cdr'
        assert channel.definition == message_definition(TYPES[topic])
        profile = yaml.safe_load(channel.qos)[0]
        assert profile['reliability'] == 'reliable'
        assert profile['durability'] == (
            'transient_local' if topic.endswith(('/modes', '/markers')) else 'volatile')
        for message in log.messages[topic]:
            assert start <= message.log_time_ns <= end
    for topic in ('/torque', f'{NODE}/response'):
        for log_time, publish_time, message in log.decoded(topic)[:50]:
            stamp = message.header.stamp
            assert publish_time == stamp.sec * 10**9 + stamp.nanosec
    torque_times = [m.log_time_ns for m in log.messages['/torque']]
    response_times = [m.log_time_ns for m in log.messages[f'{NODE}/response']]
    assert all(t <= r for t, r in zip(torque_times, response_times))
    assert yaml.safe_load(log.channels[f'{NODE}/response'].qos)[0]['depth'] == 1000


def test_metadata_holds_the_model_and_documents(session):
    log = read_log(session['files'][0], topics=[])
    info = log.metadata[INFO_RECORD]
    assert info['version'] == __version__ and info['node'] == NODE
    assert info['torque_topic'] == '/torque' and info['response_topic'] == f'{NODE}/response'
    records = log.metadata_records(MODEL_RECORD)
    assert [r['reason'] for r in records] == ['start', 'parameter_change']
    config = load_configuration(PARAMS_FILE)
    expected = json.loads(json.dumps(parameters_from_configuration(config)))
    start = json.loads(records[0]['parameters'])
    assert start.pop('record.path') == str(Path(session['files'][0]).parent)
    assert start.pop('record.directory') == str(Path(session['files'][0]).parent)
    expected.pop('record.path')
    expected.pop('record.directory')
    assert start == expected
    analysis = analyse(config)
    assert json.loads(records[0]['modes']) == json.loads(json.dumps(modes_document(analysis)))
    assert json.loads(records[0]['tra']) == json.loads(json.dumps(tra_document(analysis)))
    changed = json.loads(records[1]['parameters'])
    assert changed['body.mass'] == 60.0
    assert {k for k in changed if changed[k] != json.loads(records[0]['parameters'])[k]} == \
        {'body.mass'}
    assert int(records[0]['time_ns']) < int(records[1]['time_ns'])


def test_replay_check_is_at_round_off(session, capsys):
    for path in session['files']:
        code = replay.main([path, '--check', '--json'])
        document = json.loads(capsys.readouterr().out)
        check = document['check']
        assert code == 0, (path, check['problems'])
        assert check['compared'] == check['accepted'] == check['messages'] > 0
        assert check['max_relative_deviation'] <= 1e-12
    assert document['model']['changes'] == []


def test_replay_frf_of_the_recorded_sweep(session, capsys, tmp_path):
    plot = tmp_path / 'frf.png'
    code = replay.main([session['files'][0], '--frf', str(plot), '--json'])
    frf = json.loads(capsys.readouterr().out)['frf']
    assert code == 0 and plot.stat().st_size > 10000
    assert frf['samples'] == session['sweep']
    assert frf['max_relative_error'] < 0.05, frf
    assert frf['min_coherence'] > 0.95, frf


def test_sigkill_leaves_a_readable_truncated_file(tmp_path, capsys):
    domain = domain_id(42)
    path = tmp_path / 'killed.mcap'
    process = start_node(domain, PARAMS_FILE, ['-p', f'record.path:={path}',
                                               '-p', f'record.directory:={tmp_path}'])
    client = TestClient(domain, 'kill_tester')
    try:
        wait_for_service_process(client, f'{NODE}/reset', process)
        streamer = Streamer(client)
        end = time.monotonic() + 3.0
        while time.monotonic() < end:
            streamer.send(time.time_ns(), 1.0)
            client.spin_for(0.005)
        last_sent = time.time_ns()
        process.process.kill()
        process.wait()
    finally:
        client.close()
        process.close()
    log = read_log(path)
    assert log.truncated
    torque = log.messages['/torque']
    assert len(torque) > 100
    loss_s = (last_sent - torque[-1].log_time_ns) * 1e-9
    assert loss_s < 1.5, loss_s
    code = replay.main([str(path), '--json', '--check'])
    captured = capsys.readouterr()
    document = json.loads(captured.out)
    assert code == 0 and document['truncated'] and 'truncated' in captured.err
    assert document['check']['max_relative_deviation'] <= 1e-12


def test_unwritable_record_path_is_reported_and_the_node_simulates(tmp_path):
    domain = domain_id(43)
    blocker = tmp_path / 'a_file'
    blocker.write_text('not a directory\n')
    target = blocker / 'run.mcap'
    process = start_node(domain, PARAMS_FILE, ['-p', f'record.path:={target}',
                                               '-p', f'record.directory:={tmp_path}'])
    client = TestClient(domain, 'unwritable_tester')
    try:
        wait_for_service_process(client, f'{NODE}/reset', process)
        streamer = Streamer(client)
        streamer.stream(_stamps(50, 10**9), np.ones(50))
        assert len(streamer.responses) == 50
        assert client.spin_until(lambda: streamer.diagnostics, 3.0)
        values = streamer.diagnostic_values()
        assert values['recording'] == 'failed' and 'Not a directory' in values['recording_error']
        answer = streamer.record(True)
        assert not answer.success and 'Not a directory' in answer.message
        streamer.stream(_stamps(20, 2 * 10**9), np.ones(20))
        assert process.returncode is None
        assert process.stop(signal.SIGINT) == 0
        stderr = process.stderr()
        assert f'recording to {target} failed' in stderr and 'keeps simulating' in stderr
    finally:
        client.close()
        process.close()
    assert not target.exists()


def test_publish_republishes_with_the_recorded_timing(tmp_path):
    path = tmp_path / 'small.mcap'
    count, period_ns = 200, 10_000_000
    with McapRecorder(path) as recorder:
        channel = recorder.add_channel(f'{NODE}/response', 'sensor_msgs/msg/JointState')
        for k in range(count):
            message = JointState(name=list(DOF_NAMES), position=[float(k)] * 6)
            stamp = 10**9 + k * period_ns
            message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp, 10**9)
            recorder.write(channel, serialize_message(message), stamp)
    domain = domain_id(44)
    client = TestClient(domain, 'publish_tester')
    received = []
    client.node.create_subscription(
        JointState, f'{NODE}/response',
        lambda message: received.append((time.monotonic(), message)), STREAM_QOS)
    player = RosProcess('mount_analysis.cli.replay',
                        [str(path), '--publish', '--rate', '2', '--delay', '15'], domain)
    try:
        assert client.spin_until(lambda: len(received) == count or player.returncode is not None,
                                 30.0)
        client.spin_until(lambda: player.returncode is not None, 10.0)
        client.spin_for(0.2)
        player_output = player.stdout() + player.stderr()
        assert player.returncode == 0, player_output
    finally:
        client.close()
        player.close()
    assert len(received) == count, player_output
    assert [m.position[0] for _, m in received] == [float(k) for k in range(count)]
    span = received[-1][0] - received[0][0]
    expected = (count - 1) * period_ns * 1e-9 / 2
    assert abs(span - expected) < 0.25 * expected, span


class FakeClock:
    """A node clock that advances 1 us per reading."""

    def __init__(self):
        self.ns = 10**18

    def now(self):
        self.ns += 1000
        return types.SimpleNamespace(nanoseconds=self.ns)


class FakeLogger:
    """Collects error messages."""

    def __init__(self):
        self.errors = []

    def info(self, text):
        pass

    def error(self, text):
        self.errors.append(text)


class FakeNode:
    """What NodeRecorder uses of a node, without ROS."""

    context = types.SimpleNamespace(ok=lambda: True)

    def __init__(self):
        self.clock, self.logger = FakeClock(), FakeLogger()

    def get_clock(self):
        return self.clock

    def get_logger(self):
        return self.logger

    def get_fully_qualified_name(self):
        return NODE

    def get_name(self):
        return NODE[1:]


def fake_recorder(directory):
    """Return a NodeRecorder of the test engine on a FakeNode, and the node."""
    from mount_analysis.ros.recorder import NodeRecorder
    from mount_analysis.simulation import Simulation

    base = load_configuration(PARAMS_FILE)
    node_settings = NodeSettings({**base.node.values, 'record.directory': str(directory)})
    config = dataclasses.replace(base, node=node_settings)
    node = FakeNode()
    simulation = Simulation(config.system.design(), config.node.frame_id)
    return NodeRecorder(node, simulation, lambda: config, lambda: analyse(config), {}), node


RESPONSE_ENTITY = types.SimpleNamespace(topic_name=f'{NODE}/response', msg_type=JointState,
                                        qos_profile=QoSProfile(depth=1000))

FULL_DISK_SCRIPT = '''
import json, os, resource, sys
sys.path.insert(0, sys.argv[1])
from sensor_msgs.msg import JointState
from test_node_recording import fake_recorder, RESPONSE_ENTITY

recorder, node = fake_recorder(os.path.dirname(sys.argv[2]))
recorder.start(sys.argv[2])
resource.setrlimit(resource.RLIMIT_FSIZE, (int(sys.argv[3]), int(sys.argv[3])))
sent = 0
while recorder.active and sent < 200000:
    message = JointState(position=[float(sent)] * 6)
    message.header.stamp.sec = 1 + sent
    recorder.record(RESPONSE_ENTITY, message)
    sent += 1
for _ in range(10):
    recorder.record(RESPONSE_ENTITY, JointState())
recorder.flush_if_due()
recorder.close()
print(json.dumps({'sent': sent, 'errors': node.logger.errors,
                  'diagnostics': recorder.diagnostic_values()}))
'''


def test_restart_on_a_file_path_makes_a_new_file(tmp_path):
    recorder, _ = fake_recorder(tmp_path)
    target = tmp_path / 'run.mcap'
    assert recorder.start(str(target)) == str(target)
    recorder.record(RESPONSE_ENTITY, JointState(position=[1.0] * 6))
    assert 'recorded 1 messages' in recorder.stop()
    second = recorder.start(str(target))
    assert second == str(tmp_path / 'run_2.mcap')
    recorder.record(RESPONSE_ENTITY, JointState(position=[2.0] * 6))
    recorder.close()
    assert recorder.diagnostic_values()['recording'] == 'off'
    for path, value in ((target, 1.0), (second, 2.0)):
        log = read_log(path)
        assert not log.truncated
        assert [m.position[0] for _, _, m in log.decoded(f'{NODE}/response')] == [value]


def test_full_disk_stops_recording_and_keeps_what_was_written(tmp_path):
    path = tmp_path / 'full.mcap'
    limit = 400_000
    result = subprocess.run(
        [sys.executable, '-c', FULL_DISK_SCRIPT, str(Path(__file__).parent), str(path),
         str(limit)],
        capture_output=True, text=True, timeout=60,
        env=dict(os.environ, PYTHONPATH=str(CONFIG_DIR.parent)))
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report['diagnostics']['recording'] == 'failed'
    assert 'File too large' in report['diagnostics']['recording_error']
    assert len(report['errors']) == 1 and 'keeps simulating' in report['errors'][0]
    log = read_log(path)
    assert log.truncated and log.metadata_records(MODEL_RECORD)
    positions = [m.position[0] for _, _, m in log.decoded('/mount_analysis/response')]
    assert positions == [float(k) for k in range(len(positions))]
    assert 0.5 * limit < log.bytes_read <= limit
    assert len(positions) > 1000
