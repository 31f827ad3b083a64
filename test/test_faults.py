"""
Fault and load tests of the mount_analysis node run as its own process.

The node runs the built-in default engine; one node process serves the stream tests, the
signal and recording-target tests start their own. Torque comes from ``test/torque_stream.py``
in a separate process (reliable, keep-last 1000), and the test counts ``~/response`` on a
reliable keep-all subscription (:class:`fault_utils.ResponseCounter`).

Sustainable rate (``fault_utils.SUSTAINABLE_RATE_HZ`` = 2000 messages/s), measured on 2 cores
with the node, the publisher and the counting process on them: publishing as fast as possible
(about 65,000 messages/s) the node got 1,395 of 30,000 (the keep-last 1000 queues overflow);
at 5000/s 19,329 of 30,000; at 3000/s and 2500/s none or a few tens lost per 30,000-100,000,
depending on the other load on the machine (a quiet machine took 30,000 at 4000/s without a
loss once the node took queued messages in one wake-up); at 2000/s none lost, also with other
test runs loading the machine, the node process using about 0.19 ms of CPU per message (40 %
of one core). A stall of the node shorter than 0.5 s is absorbed by the 1000-deep queue at
that rate. bench/soak.py streams at that rate for 10 minutes.

The tests that add other work to the stream (service clients, parameter changes, a failing
recording) stream at ``FAULT_RATE_HZ`` = 500 messages/s instead: what they check is that the
work loses nothing, and starting four client processes on the same 2 cores stalls the node
for longer than the 0.5 s the queue absorbs at 2000/s (seen on a quiet machine, old code and
new alike); at 500/s the queue absorbs 2 s. The sustainable rate itself is the burst test's.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import time
from typing import Any, Iterator

from fault_utils import counter_changes, DiagnosticsWatcher, drive, expected_stamps
from fault_utils import NODE, NodeServices, ResponseCounter, StreamProcess, stream_arguments
from fault_utils import SUSTAINABLE_RATE_HZ
from geometry_msgs.msg import WrenchStamped
from mount_analysis.analysis import analyse
from mount_analysis.documents import modes_document, tra_document
from mount_analysis.logs.format import MODEL_RECORD
from mount_analysis.logs.reader import read_log
from mount_analysis.params import configuration_from_parameters, default_config_path
from mount_analysis.params import load_parameters_file
import numpy as np
import pytest
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rostest_utils import domain_id, ros_environment, start_node, TestClient
from rostest_utils import wait_for_service_process
from sensor_msgs.msg import JointState

pytestmark = pytest.mark.ros

SECOND = 1_000_000_000
BURST = 100_000
FAULT_RATE_HZ = 500.0  # the stream rate of the tests that add other work (see above)
TORQUE_TOPIC = '/torque'
RESPONSE_TOPIC = f'{NODE}/response'
KEEP_ALL = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)


def json_copy(document: Any) -> Any:
    """Return a document as it comes back from JSON (tuples become lists, and so on)."""
    return json.loads(json.dumps(document))


def expected_documents(flat: dict[str, Any]) -> tuple[Any, Any]:
    """Return the modes and TRA documents of a flat parameter set, computed in-process."""
    analysis = analyse(configuration_from_parameters(flat))
    return json_copy(modes_document(analysis)), json_copy(tra_document(analysis))


class Rig:
    """The module's node process and the test side connected to it."""

    def __init__(self, domain: int, process: Any, client: TestClient) -> None:
        self.domain = domain
        self.process = process
        self.client = client
        self.services = NodeServices(client)
        self.counter = ResponseCounter(client.node)
        self.diagnostics = DiagnosticsWatcher(client.node)
        assert client.spin_until(self.counter.connected, 15.0)
        self.next_start_ns = 1000 * SECOND

    def start_ns(self, span_s: float) -> int:
        """Return a first stamp later than every stamp used so far, leaving ``span_s``."""
        start = self.next_start_ns
        self.next_start_ns += int(math.ceil(span_s) + 10) * SECOND
        return start

    def fresh(self) -> dict[str, int]:
        """Reset the simulation, forget the responses; return the counters before."""
        self.services.reset()
        self.client.spin_for(0.1)
        self.counter.clear()
        return self.diagnostics.counters(self.client)

    def counted(self, before: dict[str, int], simulated: int) -> dict[str, int]:
        """Wait until the diagnostics count ``simulated`` more; return the counter changes."""
        def reached(values: dict[str, str]) -> bool:
            return int(values['messages_simulated']) - before['messages_simulated'] >= simulated

        self.diagnostics.wait_for(self.client, reached, 10.0)
        return counter_changes(before, self.diagnostics.counters(self.client))

    def assert_alive(self) -> None:
        """Assert that the node runs and answers."""
        assert self.process.returncode is None, self.process.stderr()
        assert self.services.trigger('get_modes').success


