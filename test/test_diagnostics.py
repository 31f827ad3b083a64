"""
The ``/diagnostics`` statuses per concern, built without ROS running.

One status used to carry every concern, its level only the TRA verdict: a failed recording
was OK, transport losses changed nothing, and the built-in V6 (not decoupled) was WARN for
ever whatever else happened. Each concern now has its own status and level.
"""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticStatus
from mount_analysis import params
from mount_analysis.analysis import analyse
from mount_analysis.ros.diagnostics import NodeDiagnostics, recording_status, stream_status
from mount_analysis.ros.diagnostics import StreamCounts, StreamWindow, tra_status
from mount_analysis.ros.diagnostics import worker_status
from mount_analysis.ros.worker import JobOutcome, outcome_line, WorkerActivity
from mount_analysis.simulation import DropReason, NANOSECONDS, Simulation
import numpy as np
import pytest

NODE = '/left/mount_analysis'
REASONS = ('wrong_frame', 'non_finite', 'zero_stamp', 'not_later', 'negative_stamp',
           'invalid_nanosec', 'failed', 'out_of_range')
# The keys of the one status of before, in their order: tools read them by these names.
TRA_KEYS = (['messages_simulated', 'messages_dropped', 'simulation_stepping']
            + [f'messages_dropped_{reason}' for reason in REASONS]
            + ['lost_in_transport', 'time_jump_resets', 'callback_errors', 'recording',
               'recording_file',
               'recording_messages', 'recording_error', 'stiffness_residual',
               'damping_residual', 'tra_etra_angle_deg', 'tolerance',
               'first_natural_frequency_hz', 'last_natural_frequency_hz'])
RECORDING_OFF = {'recording': 'off', 'recording_file': '', 'recording_messages': '0',
                 'recording_error': ''}


def values(status: DiagnosticStatus) -> dict[str, str]:
    """Return a status's key-values."""
    return {item.key: item.value for item in status.values}


def counts(simulated: int = 0, lost: int = 0, **dropped: int) -> StreamCounts:
    """Return stream counters; ``dropped`` by reason name."""
    return StreamCounts(simulated, {reason: dropped.get(reason, 0) for reason in REASONS}, lost)


@pytest.fixture(scope='module')
def v6():
    """Return the built-in V6 engine (not decoupled along the TRA) and its analysis."""
    config = params.load_configuration(params.default_config_path())
    return config, analyse(config)


def test_139_of_5000_lost_in_transport_warn_on_the_stream_status():
    """139 of 5,000 messages lost in transport left the node's only status unchanged."""
    window = StreamWindow(10.0)
    total = counts(simulated=4861, lost=139)
    change, length = window.advance(total, 11.0)
    status = stream_status(NODE, 'mount_analysis', total, change, length, 1)
    found = values(status)
    assert status.level == DiagnosticStatus.WARN
    assert status.name == '/left/mount_analysis: torque stream'
    assert '139 of 5000 torque messages not simulated in the last 1 s' in status.message
    assert '139 lost in transport' in status.message
    assert found['window_messages'] == '5000' and found['window_lost_in_transport'] == '139'
    assert float(found['window_loss_ratio']) == pytest.approx(139 / 5000)
    assert float(found['window_rate_hz']) == pytest.approx(4861.0)
    assert found['lost_in_transport'] == '139' and found['messages_simulated'] == '4861'
    # The next window, without a loss, is OK again; the totals stay.
    later = counts(simulated=6861, lost=139)
    change, length = window.advance(later, 12.0)
    status = stream_status(NODE, 'mount_analysis', later, change, length, 1)
    assert status.level == DiagnosticStatus.OK, status.message
    assert values(status)['window_simulated'] == '2000'
    assert values(status)['window_lost_in_transport'] == '0'
    assert values(status)['lost_in_transport'] == '139'


def test_drops_warn_naming_their_reasons_and_an_idle_stream_is_ok():
    """Dropped messages are WARN with the reason; no torque at all is healthy."""
    window = StreamWindow(0.0)
    idle, length = window.advance(StreamCounts(), 1.0)
    status = stream_status(NODE, 'mount_analysis', StreamCounts(), idle, length, 0)
    assert status.level == DiagnosticStatus.OK
    assert status.message == 'no torque message in the last 1 s (0 publishers)'
    total = counts(simulated=20, wrong_frame=2, not_later=1)
    change, length = window.advance(total, 2.0)
    status = stream_status(NODE, 'mount_analysis', total, change, length, 1)
    assert status.level == DiagnosticStatus.WARN
    assert '3 of 23 torque messages not simulated' in status.message
    assert '3 dropped (2 wrong_frame, 1 not_later)' in status.message
    found = values(status)
    assert [found[f'window_dropped_{reason}'] for reason in REASONS] == \
        ['2', '0', '0', '1', '0', '0', '0', '0']


def test_the_windows_partition_the_totals():
    """Whatever the counters do, the windows' changes add up to the totals."""
    rng = np.random.default_rng(7)
    window = StreamWindow(0.0)
    total = StreamCounts()
    added = {'simulated': 0, 'lost': 0, 'dropped': 0, 'seconds': 0.0}
    for step in range(1, 30):
        grow = rng.integers(0, 50, size=len(REASONS) + 2)
        total = StreamCounts(total.simulated + int(grow[0]),
                             {reason: total.dropped[reason] + int(extra)
                              for reason, extra in zip(REASONS, grow[2:])},
                             total.lost_in_transport + int(grow[1]))
        change, length = window.advance(total, step * 0.7)
        added['simulated'] += change.simulated
        added['lost'] += change.lost_in_transport
        added['dropped'] += change.dropped_total
        added['seconds'] += length
    assert added == {'simulated': total.simulated, 'lost': total.lost_in_transport,
                     'dropped': total.dropped_total, 'seconds': pytest.approx(29 * 0.7)}


