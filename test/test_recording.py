"""
Tests of MCAP writing, truncation robustness and reading.

Covers mount_analysis.logs.schemas (message definitions, QoS metadata), mount_analysis.logs.writer
(the writer) and mount_analysis.logs.reader (the reader).
"""

import errno
import json
import os
from pathlib import Path
import re
import shutil
import signal
import struct
import subprocess
import sys
import textwrap
import time

from mcap.reader import make_reader
from mcap.writer import Writer
from mcap_ros2.decoder import DecoderFactory
from mount_analysis.logs.reader import LogError, read_log
from mount_analysis.logs.target import create_recording_file
from mount_analysis.logs.writer import McapRecorder, RecordingError
from mount_analysis.logs.schemas import (
    DEFINITION_SEPARATOR, message_definition, offered_qos_profiles_yaml)
import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
WRENCH = 'geometry_msgs/msg/WrenchStamped'
JOINTS = 'sensor_msgs/msg/JointState'
JOINT_NAMES = ['x', 'y', 'z', 'theta_x', 'theta_y', 'theta_z']

# ---------------------------------------------------------------------------------------------
# A small CDR (XCDR1, little endian) encoder, independent of mcap_ros2 and rclpy.


class _Cdr:
    def __init__(self):
        self.body = bytearray()

    def _align(self, size):
        self.body += b'\0' * (-len(self.body) % size)

    def put(self, fmt, *values):
        self._align(struct.calcsize(fmt[-1]))
        self.body += struct.pack('<' + fmt, *values)

    def string(self, text):
        raw = text.encode() + b'\0'
        self.put('I', len(raw))
        self.body += raw

    def doubles(self, values):
        self.put('I', len(values))
        if values:
            self.put(f'{len(values)}d', *values)

    def bytes(self):
        return b'\0\x01\0\0' + bytes(self.body)


def encode_wrench(sec, nanosec, frame, force, torque):
    cdr = _Cdr()
    cdr.put('i', sec)
    cdr.put('I', nanosec)
    cdr.string(frame)
    cdr.put('3d', *force)
    cdr.put('3d', *torque)
    return cdr.bytes()


def encode_joints(sec, nanosec, frame, names, position, velocity, effort):
    cdr = _Cdr()
    cdr.put('i', sec)
    cdr.put('I', nanosec)
    cdr.string(frame)
    cdr.put('I', len(names))
    for name in names:
        cdr.string(name)
    for values in (position, velocity, effort):
        cdr.doubles(values)
    return cdr.bytes()


def wrench_values(i):
    return (100 + i // 1000, (i * 1000) % 1_000_000_000, 'engine',
            (1.5 * i, -2.0, 0.25), (0.0, 10.0 + i, -3.5))


def joint_values(i):
    return (100 + i // 1000, (i * 1000) % 1_000_000_000, 'body', JOINT_NAMES,
            [0.001 * i + k for k in range(6)], [-0.5 * k for k in range(6)],
            [float(i * k) for k in range(6)])


def record_sample(path, count=200, **options):
    """Record ``count`` WrenchStamped and JointState messages; return what was written."""
    written = {'/torque': [], '/response': []}
    qos = offered_qos_profiles_yaml([{'depth': 5, 'reliability': 'best_effort'}])
    with McapRecorder(path, **options) as recorder:
        torque = recorder.add_channel('/torque', WRENCH, offered_qos_profiles_yaml=qos)
        response = recorder.add_channel('/response', 'sensor_msgs/JointState')
        recorder.add_metadata('mount_analysis/parameters', {'body.mass': '150.0'})
        for i in range(count):
            t = 1_700_000_000_000_000_000 + i * 1_000_000
            data = encode_wrench(*wrench_values(i))
            recorder.write(torque, data, t, t - 500)
            written['/torque'].append((t, t - 500, data))
            data = encode_joints(*joint_values(i))
            recorder.write(response, data, t + 10)
            written['/response'].append((t + 10, t + 10, data))
        stored = recorder.add_metadata('mount_analysis/parameters', {'body.mass': '160.0'})
        assert stored == 'mount_analysis/parameters#2'
        recorder.add_metadata('mount_analysis/version', {'version': '0.1.0'})
    return recorder.path, written