@pytest.fixture(scope='module')
def rig() -> Iterator[Rig]:
    """Start the node on the default engine once for the module."""
    domain = domain_id(offset=13)
    process = start_node(domain)
    client = TestClient(domain, name='fault_tester')
    try:
        wait_for_service_process(client, f'{NODE}/get_modes', process)
        yield Rig(domain, process, client)
        assert process.stop(signal.SIGINT) == 0, process.stderr()
        assert 'Traceback' not in process.stderr()
    finally:
        client.close()
        process.close()


def test_burst_of_100k_messages_at_the_sustainable_rate_loses_none(rig):
    """100,000 reliable torque messages at 2000/s: every one simulated and answered, in order."""
    before = rig.fresh()
    start = rig.start_ns(BURST / 1000)
    stream = StreamProcess(rig.domain, stream_arguments(count=BURST, start_ns=start))
    try:
        summary = drive(rig.client, stream, rig.counter, timeout=30.0)
    finally:
        stream.close()
    assert summary['sent'] == BURST and summary['acked']
    assert summary['rate_hz'] == pytest.approx(SUSTAINABLE_RATE_HZ, rel=0.02)
    assert rig.counter.count == BURST, f'{BURST - rig.counter.count} of {BURST} lost'
    assert rig.counter.stamps == expected_stamps(BURST, start)
    changes = rig.counted(before, BURST)
    assert changes['messages_simulated'] == BURST
    assert changes['messages_dropped'] == 0
    rig.assert_alive()


def bad_stream(rng: np.random.Generator, count: int, start_ns: int) -> tuple[list, list, dict]:
    """
    Return torque messages with faults mixed into a valid stream.

    Returns the messages (stamp, frame, wrench) in sending order, the valid ones alone and
    the expected drop count per reason. About one message in five is bad: NaN or +-inf in a
    random component, a wrong frame, a stamp going backwards, a repeated stamp or a zero
    stamp; a tenth of the valid ones have no frame_id (allowed).
    """
    messages, valid = [], []
    reasons = dict.fromkeys(('wrong_frame', 'non_finite', 'zero_stamp', 'not_later'), 0)
    faults = ('nan', 'inf', '-inf', 'frame', 'backwards', 'repeated', 'zero')
    stamp = start_ns
    for k in range(count):
        stamp += int(rng.choice([1_000_000, 500_000, 2_000_000, 1_234_567]))
        wrench = [float(v) for v in rng.normal(scale=[40, 40, 40, 30, 10, 10])]
        frame = '' if rng.random() < 0.1 else 'powertrain'
        message = (stamp, frame, wrench)
        messages.append(message)
        valid.append(message)
        while k > 0 and rng.random() < 0.2:
            fault = faults[int(rng.integers(len(faults)))]
            bad = [stamp + 1, 'powertrain', list(wrench)]
            if fault in ('nan', 'inf', '-inf'):
                bad[2][int(rng.integers(6))] = float(fault)
                reasons['non_finite'] += 1
            elif fault == 'frame':
                bad[1] = str(rng.choice(['chassis', 'Powertrain', 'powertrain ', '/powertrain']))
                reasons['wrong_frame'] += 1
            elif fault == 'zero':
                bad[0] = 0
                reasons['zero_stamp'] += 1
            else:
                bad[0] = stamp if fault == 'repeated' else stamp - int(rng.integers(1, 10**7))
                reasons['not_later'] += 1
            messages.append(tuple(bad))
    return messages, valid, reasons


