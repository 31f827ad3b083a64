"""
Hostile inputs on the ROS graph, with the node as its own process.

The node must not crash, hang, lose the stream or write where it should not.

Each test reproduces one way a user of the graph could break the node: a stamp that cannot be
recorded, a ``record.path`` that leads out of ``record.directory`` (or to a FIFO, or to a file
another node records to), a rogue future stamp, a long ``~/decouple`` under a 2 kHz stream,
transport losses, a burst of service requests and a stop request under a huge parameter
change.
"""

from __future__ import annotations

from pathlib import Path
import signal
import time

from fault_utils import drive, NODE, ResponseCounter, StreamProcess
from fault_utils import stream_arguments, SUSTAINABLE_RATE_HZ
from hostile_utils import decouple_variables, HostileRig, isolated_context
from hostile_utils import recording_arguments
from mount_analysis.cli import replay
from mount_analysis.logs.format import MODEL_RECORD
from mount_analysis.logs.reader import read_log
import pytest
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_srvs.srv import Trigger

pytestmark = pytest.mark.ros

SECOND = 1_000_000_000
MILLISECOND = 1_000_000
TORQUE_TOPIC = '/torque'


def _files(directory: Path) -> list[Path]:
    return sorted(path for path in directory.rglob('*.mcap') if not path.is_symlink())


def test_negative_and_unnormalised_stamps_are_dropped_while_recording(tmp_path):
    """A stamp with sec = -1 killed a recording node; nanosec >= 1e9 was accepted."""
    rig = HostileRig(60, recording_arguments(tmp_path, 'run.mcap'))
    try:
        good = [SECOND + k * MILLISECOND for k in range(20)]
        rig.send_ns(good[:10])
        rig.send(-1, 0)
        rig.send(0, 1_500_000_000)
        rig.send(1, 2_000_000_000)
        rig.send_ns(good[10:])
        assert rig.wait_responses(20)
        values = rig.diagnostic_values(lambda v: int(v['messages_dropped']) >= 3)
        assert rig.process.returncode is None, rig.process.stderr()
        code = rig.stop()
        stderr = rig.process.stderr()
    finally:
        rig.close()
    assert rig.stamps == good
    assert values['messages_dropped_negative_stamp'] == '1'
    assert values['messages_dropped_invalid_nanosec'] == '2'
    assert values['messages_simulated'] == '20'
    assert code == 0 and 'Traceback' not in stderr, stderr
    log = read_log(tmp_path / 'run.mcap')
    assert not log.truncated and log.problems == []
    assert [m.publish_time_ns for m in log.messages[TORQUE_TOPIC]] == good


def test_record_path_cannot_leave_record_directory(tmp_path):
    """record.path with '..', an absolute path or a link outside never touches the victim."""
    root = tmp_path / 'rec'
    root.mkdir()
    victim = tmp_path / 'victim.txt'
    victim.write_text('precious\n')
    (root / 'link.mcap').symlink_to(victim)
    rig = HostileRig(61, recording_arguments(root, f'{root}/../victim.txt'))
    try:
        assert rig.diagnostic_values()['recording'] == 'failed'
        for path in ('../victim.txt', str(victim), 'a/../../victim.txt'):
            result = rig.services.set_atomically({'record.path': path})
            assert not result.successful and 'record.path' in result.reason, path
        assert rig.services.get(['record.path']) == [f'{root}/../victim.txt']
        assert not rig.services.record(True).success
        assert rig.services.set_atomically({'record.path': 'link.mcap'}).successful
        answer = rig.services.record(True)
        assert not answer.success and 'symbolic link' in answer.message, answer.message
        assert rig.services.set_atomically({'record.path': 'runs/'}).successful
        answer = rig.services.record(True)
        assert answer.success, answer.message
        assert rig.services.record(False).success
        code = rig.stop()
    finally:
        rig.close()
    assert code == 0
    assert victim.read_text() == 'precious\n'
    assert (root / 'link.mcap').is_symlink()
    files = _files(root)
    assert len(files) == 1 and files[0].parent == root / 'runs'
    assert files[0].name.startswith('mount_analysis_')