def assert_wrench(message, i):
    sec, nanosec, frame, force, torque = wrench_values(i)
    assert (message.header.stamp.sec, message.header.stamp.nanosec) == (sec, nanosec)
    assert message.header.frame_id == frame
    f, m = message.wrench.force, message.wrench.torque
    assert (f.x, f.y, f.z) == force
    assert (m.x, m.y, m.z) == torque


def assert_joints(message, i):
    sec, nanosec, frame, names, position, velocity, effort = joint_values(i)
    assert (message.header.stamp.sec, message.header.stamp.nanosec) == (sec, nanosec)
    assert message.header.frame_id == frame
    assert list(message.name) == names
    assert list(message.position) == position
    assert list(message.velocity) == velocity
    assert list(message.effort) == effort


# ---------------------------------------------------------------------------------------------
# Message definitions


def _write_msg(root, package, name, text):
    path = root / package / 'msg' / f'{name}.msg'
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def test_message_definition_layout_as_rosbag2(tmp_path):
    share = tmp_path / 'share'
    header = '# stamp and frame\nbuiltin_interfaces/Time stamp\nstring frame_id\n'
    stamp = 'int32 sec\nuint32 nanosec\n'
    inner = 'float64 x  # metres\nfloat64[3] v\n'
    outer = ('# Outer: comments, constants, arrays, relative and Header types\n'
             'uint8 MODE_A=1\nstring NAME="a # not a comment"\n'
             'Header header\nInner[] items\nInner[2] pair\nstring<=8 label\n'
             'builtin_interfaces/Time t\n')
    _write_msg(share, 'std_msgs', 'Header', header)
    _write_msg(share, 'builtin_interfaces', 'Time', stamp)
    _write_msg(share, 'demo_msgs', 'Inner', inner)
    _write_msg(share, 'demo_msgs', 'Outer', outer)

    def part(name, text):
        return f'\n{"=" * 80}\nMSG: {name}\n{text}'

    # Dependencies sorted, depth first, each once (Time comes with Header and not again).
    expected = (outer + part('builtin_interfaces/Time', stamp) + part('demo_msgs/Inner', inner)
                + part('std_msgs/Header', header))
    assert message_definition('demo_msgs/msg/Outer', [str(share)]) == expected
    assert message_definition('demo_msgs/Outer', [str(share)]) == expected
    # A prefix directory (with share/ below it) works as well.
    assert message_definition('demo_msgs/msg/Outer', [str(tmp_path)]) == expected
    assert DEFINITION_SEPARATOR == '=' * 80
    with pytest.raises(LookupError, match='demo_msgs/msg/Missing'):
        message_definition('demo_msgs/msg/Missing', [str(share)])
    with pytest.raises(ValueError):
        message_definition('not a type', [str(share)])


def test_installed_definitions_nest_each_type_once():
    text = message_definition(WRENCH)
    for nested in ('MSG: std_msgs/Header', 'MSG: builtin_interfaces/Time',
                   'MSG: geometry_msgs/Wrench', 'MSG: geometry_msgs/Vector3'):
        assert text.count(nested) == 1
    assert text.count(DEFINITION_SEPARATOR) == 4
    assert text.startswith('# A wrench with reference coordinate frame and timestamp')
    joints = message_definition(JOINTS)
    assert 'MSG: std_msgs/Header' in joints and 'float64[] effort' in joints


def test_offered_qos_profiles_yaml_is_rosbag2_version_9():
    text = offered_qos_profiles_yaml([
        {'depth': 7, 'reliability': 'best_effort', 'durability': 'transient_local',
         'deadline': 1_500_000_000, 'lifespan': None}])
    assert yaml.safe_load(text) == [{
        'history': 'keep_last', 'depth': 7, 'reliability': 'best_effort',
        'durability': 'transient_local', 'deadline': {'sec': 1, 'nsec': 500_000_000},
        'lifespan': {'sec': 9223372036, 'nsec': 854775807}, 'liveliness': 'automatic',
        'liveliness_lease_duration': {'sec': 0, 'nsec': 0},
        'avoid_ros_namespace_conventions': False}]
    assert text.startswith('- history: keep_last\n  depth: 7\n')
    assert offered_qos_profiles_yaml([]) == ''


# ---------------------------------------------------------------------------------------------
# Writing and reading back