class Publisher:
    """A paced torque publisher in the test process, recording the full responses."""

    def __init__(self, rig: Rig) -> None:
        self.rig = rig
        node = rig.client.node
        self.publisher = node.create_publisher(
            WrenchStamped, TORQUE_TOPIC, QoSProfile(depth=1000,
                                                    reliability=ReliabilityPolicy.RELIABLE))
        self.responses: list[JointState] = []
        self.subscription = node.create_subscription(JointState, RESPONSE_TOPIC,
                                                     self.responses.append, KEEP_ALL)
        assert rig.client.spin_until(lambda: self.publisher.get_subscription_count() > 0
                                     and self.subscription.get_publisher_count() > 0, 15.0)
        rig.client.spin_for(0.3)

    def send(self, messages: list[tuple[int, str, list[float]]], batch: int = 50) -> None:
        """Publish ``messages`` in batches of ``batch`` every 25 ms (2000/s)."""
        message = WrenchStamped()
        for index, (stamp, frame, wrench) in enumerate(messages):
            message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp, SECOND)
            message.header.frame_id = frame
            force, torque = message.wrench.force, message.wrench.torque
            force.x, force.y, force.z, torque.x, torque.y, torque.z = wrench
            self.publisher.publish(message)
            if index % batch == batch - 1:
                self.rig.client.spin_for(0.025)

    def wait(self, count: int) -> None:
        """Spin until ``count`` full responses arrived (and a little longer)."""
        self.rig.client.spin_until(lambda: len(self.responses) >= count, 15.0)
        self.rig.client.spin_for(0.2)

    def close(self) -> None:
        """Destroy the publisher and the subscription."""
        self.rig.client.node.destroy_publisher(self.publisher)
        self.rig.client.node.destroy_subscription(self.subscription)


def stamp_of(message: Any) -> int:
    """Return a message's header stamp in ns."""
    return message.header.stamp.sec * SECOND + message.header.stamp.nanosec


def test_bad_messages_are_dropped_per_reason_and_leave_the_valid_stream_untouched(rig):
    """NaN, inf, wrong frames, backwards, repeated and zero stamps: dropped, counted, harmless."""
    rng = np.random.default_rng(7)
    messages, valid, reasons = bad_stream(rng, 1500, rig.start_ns(10))
    assert all(reasons.values()) and len(messages) > len(valid) + 200
    publisher = Publisher(rig)
    try:
        before = rig.fresh()
        publisher.send(messages)
        publisher.wait(len(valid))
        with_faults = list(publisher.responses)
        changes = rig.counted(before, len(valid))
        assert [stamp_of(r) for r in with_faults] == [m[0] for m in valid]
        assert changes['messages_simulated'] == len(valid)
        for reason, count in reasons.items():
            assert changes[f'messages_dropped_{reason}'] == count, reason
        assert changes['messages_dropped'] == len(messages) - len(valid)
        # The same valid messages alone, from rest again, give the very same responses.
        publisher.responses.clear()
        rig.fresh()
        publisher.send(valid)
        publisher.wait(len(valid))
        clean = publisher.responses
        assert len(clean) == len(valid)
        for faulty, reference in zip(with_faults, clean):
            assert list(faulty.position) == list(reference.position)
            assert list(faulty.velocity) == list(reference.velocity)
            assert list(faulty.effort) == list(reference.effort)
    finally:
        publisher.close()
    rig.assert_alive()


SERVICE_CALLS = Path(__file__).resolve().parent / 'service_calls.py'


class ServiceCaller:
    """
    A client process (``test/service_calls.py``) calling get_modes and get_tra_status.

    A call not answered within 3 s is sent again (up to twice; the services are idempotent).
    """

    def __init__(self, domain: int, calls: int, directory: Path, index: int) -> None:
        self.output = directory / f'calls_{index}.json'
        with open(self.output, 'w') as stdout:
            self.process = subprocess.Popen(
                [sys.executable, str(SERVICE_CALLS), '--calls', str(calls), '--timeout', '3',
                 '--retries', '2'],
                env=ros_environment(domain), stdout=stdout, stderr=subprocess.STDOUT,
                start_new_session=True)

    @property
    def done(self) -> bool:
        """Whether the process has ended."""
        return self.process.poll() is not None

    def result(self) -> dict[str, Any]:
        """Wait for the end and return its JSON summary."""
        self.process.wait(timeout=30.0)
        lines = [line for line in self.output.read_text().splitlines() if line.startswith('{')]
        assert lines, self.output.read_text()
        return json.loads(lines[-1])

    def close(self) -> None:
        """Kill the process if it still runs."""
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()


