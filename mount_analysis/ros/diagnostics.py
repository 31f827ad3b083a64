"""
The node's ``/diagnostics``: one DiagnosticStatus per concern, built from plain values.

Each status is named ``<fully qualified node name>: <concern>`` (hardware_id the node's name):

- ``TRA decoupling`` (:func:`tra_status`): OK when the roll mode is decoupled along the TRA,
  WARN when not, ERROR when the analysis fails; it also carries the stream's counters and the
  recording's key-values it always had (tools read them there) and, with frequency- or
  amplitude-dependent mounts, where the verdict holds;
- ``torque stream`` (:func:`stream_status`): WARN when torque messages were dropped or lost
  in transport in the last window (the time since the previous status), with the counts
  and the rates of that window;
- ``recording`` (:func:`recording_status`): ERROR when a requested recording failed (its
  start, or an I/O error while writing), with the reason; OK when recording or off;
- ``decouple worker`` (:func:`worker_status`): busy or idle, and how its last job ended
  (WARN when that job failed);
- ``operating amplitude`` (:func:`amplitude_status`): WARN when a mount's simulated
  compression amplitude in the last window left the band where the linearisation at
  ``simulation.operating_amplitude_m`` holds (:mod:`mount_analysis.operating_point`), naming
  the mounts, their amplitudes and bands.

The builders take counters, the recorder's key-values and the worker's activity, never the
node, so that every node class publishes the same statuses through :class:`NodeDiagnostics`,
and they run without ROS started. docs/ros_interface.md lists the names and keys.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
import numpy as np

from mount_analysis.analysis import Analysis
from mount_analysis.operating_point import linearisation_band, LinearisationBand
from mount_analysis.operating_point import operating_amplitude
from mount_analysis.output.tables import verdict_scope_text
from mount_analysis.params import Configuration
from mount_analysis.ros.analysis_cache import AnalysisPending
from mount_analysis.ros.worker import WorkerActivity
from mount_analysis.simulation import DROP_REASONS, Simulation
from mount_analysis.verdict_scope import VerdictScope

TRA_CONCERN = 'TRA decoupling'
STREAM_CONCERN = 'torque stream'
RECORDING_CONCERN = 'recording'
WORKER_CONCERN = 'decouple worker'
AMPLITUDE_CONCERN = 'operating amplitude'
RECORDING_LEVELS = {'on': DiagnosticStatus.OK, 'off': DiagnosticStatus.OK,
                    'failed': DiagnosticStatus.ERROR}
"""Level of the recording status per ``recording`` state; a state not listed is WARN."""


def status_name(node_name: str, concern: str) -> str:
    """
    Return the name of a status: ``<fully qualified node name>: <concern>``.

    Parameters
    ----------
    node_name : str
        The node's fully qualified name, e.g. ``/left/mount_analysis``.
    concern : str
        One of the ``*_CONCERN`` names, e.g. :data:`TRA_CONCERN`.

    Returns
    -------
    str
        e.g. ``/left/mount_analysis: TRA decoupling``.

    """
    return f'{node_name}: {concern}'


def _status(node_name: str, hardware_id: str, concern: str, level: bytes, message: str,
            values: Mapping[str, Any]) -> DiagnosticStatus:
    """Return a DiagnosticStatus of ``concern``; every value is sent as its ``str``."""
    return DiagnosticStatus(
        level=level, name=status_name(node_name, concern), message=message,
        hardware_id=hardware_id,
        values=[KeyValue(key=key, value=str(value)) for key, value in values.items()])


@dataclass(frozen=True)
class StreamCounts:
    """
    Counters of the torque stream: since the start, or their change over a window.

    Attributes
    ----------
    simulated : int
        Messages simulated.
    dropped : mapping of str to int
        Messages dropped, per reason (every name of :data:`DROP_REASONS`).
    lost_in_transport : int
        Messages that never arrived (publication sequence gaps).
    time_jump_resets : int
        Restarts from rest after a jump back in time.

    """

    simulated: int = 0
    dropped: Mapping[str, int] = field(
        default_factory=lambda: {str(reason): 0 for reason in DROP_REASONS})
    lost_in_transport: int = 0
    time_jump_resets: int = 0

    @classmethod
    def of(cls, simulation: Simulation, lost_in_transport: int) -> StreamCounts:
        """Return the counters of ``simulation`` and the transport losses counted."""
        return cls(simulation.simulated,
                   {str(reason): simulation.dropped[reason] for reason in DROP_REASONS},
                   lost_in_transport, simulation.time_jumps)

    @property
    def dropped_total(self) -> int:
        """Return the messages dropped for any reason."""
        return sum(self.dropped.values())

    @property
    def expected(self) -> int:
        """Return the messages sent: simulated, dropped or lost."""
        return self.simulated + self.dropped_total + self.lost_in_transport

    def since(self, earlier: StreamCounts) -> StreamCounts:
        """Return what the counters grew by since ``earlier``."""
        return StreamCounts(
            self.simulated - earlier.simulated,
            {reason: count - earlier.dropped.get(reason, 0)
             for reason, count in self.dropped.items()},
            self.lost_in_transport - earlier.lost_in_transport,
            self.time_jump_resets - earlier.time_jump_resets)


class StreamWindow:
    """
    The stream's counters at the previous status, to give the change over the last window.

    Parameters
    ----------
    now_s : float
        When the first window starts (a monotonic clock, seconds).

    """

    def __init__(self, now_s: float) -> None:
        self._counts = StreamCounts()
        self._start_s = now_s

    def advance(self, counts: StreamCounts, now_s: float) -> tuple[StreamCounts, float]:
        """
        End the window at ``counts`` and ``now_s``, start the next one.

        Returns
        -------
        tuple of StreamCounts and float
            The change of the counters over the window and its length (s).

        """
        change, length = counts.since(self._counts), max(now_s - self._start_s, 0.0)
        self._counts, self._start_s = counts, now_s
        return change, length


def counter_values(counts: StreamCounts, stepping: str) -> dict[str, Any]:
    """
    Return the stream's key-values of the TRA status (their names and order are kept).

    Parameters
    ----------
    counts : StreamCounts
        The counters since the start.
    stepping : str
        How steps are computed (:attr:`mount_analysis.simulation.Simulation.stepping`).

    """
    values: dict[str, Any] = {'messages_simulated': counts.simulated,
                              'messages_dropped': counts.dropped_total,
                              'simulation_stepping': stepping}
    values.update({f'messages_dropped_{reason}': count
                   for reason, count in counts.dropped.items()})
    values['lost_in_transport'] = counts.lost_in_transport
    values['time_jump_resets'] = counts.time_jump_resets
    return values


def tra_status(node_name: str, hardware_id: str, analysis: Callable[[], Analysis],
               tolerance: float, carried: Mapping[str, Any]) -> DiagnosticStatus:
    """
    Return the ``TRA decoupling`` status of the running model.

    Parameters
    ----------
    node_name, hardware_id : str
        The node's fully qualified name and its name.
    analysis : callable
        Returns the running model's analysis; what it raises makes the status ERROR
        (STALE for :class:`~mount_analysis.ros.analysis_cache.AnalysisPending`).
    tolerance : float
        The decoupling tolerance (``settings.tolerance``).
    carried : mapping
        The key-values this status carries first: :func:`counter_values`, then the
        recording's.

    Returns
    -------
    DiagnosticStatus
        OK when the roll mode is decoupled along the TRA, WARN when not, STALE while the
        analysis of a new model runs, ERROR when the analysis fails; keys: ``carried``,
        then ``stiffness_residual``, ``damping_residual``, ``tra_etra_angle_deg``,
        ``tolerance``, ``first_natural_frequency_hz`` and ``last_natural_frequency_hz``;
        with frequency- or amplitude-dependent mounts then where the verdict holds
        (:func:`scope_values`), also said in the message.

    """
    values = dict(carried)
    where = ''
    try:
        tra = analysis().tra
        frequencies = analysis().undamped.frequency_hz[0]
        values.update({
            'stiffness_residual': f'{tra.stiffness_residual[0]:.6g}',
            'damping_residual': f'{tra.damping_residual[0]:.6g}',
            'tra_etra_angle_deg': f'{tra.elastic.angle_deg[0]:.6g}',
            'tolerance': f'{tolerance:.6g}',
            'first_natural_frequency_hz': f'{frequencies[0]:.6g}',
            'last_natural_frequency_hz': f'{frequencies[-1]:.6g}',
        })
        scope = analysis().scope
        if scope is not None:
            values.update(scope_values(scope))
            where = verdict_scope_text(scope.entry(), tolerance)
        decoupled = bool(tra.decoupled[0])
    except AnalysisPending as pending:
        return _status(node_name, hardware_id, TRA_CONCERN, DiagnosticStatus.STALE,
                       str(pending), values)
    except Exception as error:  # noqa: B902 - report, do not crash
        return _status(node_name, hardware_id, TRA_CONCERN, DiagnosticStatus.ERROR,
                       f'analysis failed: {error}', values)
    if decoupled:
        return _status(node_name, hardware_id, TRA_CONCERN, DiagnosticStatus.OK,
                       'roll mode decoupled along the TRA' + where, values)
    return _status(node_name, hardware_id, TRA_CONCERN, DiagnosticStatus.WARN,
                   'roll mode not decoupled along the TRA' + where, values)


def _bands_value(bands: list[list[float]] | None) -> str:
    """Return bands as ``[[low, high], ...]`` (Hz, 6 digits); ``unknown`` when not computed."""
    if bands is None:
        return 'unknown'
    return '[' + ', '.join(f'[{low:.6g}, {high:.6g}]' for low, high in bands) + ']'


def scope_values(scope: VerdictScope) -> dict[str, str]:
    """
    Return the TRA status's keys of where its verdict holds.

    Keys: ``evaluation_hz`` (empty when the mounts do not depend on frequency),
    ``torque_amplitude_nm`` (0: linear), ``residual_decoupled_bands_hz`` and
    ``forced_decoupled_bands_hz`` (``[[low, high], ...]`` in Hz, ``[]`` for none,
    ``unknown`` when the harmonic balance failed).
    """
    evaluation = '' if scope.evaluation_hz is None else f'{scope.evaluation_hz:.6g}'
    return {'evaluation_hz': evaluation,
            'torque_amplitude_nm': f'{scope.torque_amplitude_nm:.6g}',
            'residual_decoupled_bands_hz': _bands_value(scope.residual_decoupled_bands_hz),
            'forced_decoupled_bands_hz': _bands_value(scope.forced_decoupled_bands_hz)}


def stream_status(node_name: str, hardware_id: str, total: StreamCounts,
                  window: StreamCounts, window_s: float, publishers: int) -> DiagnosticStatus:
    """
    Return the ``torque stream`` status: WARN when messages were dropped or lost in the window.

    Parameters
    ----------
    node_name, hardware_id : str
        The node's fully qualified name and its name.
    total : StreamCounts
        The counters since the start.
    window : StreamCounts
        Their change over the last window (:meth:`StreamWindow.advance`).
    window_s : float
        The window's length (s).
    publishers : int
        Publishers matched on the torque topic.

    Returns
    -------
    DiagnosticStatus
        Keys: ``window_s``, ``window_messages`` (simulated, dropped or lost in the window),
        ``window_simulated``, ``window_dropped``, ``window_dropped_<reason>`` per reason,
        ``window_lost_in_transport``, ``window_time_jump_resets``, ``window_rate_hz``
        (messages simulated per second), ``window_loss_ratio`` (dropped or lost of those
        sent), then the totals ``messages_simulated``, ``messages_dropped``,
        ``lost_in_transport``, ``time_jump_resets`` and ``torque_publishers``.

    """
    failed = window.dropped_total + window.lost_in_transport
    rate = window.simulated / window_s if window_s > 0.0 else 0.0
    ratio = failed / window.expected if window.expected else 0.0
    values: dict[str, Any] = {
        'window_s': f'{window_s:.3f}',
        'window_messages': window.expected,
        'window_simulated': window.simulated,
        'window_dropped': window.dropped_total}
    values.update({f'window_dropped_{reason}': count for reason, count in window.dropped.items()})
    values.update({
        'window_lost_in_transport': window.lost_in_transport,
        'window_time_jump_resets': window.time_jump_resets,
        'window_rate_hz': f'{rate:.6g}',
        'window_loss_ratio': f'{ratio:.6g}',
        'messages_simulated': total.simulated,
        'messages_dropped': total.dropped_total,
        'lost_in_transport': total.lost_in_transport,
        'time_jump_resets': total.time_jump_resets,
        'torque_publishers': publishers})
    span = f'in the last {window_s:.3g} s'
    if failed:
        reasons = ', '.join(f'{count} {reason}' for reason, count in window.dropped.items()
                            if count)
        dropped = f'{window.dropped_total} dropped' + (f' ({reasons})' if reasons else '')
        return _status(node_name, hardware_id, STREAM_CONCERN, DiagnosticStatus.WARN,
                       f'{failed} of {window.expected} torque messages not simulated {span} '
                       f'({window.lost_in_transport} lost in transport, {dropped}; '
                       f'{100.0 * ratio:.3g} %)', values)
    if window.simulated:
        message = f'{window.simulated} torque messages simulated {span} ({rate:.4g} Hz)'
    else:
        message = f'no torque message {span} ({publishers} publishers)'
    return _status(node_name, hardware_id, STREAM_CONCERN, DiagnosticStatus.OK, message,
                   values)


def recording_status(node_name: str, hardware_id: str,
                     recording: Mapping[str, str]) -> DiagnosticStatus:
    """
    Return the ``recording`` status: ERROR when a requested recording failed, with the reason.

    Parameters
    ----------
    node_name, hardware_id : str
        The node's fully qualified name and its name.
    recording : mapping of str to str
        The recorder's key-values (:meth:`mount_analysis.ros.recorder.NodeRecorder.
        diagnostic_values`): ``recording`` (``on``, ``off`` or ``failed``),
        ``recording_file``, ``recording_messages``, ``recording_error``; all are the status's
        keys.

    Returns
    -------
    DiagnosticStatus
        OK when on or off, ERROR when failed (:data:`RECORDING_LEVELS`).

    """
    state = recording.get('recording', '')
    level = RECORDING_LEVELS.get(state, DiagnosticStatus.WARN)
    if state == 'on':
        message = (f'recording to {recording.get("recording_file", "")} '
                   f'({recording.get("recording_messages", "0")} messages)')
    elif state == 'off':
        message = 'not recording'
    else:
        message = f'recording {state}: {recording.get("recording_error", "")}'
    return _status(node_name, hardware_id, RECORDING_CONCERN, level, message, recording)


def worker_status(node_name: str, hardware_id: str,
                  activity: WorkerActivity) -> DiagnosticStatus:
    """
    Return the ``decouple worker`` status: busy or idle, and how its last job ended.

    Parameters
    ----------
    node_name, hardware_id : str
        The node's fully qualified name and its name.
    activity : WorkerActivity
        :meth:`mount_analysis.ros.worker.AnalysisWorker.activity`.

    Returns
    -------
    DiagnosticStatus
        OK, WARN when the last job failed (raised, or its process ended without an answer).
        Keys: ``worker`` (``busy`` or ``idle``), ``jobs_running``, ``running_jobs``,
        ``jobs_finished``, ``last_job``, ``last_job_ok`` (``true``, ``false``, or empty before
        the first job), ``last_result`` and ``last_duration_s``.

    """
    state = 'busy' if activity.running else 'idle'
    last = activity.last
    values = {'worker': state, 'jobs_running': len(activity.running),
              'running_jobs': ', '.join(activity.running),
              'jobs_finished': activity.finished,
              'last_job': last.job if last else '',
              'last_job_ok': ('true' if last.ok else 'false') if last else '',
              'last_result': last.result if last else '',
              'last_duration_s': f'{last.duration_s:.3f}' if last else ''}
    if state == 'busy':
        state = f'busy ({", ".join(activity.running)})'
    if last is None:
        return _status(node_name, hardware_id, WORKER_CONCERN, DiagnosticStatus.OK,
                       f'{state}; no job finished yet', values)
    ended = 'finished' if last.ok else 'failed'
    return _status(node_name, hardware_id, WORKER_CONCERN,
                   DiagnosticStatus.OK if last.ok else DiagnosticStatus.WARN,
                   f'{state}; last job {last.job} {ended} in {last.duration_s:.3g} s: '
                   f'{last.result}', values)


def _millimetres(value: float) -> str:
    """Return an amplitude (m) as ``0.123 mm`` (``inf`` for an unbounded band edge)."""
    return f'{1e3 * value:.3g} mm' if np.isfinite(value) else 'inf'


def amplitude_status(node_name: str, hardware_id: str, band: LinearisationBand,
                     amplitude: np.ndarray | None) -> DiagnosticStatus:
    """
    Return the ``operating amplitude`` status: WARN when mounts leave their linearisation band.

    Parameters
    ----------
    node_name, hardware_id : str
        The node's fully qualified name and its name.
    band : LinearisationBand
        The band of each mount around the operating amplitude.
    amplitude : numpy.ndarray, shape (n,), or None
        Each mount's simulated compression amplitude over the last window (m), half the range
        of its compression (:meth:`mount_analysis.simulation.Simulation.
        take_compression_amplitude`); None when no step was simulated.

    Returns
    -------
    DiagnosticStatus
        OK when every mount is inside its band, when nothing was simulated, and for the linear
        model (``operating_amplitude_m`` 0); WARN naming the mounts outside, their amplitudes
        and bands. Keys: ``operating_amplitude_m``, ``tolerance``, ``mounts_outside`` (comma
        separated), then per mount ``<mount>_amplitude_m`` (empty without a step) and
        ``<mount>_band_m`` ([low, high], m).

    """
    outside = [] if amplitude is None else band.outside(amplitude).tolist()
    names = band.mount_names
    values: dict[str, Any] = {'operating_amplitude_m': f'{band.amplitude_m:.6g}',
                              'tolerance': f'{band.tolerance:.6g}',
                              'mounts_outside': ', '.join(names[i] for i in outside)}
    for i, name in enumerate(names):
        values[f'{name}_amplitude_m'] = '' if amplitude is None else f'{amplitude[i]:.6g}'
        values[f'{name}_band_m'] = f'[{band.low_m[i]:.6g}, {band.high_m[i]:.6g}]'
    at = f'the linearisation at {_millimetres(band.amplitude_m)}'
    if not band.amplitude_m:
        message = 'linear model (simulation.operating_amplitude_m is 0): no amplitude band'
    elif amplitude is None:
        message = f'no step simulated in the last window ({at})'
    elif outside:
        found = ', '.join(f'{names[i]} at {_millimetres(amplitude[i])} (band '
                          f'{_millimetres(band.low_m[i])} to {_millimetres(band.high_m[i])})'
                          for i in outside)
        return _status(node_name, hardware_id, AMPLITUDE_CONCERN, DiagnosticStatus.WARN,
                       f'mount amplitudes outside the band of {at}: {found}', values)
    else:
        message = f'every mount amplitude inside the band of {at}'
    return _status(node_name, hardware_id, AMPLITUDE_CONCERN, DiagnosticStatus.OK, message,
                   values)


class NodeDiagnostics:
    """
    The statuses a mount-analysis node publishes: :meth:`statuses` at every period.

    Parameters
    ----------
    node_name : str
        The node's fully qualified name (the statuses' prefix).
    hardware_id : str
        The node's name.
    now_s : float
        When the node started (monotonic clock, seconds): the first stream window starts.

    """

    def __init__(self, node_name: str, hardware_id: str, now_s: float) -> None:
        self.node_name = node_name
        self.hardware_id = hardware_id
        self._window = StreamWindow(now_s)
        self._band: tuple[Configuration, LinearisationBand] | None = None

    def band(self, config: Configuration) -> LinearisationBand:
        """Return the linearisation band of ``config``, computed once per configuration."""
        if self._band is None or self._band[0] is not config:
            band = linearisation_band(config.system, operating_amplitude(config),
                                      config.settings.band_omega())
            self._band = (config, band)
        return self._band[1]

    def statuses(self, *, analysis: Callable[[], Analysis], tolerance: float,
                 simulation: Simulation, lost_in_transport: int, publishers: int,
                 recording: Mapping[str, str], worker: WorkerActivity,
                 callback_errors: int, now_s: float,
                 config: Configuration) -> list[DiagnosticStatus]:
        """
        Return the five statuses, the TRA decoupling first; end the windows at now.

        Parameters
        ----------
        analysis : callable
            Returns the running model's analysis.
        tolerance : float
            ``settings.tolerance``.
        simulation : Simulation
            The node's simulation (its counters).
        lost_in_transport : int
            Torque messages lost in transport since the start.
        publishers : int
            Publishers matched on the torque topic.
        recording : mapping of str to str
            The recorder's key-values.
        worker : WorkerActivity
            The analysis worker's activity.
        callback_errors : int
            Exceptions raised by the node's callbacks since the start (counted, not fatal).
        now_s : float
            Now, on the clock of ``now_s`` at construction.
        config : Configuration
            The running configuration (its operating amplitude and band).

        """
        counts = StreamCounts.of(simulation, lost_in_transport)
        window, length = self._window.advance(counts, now_s)
        carried = counter_values(counts, simulation.stepping)
        carried['callback_errors'] = callback_errors
        carried.update(recording)
        name, hardware_id = self.node_name, self.hardware_id
        return [tra_status(name, hardware_id, analysis, tolerance, carried),
                stream_status(name, hardware_id, counts, window, length, publishers),
                recording_status(name, hardware_id, recording),
                worker_status(name, hardware_id, worker),
                amplitude_status(name, hardware_id, self.band(config),
                                 simulation.take_compression_amplitude())]