@pytest.mark.parametrize('compression', ['zstd', 'lz4', 'none'])
def test_round_trip(tmp_path, compression):
    path, written = record_sample(tmp_path / 'run.mcap', compression=compression,
                                  chunk_size=8 * 1024)
    log = read_log(path)
    assert not log.truncated and log.problems == []
    assert log.bytes_read == log.file_size == os.path.getsize(path)
    assert log.profile == 'ros2'
    assert list(log.channels) == ['/torque', '/response']
    torque, response = log.channels['/torque'], log.channels['/response']
    assert (torque.type_name, response.type_name) == (WRENCH, JOINTS)
    for channel in (torque, response):
        assert (channel.schema_encoding, channel.message_encoding) == ('ros2msg', 'cdr')
        assert channel.count == 200
    assert torque.definition == message_definition(WRENCH)
    assert yaml.safe_load(torque.qos)[0]['reliability'] == 'best_effort'
    assert response.metadata == {'offered_qos_profiles': ''}
    assert log.metadata == {
        'mount_analysis/parameters': {'body.mass': '150.0'},
        'mount_analysis/parameters#2': {'body.mass': '160.0'},
        'mount_analysis/version': {'version': '0.1.0'}}
    assert log.metadata_records('mount_analysis/parameters') == [
        {'body.mass': '150.0'}, {'body.mass': '160.0'}]
    assert log.metadata_records('mount_analysis') == []
    for topic, check in (('/torque', assert_wrench), ('/response', assert_joints)):
        messages = log.messages[topic]
        assert [(m.log_time_ns, m.publish_time_ns, m.data) for m in messages] == written[topic]
        assert [m.sequence for m in messages] == list(range(1, 201))
        for i, (_, _, message) in enumerate(log.decoded(topic)):
            check(message, i)
    assert log.start_ns == written['/torque'][0][0]
    assert log.end_ns == written['/response'][-1][0]
    assert log.duration_s == pytest.approx(0.199 + 10e-9)
    merged = [m.log_time_ns for m in log.iter_messages()]
    assert merged == sorted(merged) and len(merged) == log.message_count == 400