def test_concurrent_service_calls_while_streaming(rig, tmp_path):
    """4 client processes x 20 x (get_modes, get_tra_status) during a stream: all answer."""
    modes, tra = expected_documents(load_parameters_file(default_config_path()))
    before = rig.fresh()
    start = rig.start_ns(60)
    stream = StreamProcess(rig.domain, stream_arguments(count=15_000, rate=FAULT_RATE_HZ,
                                                        start_ns=start))
    callers: list[ServiceCaller] = []

    def calls_done() -> bool:
        if not callers:
            callers.extend(ServiceCaller(rig.domain, 20, tmp_path, index) for index in range(4))
        return all(caller.done for caller in callers)

    try:
        summary = drive(rig.client, stream, rig.counter, during=calls_done, timeout=30.0)
        results = [caller.result() for caller in callers]
    finally:
        stream.close()
        for caller in callers:
            caller.close()
    for result in results:
        assert result['error'] == ''
        assert len(result['answers']) == 40
        for name, success, message, _, _ in result['answers']:
            assert success, message
            assert json.loads(message) == (modes if name == 'get_modes' else tra)
    # Fast DDS now and then loses a service answer between processes (about 1 call in 1600
    # here; ros2/rmw#372): the clients send a call again after 3 s without an answer.
    resent = sum(answer[4] for result in results for answer in result['answers'])
    assert resent <= 4, f'{resent} of 160 calls were sent again'
    sent = summary['sent']
    assert sent > 0 and summary['acked']
    assert rig.counter.stamps == expected_stamps(sent, start)
    changes = rig.counted(before, sent)
    assert changes['messages_simulated'] == sent and changes['messages_dropped'] == 0
    rig.assert_alive()


def parameter_steps(flat: dict[str, Any]) -> list[tuple[dict[str, Any], str | None]]:
    """Return (change, blamed parameter or None for a valid change) in the order to apply."""
    mass = flat['body.mass']
    m1 = flat['mounts.m1.stiffness']
    return [
        ({'body.mass': 1.2 * mass}, None),
        ({'body.mass': -5.0}, 'body.mass'),
        ({'mounts.m1.stiffness': [0.8 * k for k in m1]}, None),
        ({'mounts.m2.damping': [-1.0, 0.0, 0.0]}, 'mounts.m2.damping'),
        ({'excitation.torque_axis': [0.0, 0.0, 0.0]}, 'excitation.torque_axis'),
        ({'tra.tolerance': 0.2}, None),
        ({'mounts.m1.position': [0.0, math.nan, 0.0]}, 'mounts.m1.position'),
        ({'body.inertia': [1.0, 1.0, 5.0, 0.0, 0.0, 0.0]}, 'body.inertia'),
        ({'damping.model': 'rayleigh'}, None),
        ({'damping.rayleigh': [0.5, 2e-4]}, None),
        ({'mount_names': ['m1', 'm1', 'm2']}, 'mount_names'),
        ({'mounts.9th.position': [0.0, 0.0, 0.0]}, 'mounts.9th.position'),
        ({'torque_qos': 'best_effort'}, 'torque_qos'),
        ({'tra.tolerance': 2.0}, 'tra.tolerance'),
        ({'damping.model': 'viscous'}, 'damping.model'),
        ({'body.mass': mass}, None),
    ]


