"""
The node's ``/diagnostics`` statuses per concern, with the node as its own process.

The node used to publish one status whose level was the TRA verdict only: with
``record.path:=/etc/x`` it was OK while ``recording: failed``, 139 of 5,000 messages lost in
transport left it unchanged, and the built-in V6 was WARN for ever. Each concern now has its
own status: the TRA decoupling, the torque stream, the recording and the decouple worker. The
node also ignored the mounts' amplitude models: at ``simulation.operating_amplitude_m`` it
simulates the model linearised there and its ``operating amplitude`` status says when the
simulated compression amplitudes leave the band where that holds.
"""

from __future__ import annotations

import math
from pathlib import Path
import time
from typing import Any, Callable

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from fault_utils import NODE, StreamProcess, stream_arguments
from hostile_utils import decouple_variables, HostileRig, recording_arguments
from mount_analysis.mount_dynamics import compression_axes, dynamic_frequency_response
from mount_analysis.operating_point import linearisation_band, operating_system
from mount_analysis.params import configuration_from_parameters, load_configuration
from mount_analysis.params import parameters_from_configuration
import numpy as np
import pytest
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_srvs.srv import Trigger

pytestmark = pytest.mark.ros

SECOND = 1_000_000_000
KEEP_ALL = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
HYDRAULIC_DYNAMIC = Path(__file__).resolve().parents[1] / 'config' / \
    'focalized_hydraulic_dynamic.yaml'
CONCERNS = ('TRA decoupling', 'torque stream', 'recording', 'decouple worker',
            'operating amplitude')


class Statuses:
    """Every ``/diagnostics`` array of the node, in arrival order: (stamp ns, statuses)."""

    def __init__(self, rig: HostileRig) -> None:
        self.rig = rig
        self.arrays: list[tuple[int, dict[str, DiagnosticStatus]]] = []
        rig.client.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_array,
                                            KEEP_ALL)

    def _on_array(self, array: DiagnosticArray) -> None:
        stamp = array.header.stamp.sec * SECOND + array.header.stamp.nanosec
        statuses = {status.name: status for status in array.status
                    if status.name.startswith(f'{NODE}: ')}
        if statuses:
            self.arrays.append((stamp, statuses))

    def of(self, concern: str, since: int = 0) -> list[DiagnosticStatus]:
        """Return the statuses of ``concern`` received from index ``since`` on."""
        return [statuses[f'{NODE}: {concern}'] for _, statuses in self.arrays[since:]]

    def first(self, concern: str, predicate: Callable[[DiagnosticStatus], bool],
              timeout: float = 20.0, stamped_after: int = 0) -> DiagnosticStatus | None:
        """Wait for the first status of ``concern`` stamped after ``stamped_after``."""
        def found() -> DiagnosticStatus | None:
            for stamp, statuses in self.arrays:
                status = statuses[f'{NODE}: {concern}']
                if stamp > stamped_after and predicate(status):
                    return status
            return None

        self.rig.client.spin_until(lambda: found() is not None, timeout)
        return found()

    def next_after(self, stamp_ns: int, timeout: float = 20.0) -> dict[str, DiagnosticStatus]:
        """Wait for the first array stamped after ``stamp_ns``; return its statuses."""
        def found() -> Any:
            return next((statuses for stamp, statuses in self.arrays if stamp > stamp_ns),
                        None)

        assert self.rig.client.spin_until(lambda: found() is not None, timeout), \
            'no /diagnostics'
        return found()


def values(status: DiagnosticStatus) -> dict[str, str]:
    """Return a status's key-values."""
    return {item.key: item.value for item in status.values}


def test_a_failed_recording_request_is_an_error_status(tmp_path):
    """record.path:=/etc/x was OK with recording: failed; now its status is ERROR at once."""
    root = tmp_path / 'rec'
    root.mkdir()
    (root / 'link.mcap').symlink_to(tmp_path / 'elsewhere.mcap')
    rig = HostileRig(80, recording_arguments(root, '/etc/x'))
    try:
        statuses = Statuses(rig)
        first = statuses.next_after(0)
        recording = first[f'{NODE}: recording']
        assert recording.level == DiagnosticStatus.ERROR, recording.message
        assert 'outside record.directory' in recording.message
        assert values(recording)['recording'] == 'failed'
        assert values(first[f'{NODE}: TRA decoupling'])['recording'] == 'failed'
        # A good request makes it OK; stopping it too (off).
        assert rig.services.set_atomically({'record.path': 'runs/'}).successful
        assert rig.services.record(True).success
        on = statuses.next_after(time.time_ns())[f'{NODE}: recording']
        assert on.level == DiagnosticStatus.OK and values(on)['recording'] == 'on', on.message
        assert rig.services.record(False).success
        off = statuses.next_after(time.time_ns())[f'{NODE}: recording']
        assert off.level == DiagnosticStatus.OK and off.message == 'not recording'
        # A request that fails (a link) is ERROR in the first status published after it.
        assert rig.services.set_atomically({'record.path': 'link.mcap'}).successful
        answer = rig.services.record(True)
        answered = time.time_ns()
        assert not answer.success
        failed = statuses.next_after(answered)[f'{NODE}: recording']
        assert failed.level == DiagnosticStatus.ERROR
        assert 'symbolic link' in failed.message and 'symbolic link' in \
            values(failed)['recording_error']
        code = rig.stop()
    finally:
        rig.close()
    assert code == 0