def test_two_nodes_recording_to_one_path_get_two_files(tmp_path):
    """Two writers used to share (and corrupt) one file."""
    rigs = []
    try:
        for offset in (62, 63):
            rigs.append(HostileRig(offset, recording_arguments(tmp_path, 'shared')))
        for rig in rigs:
            rig.send_ns([SECOND + k * MILLISECOND for k in range(50)])
        for rig in rigs:
            assert rig.wait_responses(50)
        codes = [rig.stop() for rig in rigs]
    finally:
        for rig in rigs:
            rig.close()
    assert codes == [0, 0]
    files = _files(tmp_path)
    assert [f.name for f in files] == ['shared.mcap', 'shared_2.mcap']
    for path in files:
        log = read_log(path)
        assert not log.truncated and log.problems == [], log.problems
        assert len(log.messages[TORQUE_TOPIC]) == 50
        assert len(log.metadata_records(MODEL_RECORD)) == 1


def test_a_rogue_future_stamp_costs_one_reset_not_the_stream(tmp_path, capsys):
    """One message stamped 2038 used to make every later message not_later until ~/reset."""
    rig = HostileRig(64, recording_arguments(tmp_path, 'jump.mcap'))
    try:
        first = [SECOND + k * MILLISECOND for k in range(100)]
        rogue = 2_147_000_000 * SECOND
        later = [first[-1] + (k + 1) * MILLISECOND for k in range(100)]
        rig.send_ns(first)
        rig.send_ns([rogue])
        rig.send_ns(later)
        assert rig.wait_responses(201)
        rig.send_ns([later[-1] - 500 * MILLISECOND])
        values = rig.diagnostic_values(lambda v: int(v['messages_dropped']) >= 1)
        stderr = rig.process.stderr()
        rig.stop()
    finally:
        rig.close()
    assert rig.stamps == first + [rogue] + later
    assert values['time_jump_resets'] == '1' and values['messages_simulated'] == '201'
    assert values['messages_dropped_not_later'] == '1'
    assert 'simulation reset' in stderr and 'jump back in time by' in stderr
    # The log re-simulates with the same reset (the threshold is in its parameters).
    assert replay.main([str(tmp_path / 'jump.mcap'), '--check']) == 0, capsys.readouterr()


def test_decouple_under_a_2khz_stream_loses_no_message():
    """A decouple that takes seconds used to block the executor: thousands of messages lost."""
    variables = '[' + ','.join(f'"{v}"' for v in decouple_variables()) + ']'
    rig = HostileRig(65, ['-p', f'decouple.variables:={variables}'])
    start, count = 300 * SECOND, 8000
    stream = None
    try:
        counter = ResponseCounter(rig.client.node)
        assert rig.client.spin_until(counter.connected, 15.0)
        stream = StreamProcess(rig.domain, stream_arguments(
            count=count, rate=SUSTAINABLE_RATE_HZ, start_ns=start, wait_s=20.0))
        assert rig.client.spin_until(lambda: counter.count >= 200, 20.0)
        client = rig.client.node.create_client(Trigger, f'{NODE}/decouple')
        asked = time.monotonic()
        answer = client.call_async(Trigger.Request())
        during = counter.count
        assert rig.client.spin_until(answer.done, 120.0)
        decouple_s = time.monotonic() - asked
        simulated_during = counter.count - during
        summary = drive(rig.client, stream, counter, timeout=60.0)
        values = rig.diagnostic_values(lambda v: int(v['messages_simulated']) >= count)
    finally:
        if stream is not None:
            stream.close()
        rig.close()
    assert answer.result().message.startswith('{'), answer.result().message
    assert summary['sent'] == count
    # Every message was simulated, none dropped or lost in transport (the node's counters;
    # the test process, which competes for the same cores, may itself fall behind).
    assert values['messages_simulated'] == str(count), values
    assert values['messages_dropped'] == '0' and values['lost_in_transport'] == '0', values
    assert counter.stamps == sorted(set(counter.stamps))
    # The stream went on while the decouple ran (about 2 messages per ms of it).
    assert simulated_during >= min(count - during, 1000 * decouple_s) * 0.5, \
        (simulated_during, decouple_s)