def test_parameter_changes_while_streaming(rig):
    """Valid changes take effect, invalid ones are refused with a reason; no message lost."""
    original = load_parameters_file(default_config_path())
    expected = dict(original)
    steps = parameter_steps(original)
    outcomes: list[str] = []

    def apply_next() -> bool:
        if not steps:
            return True
        change, blamed = steps.pop(0)
        results = rig.services.set_each(change)
        assert len(results) == 1
        name, value = next(iter(change.items()))
        if blamed is None:
            assert results[0].successful, results[0].reason
            expected.update(change)
            modes, tra = expected_documents(expected)
            assert rig.services.get([name]) == [value]
            assert rig.services.document('get_modes') == modes
            assert rig.services.document('get_tra_status') == tra
            outcomes.append(f'{name}: accepted')
        else:
            before = rig.services.document('get_tra_status')
            assert not results[0].successful
            assert blamed in results[0].reason, results[0].reason
            assert rig.services.document('get_tra_status') == before
            outcomes.append(f'{name}: {results[0].reason}')
        return not steps

    before = rig.fresh()
    start = rig.start_ns(60)
    stream = StreamProcess(rig.domain, stream_arguments(count=15_000, rate=FAULT_RATE_HZ,
                                                        start_ns=start))
    try:
        summary = drive(rig.client, stream, rig.counter, during=apply_next, timeout=30.0)
    finally:
        stream.close()
        restored = rig.services.set_atomically(original)
    assert restored.successful, restored.reason
    assert len(outcomes) == len(parameter_steps(original)), outcomes
    sent = summary['sent']
    assert rig.counter.stamps == expected_stamps(sent, start)
    changes = rig.counted(before, sent)
    assert changes['messages_simulated'] == sent and changes['messages_dropped'] == 0
    assert rig.services.document('get_modes') == expected_documents(original)[0]
    rig.assert_alive()


# -- signals and recording targets (own node processes) ------------------------------------


class RecordingRun:
    """A node recording to ``record_path``, a test client and a response counter."""

    def __init__(self, offset: int, record_path: str | Path,
                 record_directory: str | Path | None = None) -> None:
        self.domain = domain_id(offset=offset)
        directory = record_directory or Path(record_path).parent
        self.process = start_node(self.domain, extra=['-p', f'record.path:={record_path}',
                                                      '-p', f'record.directory:={directory}'])
        self.client = TestClient(self.domain, name=f'recording_tester{offset}')
        self.stream: StreamProcess | None = None

    def connect(self) -> None:
        """Wait for the node and connect the services, the counter and the diagnostics."""
        wait_for_service_process(self.client, f'{NODE}/get_modes', self.process)
        self.services = NodeServices(self.client)
        self.counter = ResponseCounter(self.client.node)
        self.diagnostics = DiagnosticsWatcher(self.client.node)
        assert self.client.spin_until(self.counter.connected, 15.0)

    def start_stream(self, count: int, rate: float, start_ns: int) -> None:
        """Start a torque stream (waiting as long as the others for the node to match)."""
        self.stream = StreamProcess(self.domain, stream_arguments(
            count=count, rate=rate, start_ns=start_ns))

    def close(self) -> None:
        """End the stream, the client and the node process."""
        if self.stream is not None:
            self.stream.close()
        self.client.close()
        self.process.close()


def contiguous(stamps: list[int], start_ns: int, step_ns: int = 1_000_000) -> bool:
    """Whether ``stamps`` are the first len(stamps) stamps of the stream."""
    return stamps == expected_stamps(len(stamps), start_ns, step_ns)


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM, signal.SIGKILL])
def test_signal_while_recording(tmp_path, signum):
    """SIGINT/SIGTERM: exit 0 and a complete log; SIGKILL: a truncated log readable to ~1.5 s."""
    path = tmp_path / 'run.mcap'
    start = 500 * SECOND
    run = RecordingRun(17 + int(signum), path)
    try:
        run.connect()
        run.start_stream(30_000, 1000.0, start)
        assert run.client.spin_until(lambda: run.counter.count >= 2500, 30.0)
        killed_ns = time.time_ns()
        run.process.process.send_signal(signum)
        code = run.process.wait(timeout=20.0)
        run.client.spin_for(0.2)
        run.stream.stop()
        received = list(run.counter.stamps)
        stderr = run.process.stderr()
    finally:
        run.close()
    log = read_log(path)
    torque = [m.publish_time_ns for m in log.messages[TORQUE_TOPIC]]
    responses = [m.publish_time_ns for m in log.messages[RESPONSE_TOPIC]]
    assert contiguous(torque, start) and len(torque) >= 2000
    assert log.metadata_records(MODEL_RECORD)
    if signum == signal.SIGKILL:
        assert code == -signal.SIGKILL
        assert log.truncated
        assert all('truncated' in problem for problem in log.problems), log.problems
        last = log.messages[TORQUE_TOPIC][-1]
        assert last.log_time_ns >= killed_ns - 1.5 * SECOND, \
            f'the log ends {(killed_ns - last.log_time_ns) * 1e-9:.2f} s before the kill'
        assert stamp_of(last.decode()) == torque[-1]
        assert responses == torque[:len(responses)]
        assert len(responses) >= len(torque) - 1
    else:
        assert code == 0, stderr
        assert 'Traceback' not in stderr
        assert not log.truncated and log.problems == []
        assert len(torque) >= len(received)
        assert responses in (torque, torque[:-1])
        assert received == responses[:len(received)]
        for name in ('m1', 'm2', 'm3', 'm4'):
            forces = [m.publish_time_ns for m in log.messages[f'{NODE}/mounts/{name}/force']]
            assert forces == responses