def test_transport_losses_warn_on_the_stream_status_for_their_window():
    """A burst overflowing stream.depth 1 loses messages: WARN with the counts, then OK."""
    rig = HostileRig(81, ['-p', 'stream.depth:=1'])
    stream = None
    try:
        statuses = Statuses(rig)
        statuses.next_after(0)
        stream = StreamProcess(rig.domain, stream_arguments(count=5000, rate=0.0,
                                                            start_ns=5 * SECOND))
        stream.summary(timeout=60.0)
        warned = statuses.first('torque stream', lambda s: s.level == DiagnosticStatus.WARN)
        assert warned is not None, [s.message for s in statuses.of('torque stream')]
        # After the burst a window without traffic is OK again.
        quiet = statuses.first('torque stream', lambda s: values(s)['window_messages'] == '0'
                               and int(values(s)['messages_simulated']) > 0)
        assert quiet is not None
        last = statuses.arrays[-1][1]
        code = rig.stop()
    finally:
        if stream is not None:
            stream.close()
        rig.close()
    assert code == 0
    found = values(warned)
    lost = int(found['window_lost_in_transport'])
    assert lost > 0 and f'{lost} lost in transport' in warned.message
    assert f'of {found["window_messages"]} torque messages not simulated' in warned.message
    assert quiet.level == DiagnosticStatus.OK, quiet.message
    # The windows partition the totals, which equal the TRA status's counters.
    stream_statuses = statuses.of('torque stream')
    tra = values(last[f'{NODE}: TRA decoupling'])
    totals = values(last[f'{NODE}: torque stream'])
    assert sum(int(values(s)['window_lost_in_transport']) for s in stream_statuses) == \
        int(totals['lost_in_transport']) == int(tra['lost_in_transport']) > 0
    assert sum(int(values(s)['window_simulated']) for s in stream_statuses) == \
        int(totals['messages_simulated']) == int(tra['messages_simulated'])
    assert int(tra['messages_simulated']) + int(tra['lost_in_transport']) <= 5000


def test_a_healthy_builtin_node_is_ok_but_for_the_tra():
    """The built-in V6 is not decoupled: WARN there; stream, recording and worker are OK."""
    rig = HostileRig(82, params_file=None)
    try:
        statuses = Statuses(rig)
        rig.send_ns([SECOND + k * 1_000_000 for k in range(50)])
        assert rig.wait_responses(50)
        streamed = statuses.first(
            'torque stream', lambda s: int(values(s)['messages_simulated']) >= 50)
        array = statuses.arrays[-1][1]
        code = rig.stop()
    finally:
        rig.close()
    assert code == 0
    assert list(array) == [f'{NODE}: {concern}' for concern in CONCERNS]
    assert {status.hardware_id for status in array.values()} == {'mount_analysis'}
    assert array[f'{NODE}: TRA decoupling'].level == DiagnosticStatus.WARN
    assert [array[f'{NODE}: {concern}'].level for concern in CONCERNS[1:]] == \
        [DiagnosticStatus.OK] * 4, [array[f'{NODE}: {c}'].message for c in CONCERNS]
    assert streamed is not None and streamed.level == DiagnosticStatus.OK, streamed.message
    assert values(array[f'{NODE}: decouple worker'])['worker'] == 'idle'