def test_transport_losses_are_counted_from_sequence_numbers():
    """A keep-last overflow in DDS appeared in no counter; with stream.depth 1 it must."""
    rig = HostileRig(66, ['-p', 'stream.depth:=1'])
    count, start = 3000, 5 * SECOND
    stream = None
    try:
        stream = StreamProcess(rig.domain, stream_arguments(count=count, rate=0.0,
                                                            start_ns=start))
        stream.summary(timeout=60.0)
        rig.client.spin_for(1.0)
        simulated = len(rig.stamps)
        values = rig.diagnostic_values(lambda v: int(v['messages_simulated']) >= simulated,
                                       timeout=20.0)
    finally:
        if stream is not None:
            stream.close()
        rig.close()
    # Message k (from 0) carries stamp start + k ms and publication sequence number k + 1:
    # between the first and the last one simulated, every other one was lost on the way.
    first, last = ((rig.stamps[i] - start) // MILLISECOND for i in (0, -1))
    assert int(values['messages_simulated']) == simulated < count
    assert int(values['lost_in_transport']) == last - first + 1 - simulated > 0, values
    assert values['messages_dropped'] == '0'


def test_a_burst_of_service_requests_is_answered_in_full():
    """The default service queue of 10 lost the rest of a burst from one client."""
    rig = HostileRig(67)
    burst = 60
    try:
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=burst,
                         reliability=ReliabilityPolicy.RELIABLE)
        client = rig.client.node.create_client(Trigger, f'{NODE}/get_tra_status',
                                               qos_profile=qos)
        assert client.wait_for_service(timeout_sec=10.0)
        futures = [client.call_async(Trigger.Request()) for _ in range(burst)]
        rig.client.spin_until(lambda: all(f.done() for f in futures), 20.0)
        answered = sum(f.done() and f.result().success for f in futures)
        rig.stop()
    finally:
        rig.close()
    assert answered == burst


def test_sigint_stops_the_node_under_a_huge_parameter_change():
    """SIGINT during a change of many mounts used to wait for the whole change (> 5 s)."""
    # 6000 mounts took the node over 10 s to validate and apply (10,000: 17 s).
    rig = HostileRig(68)
    try:
        names = [f'n{k}' for k in range(6000)]
        values = {'mount_names': ['m1', 'm2', 'm3', 'm4'] + names}
        for name in names:
            values[f'mounts.{name}.position'] = [0.1, 0.0, 0.0]
            values[f'mounts.{name}.stiffness'] = [1000.0, 1000.0, 1000.0]
        from fault_utils import messages
        from rcl_interfaces.srv import SetParametersAtomically
        client = rig.client.node.create_client(SetParametersAtomically,
                                               f'{NODE}/set_parameters_atomically')
        assert client.wait_for_service(timeout_sec=10.0)
        client.call_async(SetParametersAtomically.Request(parameters=messages(values)))
        rig.client.spin_for(3.0)
        assert rig.process.returncode is None
        rig.process.process.send_signal(signal.SIGINT)
        code = rig.process.wait(timeout=30.0)
    finally:
        rig.close()
    assert code == 0, 'a callback outlived the stop grace (exit 3) or the node failed'


def test_take_queued_matches_this_rclpy():
    """The one use of rclpy's internal take_message: fails when rclpy changes it."""
    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from mount_analysis.ros.transport import take_queued

    context = isolated_context(82)
    try:
        node = rclpy.create_node('take_probe', context=context)
        qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
        subscription = node.create_subscription(WrenchStamped, 'take_probe', lambda m, i: None,
                                                qos)
        publisher = node.create_publisher(WrenchStamped, 'take_probe', qos)
        assert take_queued(subscription) is None
        for k in range(3):
            message = WrenchStamped()
            message.header.stamp.sec = k + 1
            publisher.publish(message)
        taken = []
        deadline = time.monotonic() + 5.0
        while len(taken) < 3 and time.monotonic() < deadline:
            item = take_queued(subscription)
            if item is None:
                time.sleep(0.01)
            else:
                taken.append(item)
        assert [m.header.stamp.sec for m, _ in taken] == [1, 2, 3]
        assert [i['publication_sequence_number'] for _, i in taken] == [1, 2, 3]
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