@contextlib.contextmanager
def recording_target(kind: str, directory: Path) -> Iterator[tuple[str, str]]:
    """
    Yield (record.path, expected error text, record.directory) for an unwritable target.

    ``not_a_directory``: a file under a regular file (ENOTDIR; a read-only directory does not
    stop root). ``tmpfs_full``: a 512 KiB tmpfs, a few compressed chunks, that fills while
    recording (needs mount privileges; skipped without). ``fifo``: a FIFO under the file's
    name, which the node refuses without opening it (it only ever creates new regular files;
    opening a FIFO for writing would block until a reader comes).
    """
    if kind == 'not_a_directory':
        plain = directory / 'plain_file'
        plain.write_text('not a directory\n')
        yield str(plain / 'run.mcap'), 'Not a directory', directory
    elif kind == 'fifo':
        os.mkfifo(directory / 'run.mcap')
        yield str(directory / 'run.mcap'), 'not a regular file', directory
    else:
        mount_point = directory / 'small'
        mount_point.mkdir()
        mounted = subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=512k', 'tmpfs',
                                  str(mount_point)], capture_output=True, text=True)
        if mounted.returncode != 0:
            pytest.skip(f'cannot mount a small tmpfs: {mounted.stderr.strip()}')
        try:
            yield str(mount_point / 'run.mcap'), 'No space left on device', mount_point
        finally:
            subprocess.run(['umount', '-l', str(mount_point)], capture_output=True)


@pytest.mark.parametrize('kind', ['not_a_directory', 'tmpfs_full', 'fifo'])
def test_unwritable_or_full_recording_target(tmp_path, kind):
    """The node reports the recording error, keeps simulating and loses nothing."""
    start = 700 * SECOND
    count = 4000  # enough bytes to fill the small tmpfs
    with recording_target(kind, tmp_path) as (path, error_text, record_directory):
        run = RecordingRun(23 + ['not_a_directory', 'tmpfs_full', 'fifo'].index(kind),
                           path, record_directory)
        try:
            run.connect()
            before = run.diagnostics.counters(run.client)
            run.start_stream(count, FAULT_RATE_HZ, start)
            summary = drive(run.client, run.stream, run.counter, timeout=30.0)
            assert summary['sent'] == count
            assert run.counter.stamps == expected_stamps(count, start)
            values = run.diagnostics.wait_for(
                run.client, lambda v: int(v['messages_simulated']) >= count)
            assert int(values['messages_simulated']) - before['messages_simulated'] == count
            assert values['recording'] == 'failed'
            assert error_text in values['recording_error']
            again = run.services.record(True)
            if kind == 'tmpfs_full':
                # Cutting the failed file back freed some room: a new file may start.
                assert again.success or error_text in again.message, again.message
                run.services.record(False)
            else:
                assert not again.success and error_text in again.message, again.message
            assert run.process.returncode is None
            assert run.services.trigger('get_tra_status').success
            code = run.process.stop(signal.SIGINT)
            stderr = run.process.stderr()
        finally:
            run.close()
        assert code == 0 and 'Traceback' not in stderr
        assert 'ERROR' in stderr and error_text in stderr
        if kind == 'tmpfs_full':
            log = read_log(path)
            torque = [m.publish_time_ns for m in log.messages[TORQUE_TOPIC]]
            assert log.truncated and torque and contiguous(torque, start)
            assert all('truncated' in problem for problem in log.problems), log.problems
            assert log.metadata_records(MODEL_RECORD)
            assert stamp_of(log.messages[TORQUE_TOPIC][-1].decode()) == torque[-1]