def test_indexed_reader_and_mcap_ros2_decoder_read_the_file(tmp_path):
    path, written = record_sample(tmp_path / 'run.mcap', chunk_size=4 * 1024)
    with open(path, 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary.statistics.message_count == 400
        assert len(summary.chunk_indexes) > 3
        assert {s.name: s.encoding for s in summary.schemas.values()} == {
            WRENCH: 'ros2msg', JOINTS: 'ros2msg'}
        assert len(summary.metadata_indexes) == 3
        decoded = list(reader.iter_decoded_messages(topics=['/torque']))
    assert [m.log_time for _, _, m, _ in decoded] == [t for t, _, _ in written['/torque']]
    for i, (_, _, _, message) in enumerate(decoded):
        assert_wrench(message, i)


def test_mcap_doctor_finds_no_problem(tmp_path):
    doctor = Path(sys.executable).parent / 'pymcap-cli'
    if not doctor.exists():
        pytest.skip('pymcap-cli is not installed next to the python executable')
    path, _ = record_sample(tmp_path / 'run.mcap', chunk_size=4 * 1024)
    result = subprocess.run([str(doctor), 'doctor', '--format', 'jsonl', path],
                            capture_output=True, text=True, timeout=120)
    lines = [json.loads(line) for line in result.stdout.splitlines() if line.startswith('{')]
    summary = [line for line in lines if line['type'] == 'summary']
    bad = [line for line in lines
           if line['type'] == 'finding' and line['severity'] in ('error', 'warning')]
    assert result.returncode == 0, result.stdout + result.stderr
    assert bad == [] and summary[0]['errors'] == 0 and summary[0]['complete']


def test_recordings_in_a_directory_get_new_timestamped_files(tmp_path):
    recordings = [create_recording_file(str(tmp_path) + '/', str(tmp_path)) for _ in range(2)]
    for path, stream in recordings:
        McapRecorder(path, stream=stream).close()
    names = sorted(Path(path).name for path, _ in recordings)
    assert names[0] != names[1]
    for name in names:
        assert re.fullmatch(r'mount_analysis_\d{8}_\d{6}(_\d+)?\.mcap', name)
        assert read_log(tmp_path / name).truncated is False


def test_a_directory_given_as_the_file_is_a_recording_error(tmp_path):
    with pytest.raises(RecordingError, match='cannot create the recording'):
        McapRecorder(tmp_path)


def test_channels_and_state_errors(tmp_path):
    recorder = McapRecorder(tmp_path / 'a.mcap')
    channel = recorder.add_channel('/torque', WRENCH)
    assert recorder.add_channel('/torque', 'geometry_msgs/WrenchStamped') == channel
    with pytest.raises(ValueError, match='already recorded'):
        recorder.add_channel('/torque', JOINTS)
    with pytest.raises(ValueError, match='unknown channel'):
        recorder.write(channel + 10, b'', 0)
    with pytest.raises(TypeError):
        recorder.add_metadata('bad', {'mass': 150.0})
    recorder.close()
    recorder.close()
    assert recorder.closed and not recorder.failed
    with pytest.raises(RecordingError, match='closed'):
        recorder.write(channel, b'', 0)


# ---------------------------------------------------------------------------------------------
# Robustness: truncation, kill, chunk age, I/O errors


def test_truncated_copy_keeps_the_complete_chunks(tmp_path):
    path, written = record_sample(tmp_path / 'run.mcap', count=2000, chunk_size=16 * 1024)
    size = os.path.getsize(path)
    cut = int(0.6 * size)
    with open(path, 'rb') as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes
    complete = [c for c in chunks if c.chunk_start_offset + c.chunk_length <= cut]
    assert 3 < len(complete) < len(chunks)
    last_time = max(c.message_end_time for c in complete)
    expected = {topic: [w for w in rows if w[0] <= last_time] for topic, rows in written.items()}
    truncated = tmp_path / 'cut.mcap'
    truncated.write_bytes(Path(path).read_bytes()[:cut])

    log = read_log(truncated)
    assert log.truncated and log.file_size == cut
    # Read up to the cut chunk (past the message indexes that follow the last complete one).
    cut_chunk = chunks[len(complete)]
    cut_start = cut_chunk.chunk_start_offset
    assert cut_start <= cut < cut_start + cut_chunk.chunk_length
    assert log.bytes_read == cut_start
    # Reported as truncated, not as corrupt.
    assert len(log.problems) == 1 and 'truncated' in log.problems[0]
    for topic, rows in expected.items():
        got = [(m.log_time_ns, m.publish_time_ns, m.data) for m in log.messages[topic]]
        # Everything of the complete chunks, and nothing past them (the cut chunk is dropped).
        assert got == rows
    assert log.metadata_records('mount_analysis/parameters') == [{'body.mass': '150.0'}]
    for i, (_, _, message) in enumerate(log.decoded('/torque')):
        assert_wrench(message, i)


def test_old_chunks_reach_the_file_before_close(tmp_path):
    now = [0.0]
    recorder = McapRecorder(tmp_path / 'open.mcap', chunk_size=1 << 30, max_chunk_age_s=1.0,
                            clock=lambda: now[0])
    channel = recorder.add_channel('/torque', WRENCH)
    for i in range(10):
        now[0] = 0.1 * i
        recorder.write(channel, encode_wrench(*wrench_values(i)), i)
    # Read the open file, as after a SIGKILL: no chunk is old enough yet.
    assert read_log(recorder.path).message_count == 0
    now[0] = 1.05
    recorder.write(channel, encode_wrench(*wrench_values(10)), 10)
    log = read_log(recorder.path)
    assert log.truncated and log.channels['/torque'].count == 11
    for i, (_, _, message) in enumerate(log.decoded('/torque')):
        assert_wrench(message, i)
    # A timer calling flush_if_due writes out the last messages when no more arrive.
    now[0] = 2.0
    recorder.write(channel, encode_wrench(*wrench_values(11)), 11)
    recorder.flush_if_due()
    assert read_log(recorder.path).message_count == 11
    now[0] = 3.0
    recorder.flush_if_due()
    assert read_log(recorder.path).message_count == 12
    recorder.close()
    log = read_log(recorder.path)
    assert not log.truncated and log.message_count == 12


_KILLED_WRITER = textwrap.dedent('''
    import sys, time
    sys.path[:0] = [sys.argv[2], sys.argv[3]]
    from mount_analysis.logs.writer import McapRecorder
    from test_recording import encode_wrench, wrench_values
    recorder = McapRecorder(sys.argv[1])
    channel = recorder.add_channel('/torque', 'geometry_msgs/msg/WrenchStamped')
    recorder.add_metadata('start', {'ok': 'yes'})
    print('ready', flush=True)
    i = 0
    while True:
        recorder.write(channel, encode_wrench(*wrench_values(i)), time.time_ns())
        i += 1
        time.sleep(0.001)
''')


@pytest.mark.slow
def test_sigkill_leaves_all_but_the_last_second(tmp_path):
    path = tmp_path / 'killed.mcap'
    child = subprocess.Popen(
        [sys.executable, '-c', _KILLED_WRITER, str(path), str(REPO), str(REPO / 'test')],
        stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == 'ready'
        time.sleep(3.0)
        killed_ns = time.time_ns()
        child.send_signal(signal.SIGKILL)
        child.wait(timeout=10)
    finally:
        child.kill()
    log = read_log(path)
    assert log.truncated and log.metadata == {'start': {'ok': 'yes'}}
    assert log.message_count > 100
    # Chunks are at most 1 s old when written, so at most ~1 s (plus scheduling) is lost.
    assert (killed_ns - log.end_ns) * 1e-9 < 1.5
    for i, (_, _, message) in enumerate(log.decoded('/torque')):
        assert_wrench(message, i)


def test_unwritable_path_raises_recording_error(tmp_path):
    blocker = tmp_path / 'a_file'
    blocker.write_text('not a directory')
    with pytest.raises(RecordingError, match='cannot create the recording') as info:
        McapRecorder(blocker / 'x.mcap')
    assert info.value.errno == errno.ENOTDIR
    assert isinstance(info.value, OSError)
    if os.path.exists('/dev/full'):
        with pytest.raises(RecordingError) as info:
            McapRecorder('/dev/full')
        assert info.value.errno == errno.ENOSPC


_LIMITED_WRITER = textwrap.dedent('''
    import json, resource, signal, sys
    sys.path[:0] = [sys.argv[2], sys.argv[3]]
    from mount_analysis.logs.writer import McapRecorder, RecordingError
    from test_recording import encode_wrench, wrench_values
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (int(sys.argv[4]), int(sys.argv[4])))
    recorder = McapRecorder(sys.argv[1], chunk_size=4096)
    channel = recorder.add_channel('/torque', 'geometry_msgs/msg/WrenchStamped')
    accepted, error = 0, None
    for i in range(100000):
        try:
            recorder.write(channel, encode_wrench(*wrench_values(i)), i)
            accepted += 1
        except RecordingError as exc:
            error = exc
            break
    try:
        recorder.write(channel, b'', 0)
        again = 'no error'
    except RecordingError as exc:
        again = str(exc)
    recorder.close()
    recorder.close()
    print(json.dumps({'accepted': accepted, 'errno': error.errno, 'message': str(error),
                      'again': again, 'failed': recorder.failed}))
''')


def test_write_error_fails_clearly_and_keeps_what_was_written(tmp_path):
    path = tmp_path / 'limited.mcap'
    limit = 64 * 1024
    result = subprocess.run(
        [sys.executable, '-c', _LIMITED_WRITER, str(path), str(REPO), str(REPO / 'test'),
         str(limit)], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report['errno'] == errno.EFBIG and report['failed']
    assert str(path) in report['message'] and 'failed' in report['message']
    assert 'failed' in report['again']
    assert os.path.getsize(path) <= limit
    log = read_log(path)
    # The file was cut back to its last complete chunk.
    assert log.truncated and log.bytes_read == log.file_size == os.path.getsize(path)
    # Only whole chunks were kept, and they hold all accepted messages but the lost chunk's.
    count = log.channels['/torque'].count
    assert 0 < count <= report['accepted']
    assert report['accepted'] - count < 4096 // 80
    assert not [p for p in log.problems if 'corrupt' in p]
    for i, (_, _, message) in enumerate(log.decoded('/torque')):
        assert_wrench(message, i)


# ---------------------------------------------------------------------------------------------
# Reading bad input


def test_not_an_mcap_file_raises_log_error(tmp_path):
    empty = tmp_path / 'empty.mcap'
    empty.write_bytes(b'')
    with pytest.raises(LogError, match='empty'):
        read_log(empty)
    text = tmp_path / 'params.yaml'
    text.write_text('body:\n  mass: 150\n')
    with pytest.raises(LogError, match='not an MCAP file'):
        read_log(text)
    assert issubclass(LogError, ValueError)


def test_unknown_schema_encoding_is_reported_and_kept_raw(tmp_path):
    path = tmp_path / 'mixed.mcap'
    with open(path, 'wb') as stream:
        writer = Writer(stream)
        writer.start('ros2', 'test')
        proto = writer.register_schema('demo.Thing', 'protobuf', b'\x0a\x00')
        ros = writer.register_schema(WRENCH, 'ros2msg', message_definition(WRENCH).encode())
        thing = writer.register_channel('/thing', 'protobuf', proto)
        torque = writer.register_channel('/torque', 'cdr', ros)
        writer.add_message(thing, 1, b'\x08\x01', 1)
        writer.add_metadata('params', {'n': '1'})
        writer.add_metadata('params', {'n': '2'})
        writer.add_message(torque, 2, encode_wrench(*wrench_values(0)), 2)
        writer.finish()
    log = read_log(path)
    assert not log.truncated
    assert len(log.problems) == 1 and '/thing' in log.problems[0]
    assert 'protobuf' in log.problems[0]
    assert log.metadata_records('params') == [{'n': '1'}, {'n': '2'}]
    assert log.messages['/thing'][0].data == b'\x08\x01'
    assert not log.channels['/thing'].decodable
    with pytest.raises(LogError, match='/thing'):
        log.messages['/thing'][0].decode()
    assert_wrench(log.messages['/torque'][0].decode(), 0)


def test_corrupt_chunk_is_skipped_and_reported(tmp_path):
    path, written = record_sample(tmp_path / 'run.mcap', count=1000, chunk_size=8 * 1024,
                                  compression='none')
    with open(path, 'rb') as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes
    victim = chunks[2]
    data = bytearray(Path(path).read_bytes())
    middle = victim.chunk_start_offset + victim.chunk_length // 2
    data[middle:middle + 8] = b'\xff' * 8
    damaged = tmp_path / 'damaged.mcap'
    damaged.write_bytes(bytes(data))
    log = read_log(damaged)
    assert not log.truncated
    assert len([p for p in log.problems if 'CHUNK' in p and 'corrupt' in p]) == 1
    lost = {t for rows in written.values() for t, _, _ in rows
            if victim.message_start_time <= t <= victim.message_end_time}
    kept = {m.log_time_ns for m in log.iter_messages()}
    assert kept == {t for rows in written.values() for t, _, _ in rows} - lost


def test_topic_filter_and_progress(tmp_path):
    path, _ = record_sample(tmp_path / 'run.mcap', count=300)
    calls = []
    log = read_log(path, topics=['/response'], progress=lambda done, total: calls.append(
        (done, total)))
    assert list(log.messages) == ['/response'] and len(log.messages['/response']) == 300
    assert log.channels['/torque'].count == 300
    assert calls[-1] == (os.path.getsize(path),) * 2


# ---------------------------------------------------------------------------------------------
# With ROS: the bytes rclpy makes are recorded and read back identically.


@pytest.mark.ros
def test_rclpy_messages_round_trip(tmp_path):
    serialization = pytest.importorskip('rclpy.serialization')
    from geometry_msgs.msg import WrenchStamped
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    sent = WrenchStamped()
    sent.header.stamp.sec, sent.header.stamp.nanosec = 12, 345
    sent.header.frame_id = 'engine'
    sent.wrench.force.x, sent.wrench.torque.z = 1.25, -300.5
    joints = JointState()
    joints.header.frame_id = 'body'
    joints.name = JOINT_NAMES
    joints.position = [0.1 * k for k in range(6)]
    joints.velocity = [0.2 * k for k in range(6)]
    joints.effort = [0.3 * k for k in range(6)]
    wrench_bytes = serialization.serialize_message(sent)
    joint_bytes = serialization.serialize_message(joints)
    # The hand encoder above agrees with rclpy (compared decoded: rclpy leaves padding bytes
    # uninitialised).
    assert serialization.deserialize_message(
        encode_wrench(12, 345, 'engine', (1.25, 0, 0), (0, 0, -300.5)), WrenchStamped) == sent
    assert serialization.deserialize_message(encode_joints(
        0, 0, 'body', JOINT_NAMES, list(joints.position), list(joints.velocity),
        list(joints.effort)), JointState) == joints

    qos = QoSProfile(depth=3, reliability=ReliabilityPolicy.BEST_EFFORT)
    with McapRecorder(tmp_path / 'ros.mcap') as recorder:
        torque = recorder.add_channel('/torque', WRENCH,
                                      offered_qos_profiles_yaml=offered_qos_profiles_yaml([qos]))
        response = recorder.add_channel('/response', JOINTS)
        recorder.write(torque, wrench_bytes, 1000, 12_000_000_345)
        recorder.write(response, joint_bytes, 2000)
    log = read_log(recorder.path)
    assert log.problems == []
    profile = yaml.safe_load(log.channels['/torque'].qos)[0]
    assert (profile['depth'], profile['reliability'], profile['history']) == (
        3, 'best_effort', 'keep_last')
    got = log.messages['/torque'][0]
    assert got.publish_time_ns == 12_000_000_345
    assert serialization.deserialize_message(got.data, WrenchStamped) == sent
    decoded = got.decode()
    assert decoded.header.frame_id == 'engine' and decoded.wrench.torque.z == -300.5
    assert decoded.wrench.force.x == 1.25
    back = serialization.deserialize_message(log.messages['/response'][0].data, JointState)
    assert back == joints
    assert list(log.messages['/response'][0].decode().effort) == list(joints.effort)
    text = message_definition('geometry_msgs/msg/WrenchStamped')
    for nested in ('MSG: std_msgs/Header', 'MSG: builtin_interfaces/Time',
                   'MSG: geometry_msgs/Wrench', 'MSG: geometry_msgs/Vector3'):
        assert nested in text


def test_copy_of_open_recording_is_readable(tmp_path):
    """A log copied while the recorder runs (e.g. by a backup) reads as truncated."""
    recorder = McapRecorder(tmp_path / 'live.mcap', chunk_size=2048)
    channel = recorder.add_channel('/torque', WRENCH)
    for i in range(500):
        recorder.write(channel, encode_wrench(*wrench_values(i)), i)
    copy = tmp_path / 'copy.mcap'
    shutil.copyfile(recorder.path, copy)
    recorder.close()
    log = read_log(copy)
    assert log.truncated and 400 < log.message_count < 500


_SWAPPING_WRITER = textwrap.dedent('''
    import os, resource, signal, sys
    sys.path[:0] = [sys.argv[2], sys.argv[3]]
    from mount_analysis.logs.writer import McapRecorder, RecordingError
    from test_recording import encode_wrench, wrench_values
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (int(sys.argv[4]), int(sys.argv[4])))
    path, outside = sys.argv[1], sys.argv[5]
    recorder = McapRecorder(path, chunk_size=4096)
    channel = recorder.add_channel('/torque', 'geometry_msgs/msg/WrenchStamped')
    try:
        for i in range(100000):
            recorder.write(channel, encode_wrench(*wrench_values(i)), i)
    except RecordingError:
        pass
    os.rename(path, path + '.moved')
    os.symlink(outside, path)
    recorder.close()
''')


def test_close_after_an_error_cuts_its_own_file_not_a_link_swapped_in(tmp_path):
    """After a write error close() truncated by name: a swapped-in link cut an outside file."""
    outside = tmp_path / 'outside' / 'precious.bin'
    outside.parent.mkdir()
    outside.write_bytes(b'x' * 5_000_000)
    path = tmp_path / 'rec' / 'limited.mcap'
    path.parent.mkdir()
    limit = 64 * 1024
    result = subprocess.run(
        [sys.executable, '-c', _SWAPPING_WRITER, str(path), str(REPO), str(REPO / 'test'),
         str(limit), str(outside)], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert os.path.getsize(outside) == 5_000_000
    moved = Path(str(path) + '.moved')
    log = read_log(moved)
    assert log.truncated and log.bytes_read == log.file_size == os.path.getsize(moved)
    assert log.channels['/torque'].count > 0


def test_a_removed_file_is_seen_through_the_descriptor(tmp_path):
    """file_removed() asks the open file: True once its name is gone, False for a rename."""
    recorder = McapRecorder(tmp_path / 'a.mcap')
    try:
        assert not recorder.file_removed()
        os.rename(tmp_path / 'a.mcap', tmp_path / 'b.mcap')
        assert not recorder.file_removed()
        os.unlink(tmp_path / 'b.mcap')
        assert recorder.file_removed()
    finally:
        recorder.close()
    assert not recorder.file_removed()