def test_the_decouple_worker_is_busy_then_idle_with_its_result():
    """The worker status is busy while ~/decouple runs and then says how it ended."""
    variables = '[' + ','.join(f'"{v}"' for v in decouple_variables()) + ']'
    rig = HostileRig(83, ['-p', f'decouple.variables:={variables}'])
    try:
        statuses = Statuses(rig)
        statuses.next_after(0)
        client = rig.client.node.create_client(Trigger, f'{NODE}/decouple')
        answer = client.call_async(Trigger.Request())
        rig.client.spin_until(lambda: answer.done() or any(
            values(s)['worker'] == 'busy' for s in statuses.of('decouple worker')), 120.0)
        busy = [s for s in statuses.of('decouple worker') if values(s)['worker'] == 'busy']
        assert rig.client.spin_until(answer.done, 120.0)
        after = statuses.next_after(time.time_ns())[f'{NODE}: decouple worker']
        code = rig.stop()
    finally:
        rig.close()
    assert code == 0
    assert busy, 'no busy status while ~/decouple ran'
    assert values(busy[0])['running_jobs'] == 'decouple_document'
    assert busy[0].level == DiagnosticStatus.OK
    found = values(after)
    assert found['worker'] == 'idle' and found['jobs_finished'] == '1'
    assert found['last_job'] == 'decouple_document' and found['last_job_ok'] == 'true'
    success = answer.result().success
    assert found['last_result'].startswith(f'success: {"true" if success else "false"}')
    assert after.level == DiagnosticStatus.OK, after.message


def sine_stamps(rig: HostileRig, first: int, count: int, amplitude_nm: float,
                frequency_hz: float) -> int:
    """Send ``count`` messages of a sine torque, 1 ms apart, from message ``first``."""
    for k in range(first, first + count):
        rig.send(1 + k // 1000, (k % 1000) * 1_000_000,
                 amplitude_nm * math.sin(2.0 * math.pi * frequency_hz * k * 1e-3))
    return first + count


def test_the_operating_amplitude_status_warns_outside_the_band_and_is_ok_inside():
    """At X_op = 5 mm, 1 N m leaves m1 and m2 far below their band (WARN); 5,000 N m is OK."""
    amplitude_m, frequency_hz = 0.005, 5.0
    values_in = parameters_from_configuration(load_configuration(HYDRAULIC_DYNAMIC))
    values_in['simulation.operating_amplitude_m'] = amplitude_m
    config = configuration_from_parameters(values_in)
    band = linearisation_band(config.system, amplitude_m, config.settings.band_omega())
    design = operating_system(config).design()
    per_nm = np.abs(compression_axes(design)[0] @ dynamic_frequency_response(
        design, np.array([2.0 * np.pi * frequency_hz]))[0, 0])
    # The steady amplitudes: 1 N m far below m1's band, 5,000 N m well inside it.
    assert per_nm[0] < band.low_m[0] / 100.0
    assert 2.0 * band.low_m[0] < 5000.0 * per_nm[0] < band.high_m[0] / 2.0
    rig = HostileRig(86, ['-p', f'simulation.operating_amplitude_m:={amplitude_m}'],
                     params_file=HYDRAULIC_DYNAMIC)
    try:
        statuses = Statuses(rig)
        idle = statuses.next_after(0)[f'{NODE}: operating amplitude']
        following = sine_stamps(rig, 0, 2000, 1.0, frequency_hz)
        warned = statuses.first('operating amplitude',
                                lambda s: s.level == DiagnosticStatus.WARN)
        sent = time.time_ns()
        sine_stamps(rig, following, 3000, 5000.0, frequency_hz)
        inside = statuses.first(
            'operating amplitude', lambda s: s.level == DiagnosticStatus.OK
            and values(s)['m1_amplitude_m'] != ''
            and float(values(s)['m1_amplitude_m']) > band.low_m[0], stamped_after=sent)
        code = rig.stop()
    finally:
        rig.close()
    assert code == 0
    assert idle.level == DiagnosticStatus.OK and 'no step' in idle.message, idle.message
    assert warned is not None, [s.message for s in statuses.of('operating amplitude')]
    found = values(warned)
    assert found['mounts_outside'] == 'm1, m2', warned.message
    assert 'm1 at' in warned.message and 'm3' not in warned.message
    # About the steady amplitude (messages lost in a burst hold their torque a little longer).
    assert per_nm[0] / 2.0 < float(found['m1_amplitude_m']) < 2.0 * per_nm[0]
    assert found['m3_band_m'] == '[0, inf]' and found['operating_amplitude_m'] == '0.005'
    assert inside is not None, [s.message for s in statuses.of('operating amplitude')]
    assert 2500.0 * per_nm[0] < float(values(inside)['m1_amplitude_m']) < 10000.0 * per_nm[0]
    assert values(inside)['mounts_outside'] == ''