def test_a_failed_recording_is_an_error_with_its_reason_and_off_is_ok():
    """record.path:=/etc/x left the status OK while the recording had failed."""
    failed = {'recording': 'failed', 'recording_file': '', 'recording_messages': '0',
              'recording_error': "/etc/x: it is outside record.directory /tmp"}
    status = recording_status(NODE, 'mount_analysis', failed)
    assert status.level == DiagnosticStatus.ERROR
    assert status.name == '/left/mount_analysis: recording'
    assert 'outside record.directory' in status.message
    assert values(status) == failed
    assert recording_status(NODE, 'mount_analysis', RECORDING_OFF).level == DiagnosticStatus.OK
    on = dict(RECORDING_OFF, recording='on', recording_file='/tmp/a.mcap',
              recording_messages='12')
    status = recording_status(NODE, 'mount_analysis', on)
    assert status.level == DiagnosticStatus.OK
    assert status.message == 'recording to /tmp/a.mcap (12 messages)'


def test_the_worker_is_busy_or_idle_and_says_how_its_last_job_ended():
    """The decouple worker's state and last result; only a failed job is WARN."""
    status = worker_status(NODE, 'mount_analysis', WorkerActivity())
    assert status.level == DiagnosticStatus.OK
    assert status.name == '/left/mount_analysis: decouple worker'
    assert values(status)['worker'] == 'idle' and values(status)['last_job'] == ''
    no_design = {'success': False, 'message': 'not decoupled within the bounds:\nbest 0.1'}
    last = JobOutcome('decouple_document', True, outcome_line(True, no_design), 2.5)
    status = worker_status(NODE, 'mount_analysis',
                           WorkerActivity(('decouple_document',), 1, last))
    found = values(status)
    assert status.level == DiagnosticStatus.OK  # no design found: the worker is healthy
    assert found['worker'] == 'busy' and found['running_jobs'] == 'decouple_document'
    assert found['last_result'] == 'success: false; not decoupled within the bounds: best 0.1'
    assert found['last_job_ok'] == 'true' and found['last_duration_s'] == '2.500'
    crashed = JobOutcome('decouple_document', False,
                         outcome_line(False, RuntimeError('ended without an answer')), 0.5)
    status = worker_status(NODE, 'mount_analysis', WorkerActivity((), 2, crashed))
    assert status.level == DiagnosticStatus.WARN
    assert values(status)['worker'] == 'idle' and values(status)['jobs_finished'] == '2'
    assert 'RuntimeError: ended without an answer' in status.message


def test_the_tra_status_keeps_its_name_and_keys_and_the_v6_is_warn(v6):
    """The TRA status is as before; with a healthy V6 node only it is not OK."""
    config, analysis = v6
    simulation = Simulation(config.system.design(), config.node.frame_id)
    for k in range(1, 6):
        simulation.accept(k * NANOSECONDS // 1000, config.node.frame_id,
                          np.array([0.0, 0.0, 0.0, 10.0, 0.0, 0.0]))
    simulation.drop(DropReason.NOT_LATER)
    diagnostics = NodeDiagnostics(NODE, 'mount_analysis', 0.0)
    statuses = diagnostics.statuses(
        analysis=lambda: analysis, tolerance=config.settings.tolerance, simulation=simulation,
        lost_in_transport=0, publishers=1, recording=RECORDING_OFF, worker=WorkerActivity(),
        callback_errors=0, now_s=1.0, config=config)
    assert [status.name for status in statuses] == [
        f'{NODE}: TRA decoupling', f'{NODE}: torque stream', f'{NODE}: recording',
        f'{NODE}: decouple worker', f'{NODE}: operating amplitude']
    assert {status.hardware_id for status in statuses} == {'mount_analysis'}
    tra = statuses[0]
    assert [item.key for item in tra.values] == TRA_KEYS
    assert not analysis.tra.decoupled[0] and tra.level == DiagnosticStatus.WARN
    assert tra.message == 'roll mode not decoupled along the TRA'
    found = values(tra)
    assert found['messages_simulated'] == '5' and found['messages_dropped_not_later'] == '1'
    assert float(found['stiffness_residual']) == pytest.approx(
        analysis.tra.stiffness_residual[0], rel=1e-5)
    # One drop in this window: the stream is WARN; with none in the next one all is OK.
    assert statuses[1].level == DiagnosticStatus.WARN
    statuses = diagnostics.statuses(
        analysis=lambda: analysis, tolerance=config.settings.tolerance, simulation=simulation,
        lost_in_transport=0, publishers=1, recording=RECORDING_OFF, worker=WorkerActivity(),
        callback_errors=0, now_s=2.0, config=config)
    assert [status.level for status in statuses[1:]] == [DiagnosticStatus.OK] * 4


def test_a_failing_analysis_makes_the_tra_status_an_error():
    """What the analysis raises is the ERROR's message; the carried keys stay."""
    def failing():
        raise np.linalg.LinAlgError('singular mass matrix')

    status = tra_status(NODE, 'mount_analysis', failing, 0.01, {'messages_simulated': 3})
    assert status.level == DiagnosticStatus.ERROR
    assert status.message == 'analysis failed: singular mass matrix'
    assert values(status) == {'messages_simulated': '3'}
