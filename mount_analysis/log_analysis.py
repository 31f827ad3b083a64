"""
Analyses of a recorded MCAP log of the node: summary, re-simulation check, FRF estimate; no ROS.

The node (:mod:`mount_analysis.node_recording`) makes a log self-describing with MCAP metadata
records, built here by :func:`info_metadata` and :func:`model_metadata` and read back by
:func:`recorded_models` and :func:`topic_roles`:

``mount_analysis/info`` (once)
    ``schema`` (``mount_analysis/recording/1``), ``package``, ``version``, ``node``,
    ``started_ns``, and the topics by role: ``torque_topic``, ``response_topic``,
    ``mount_force_prefix`` (mount ``<name>`` publishes on ``<prefix><name>/force``),
    ``modes_topic``, ``diagnostics_topic``.
``mount_analysis/model`` (at the start and after every accepted parameter change; stored as
``mount_analysis/model#2``, ``#3``, ...)
    ``time_ns`` (node clock), ``reason`` (``start`` or ``parameter_change``), ``version``,
    ``parameters`` (JSON: the full flat parameter set), ``modes`` and ``tra`` (JSON documents
    ``mount_analysis/modes/1`` and ``mount_analysis/tra/1``) and, at the start,
    ``simulation_state`` (JSON: ``state`` [q, dq/dt], ``held_force`` and ``previous_stamp_ns``).
``mount_analysis/reset`` (at every ``~/reset``)
    ``time_ns``.

:func:`summary` makes the ``mount_analysis/replay/1`` document, :func:`check` re-simulates the
recorded torque through the recorded model with :class:`mount_analysis.simulation.Simulation`
(the node's own event-driven ZOH rule) and :func:`estimate_frf` estimates the torque-to-response
FRF (H1, with coherence) and compares it with :func:`mount_analysis.response.frequency_response`.
"""

from __future__ import annotations

from dataclasses import dataclass
import json
import math
from typing import Any, Mapping, Optional, Sequence

import numpy as np

from mount_analysis.log_reader import Log, LogError
from mount_analysis.model import DOF_NAMES
from mount_analysis.params import Configuration, configuration_from_parameters
from mount_analysis.params import ParameterError, parameters_from_configuration
from mount_analysis.response import frequency_response
from mount_analysis.simulation import NANOSECONDS, Simulation, StepResult

SUMMARY_SCHEMA = 'mount_analysis/replay/1'
RECORDING_SCHEMA = 'mount_analysis/recording/1'
INFO_RECORD = 'mount_analysis/info'
MODEL_RECORD = 'mount_analysis/model'
RESET_RECORD = 'mount_analysis/reset'
WRENCH_TYPE = 'geometry_msgs/msg/WrenchStamped'
JOINT_STATE_TYPE = 'sensor_msgs/msg/JointState'
# Coherence above which an FRF estimate counts, and the fraction of a dof's peak magnitude in
# the band below which the pointwise relative error is not counted (antiresonances, zeros).
COHERENCE_THRESHOLD = 0.9
SIGNIFICANT_FRACTION = 0.1
# A dof whose model FRF peak is below this fraction of the largest of its unit group
# (translations, rotations) is numerically zero: no relative error is computed for it.
ZERO_FRACTION = 1e-6
MIN_SEGMENTS = 4


class ReplayError(ValueError):
    """A log lacks what an analysis needs (model metadata, topics, samples); says what."""


# --------------------------------------------------------------------------------------------
# Metadata layout (written by the node, read by the analyses)


def _state_document(simulation: Simulation) -> dict[str, Any]:
    return {'state': simulation.state.tolist(), 'held_force': simulation.held_force.tolist(),
            'previous_stamp_ns': simulation.previous_stamp_ns}


def info_metadata(version: str, node: str, started_ns: int,
                  topics: Mapping[str, str]) -> dict[str, str]:
    """
    Return the ``mount_analysis/info`` record.

    Parameters
    ----------
    version : str
        The package version.
    node : str
        Fully qualified node name.
    started_ns : int
        Node clock at the start of the recording (ns).
    topics : mapping of str to str
        Topic names by role: ``torque_topic``, ``response_topic``, ``mount_force_prefix``,
        ``modes_topic``, ``diagnostics_topic``.

    Returns
    -------
    dict of str to str

    """
    record = {'schema': RECORDING_SCHEMA, 'package': 'mount_analysis', 'version': version,
              'node': node, 'started_ns': str(int(started_ns))}
    record.update({key: str(value) for key, value in topics.items()})
    return record


def model_metadata(config: Configuration, documents: Mapping[str, Any], time_ns: int,
                   reason: str, version: str,
                   simulation: Optional[Simulation] = None) -> dict[str, str]:
    """
    Return a ``mount_analysis/model`` record: parameters, documents and time, as JSON strings.

    Parameters
    ----------
    config : Configuration
        The model in force from ``time_ns`` on.
    documents : mapping of str to dict
        ``modes`` and ``tra`` documents (or ``{'error': text}`` when an analysis failed).
    time_ns : int
        Node clock when the model took effect (ns).
    reason : str
        ``start`` or ``parameter_change``.
    version : str
        The package version.
    simulation : Simulation, optional
        When given, its state is stored (``simulation_state``) so that a recording started
        mid-run can be re-simulated.

    Returns
    -------
    dict of str to str

    """
    record = {'time_ns': str(int(time_ns)), 'reason': reason, 'version': version,
              'parameters': json.dumps(parameters_from_configuration(config))}
    record.update({key: json.dumps(value) for key, value in documents.items()})
    if simulation is not None:
        record['simulation_state'] = json.dumps(_state_document(simulation))
    return record


@dataclass(frozen=True)
class ModelRecord:
    """
    One ``mount_analysis/model`` record, parsed.

    Attributes
    ----------
    time_ns : int
        When the model took effect (node clock, ns).
    reason : str
        ``start`` or ``parameter_change``.
    parameters : dict
        The flat parameter set.
    config : Configuration
        The model built from ``parameters``.
    documents : dict
        The recorded ``modes`` and ``tra`` documents (those present).
    simulation_state : dict or None
        ``state``, ``held_force``, ``previous_stamp_ns`` at the start, if recorded.

    """

    time_ns: int
    reason: str
    parameters: dict[str, Any]
    config: Configuration
    documents: dict[str, Any]
    simulation_state: Optional[dict[str, Any]]


def recorded_models(log: Log) -> tuple[list[ModelRecord], list[str]]:
    """
    Return the model records of a log in time order, and the problems met reading them.

    Parameters
    ----------
    log : Log
        From :func:`mount_analysis.log_reader.read_log`.

    Returns
    -------
    tuple of (list of ModelRecord, list of str)
        A record that cannot be parsed or validated is skipped and named in the problems.

    """
    records, problems = [], []
    for index, data in enumerate(log.metadata_records(MODEL_RECORD), start=1):
        try:
            parameters = json.loads(data['parameters'])
            config = configuration_from_parameters(parameters)
            documents = {key: json.loads(data[key]) for key in ('modes', 'tra') if key in data}
            state = json.loads(data['simulation_state']) if 'simulation_state' in data else None
            records.append(ModelRecord(int(data.get('time_ns', 0)), data.get('reason', ''),
                                       parameters, config, documents, state))
        except (KeyError, ValueError, TypeError, ParameterError) as error:
            problems.append(f'model record {index} ({MODEL_RECORD}) is unusable: {error}')
    records.sort(key=lambda record: record.time_ns)
    return records, problems


@dataclass(frozen=True)
class TopicRoles:
    """
    The log's topics by role (empty string: not found).

    Attributes
    ----------
    torque : str
        The torque input.
    response : str
        ``~/response``.
    mount_force_prefix : str
        Mount ``<name>`` is on ``<prefix><name>/force``.

    """

    torque: str
    response: str
    mount_force_prefix: str

    def mount_topic(self, name: str) -> str:
        """Return the force topic of mount ``name``."""
        return f'{self.mount_force_prefix}{name}/force'


def topic_roles(log: Log) -> TopicRoles:
    """
    Return the topics by role: from ``mount_analysis/info``, else guessed from the types.

    Parameters
    ----------
    log : Log
        A read log.

    Returns
    -------
    TopicRoles

    """
    info = log.metadata.get(INFO_RECORD, {})
    if 'torque_topic' in info and 'response_topic' in info:
        return TopicRoles(info['torque_topic'], info['response_topic'],
                          info.get('mount_force_prefix', ''))
    wrenches = [c.topic for c in log.channels.values()
                if c.type_name == WRENCH_TYPE and '/mounts/' not in c.topic]
    joints = [c.topic for c in log.channels.values() if c.type_name == JOINT_STATE_TYPE]
    response = joints[0] if len(joints) == 1 else ''
    prefix = response.rsplit('/', 1)[0] + '/mounts/' if response else ''
    return TopicRoles(wrenches[0] if len(wrenches) == 1 else '', response, prefix)


# --------------------------------------------------------------------------------------------
# Summary


def _changed(before: Mapping[str, Any], after: Mapping[str, Any]) -> dict[str, Any]:
    return {key: after.get(key) for key in sorted(set(before) | set(after))
            if before.get(key) != after.get(key)}


def summary(log: Log) -> dict[str, Any]:
    """
    Return the ``mount_analysis/replay/1`` summary of a log.

    Parameters
    ----------
    log : Log
        A read log (complete or truncated).

    Returns
    -------
    dict
        ``file``, ``profile``, ``library``, ``topics`` (topic, type, encodings, count,
        offered QoS), ``message_count``, ``start_ns``, ``end_ns``, ``duration_s``,
        ``truncated``, ``bytes_read``, ``file_size``, ``metadata`` (record names),
        ``recording`` (the info record), ``model`` (None without model metadata, else the
        version, the start parameters, mount names, damping model and the list of parameter
        changes with their times and changed values) and ``problems``.

    """
    records, problems = recorded_models(log)
    model = None
    if records:
        first = records[0]
        changes, previous = [], first.parameters
        for record in records[1:]:
            changes.append({'time_ns': record.time_ns, 'reason': record.reason,
                            'changed': _changed(previous, record.parameters)})
            previous = record.parameters
        model = {
            'version': log.metadata_records(MODEL_RECORD)[0].get('version', ''),
            'time_ns': first.time_ns,
            'mount_names': list(first.config.system.mount_names),
            'damping_model': first.config.system.damping_model,
            'parameters': first.parameters,
            'changes': changes,
            'documents': sorted(first.documents),
        }
    else:
        problems.append(f'the log has no usable model metadata ({MODEL_RECORD}): it is not a '
                        'mount_analysis recording or the model was not recorded')
    return {
        'schema': SUMMARY_SCHEMA,
        'file': log.path,
        'profile': log.profile,
        'library': log.library,
        'topics': [{'topic': c.topic, 'type': c.type_name, 'schema_encoding': c.schema_encoding,
                    'message_encoding': c.message_encoding, 'count': c.count,
                    'offered_qos_profiles': c.qos}
                   for c in log.channels.values()],
        'message_count': log.message_count,
        'start_ns': log.start_ns,
        'end_ns': log.end_ns,
        'duration_s': log.duration_s,
        'truncated': log.truncated,
        'bytes_read': log.bytes_read,
        'file_size': log.file_size,
        'metadata': list(log.metadata),
        'recording': log.metadata.get(INFO_RECORD),
        'model': model,
        'problems': list(log.problems) + problems,
    }


# --------------------------------------------------------------------------------------------
# Re-simulation check


def _stamp_ns(message: Any) -> int:
    stamp = message.header.stamp
    return int(stamp.sec) * NANOSECONDS + int(stamp.nanosec)


def _vector(xyz: Any) -> list[float]:
    return [float(xyz.x), float(xyz.y), float(xyz.z)]


def _wrench(message: Any) -> list[float]:
    return _vector(message.wrench.force) + _vector(message.wrench.torque)


def _decoded(log: Log, topic: str) -> list[tuple[int, int, Any]]:
    if not topic or topic not in log.messages:
        return []
    return log.decoded(topic)


def _seeded_simulation(record: ModelRecord) -> Simulation:
    """Return a simulation of the record's model in the recorded state at the start."""
    simulation = Simulation(record.config.system.design(), record.config.frame_id)
    state = record.simulation_state
    if state and state.get('previous_stamp_ns') is not None:
        simulation.restore(state['state'], state['held_force'], state['previous_stamp_ns'])
    return simulation


def _relative(difference: np.ndarray, recorded: np.ndarray) -> float:
    """Return max |difference| / max |recorded| over each column, the largest over columns."""
    if difference.size == 0:
        return 0.0
    scale = np.abs(recorded).max(axis=0)
    error = np.abs(difference).max(axis=0)
    tiny = np.finfo(float).tiny
    ratios = np.where(scale > tiny, error / np.maximum(scale, tiny), np.where(error > 0, 1, 0))
    return float(ratios.max())


def check(log: Log, tolerance: float = 1e-9) -> dict[str, Any]:
    """
    Re-simulate the recorded torque through the recorded model; compare with the response.

    The torque messages, parameter changes and resets are replayed in node-clock order
    through :class:`~mount_analysis.simulation.Simulation`, starting from the recorded state.
    The k-th accepted torque message must give the k-th recorded ``~/response`` (position,
    velocity, effort) and the k-th message of every ``~/mounts/<name>/force``.

    Parameters
    ----------
    log : Log
        A log read with the torque, response and mount-force topics kept.
    tolerance : float
        Largest relative deviation counted as agreement (``ok``).

    Returns
    -------
    dict
        ``messages`` (torque messages), ``accepted``, ``dropped`` (per reason),
        ``compared`` (responses), ``max_abs_deviation`` (``position`` m/rad, ``velocity``,
        ``effort``, ``mount_wrench``), ``max_relative_deviation`` (per column the largest
        deviation over the largest recorded magnitude, the largest over all columns),
        ``tolerance``, ``ok``, ``problems`` and ``notes`` (count differences that a cut
        file explains).

    Raises
    ------
    ReplayError
        Without model metadata, or without a torque or response topic.

    """
    records, problems = recorded_models(log)
    if not records:
        raise ReplayError(f'--check needs the recorded model, but the log has no usable '
                          f'{MODEL_RECORD} metadata' + (f' ({problems[0]})' if problems else ''))
    roles = topic_roles(log)
    if not roles.torque or not roles.response:
        raise ReplayError('--check needs the torque and response topics; the log has '
                          f'torque {roles.torque or "none"}, response {roles.response or "none"}')
    try:
        torque = _decoded(log, roles.torque)
        response = _decoded(log, roles.response)
    except LogError as error:
        raise ReplayError(f'--check cannot decode the recorded messages: {error}') from None
    events: list[tuple[int, int, Any]] = [(r.time_ns, 0, r) for r in records[1:]]
    events += [(int(data.get('time_ns', 0)), 1, None)
               for data in log.metadata_records(RESET_RECORD)]
    events += [(log_time, 2, message) for log_time, _, message in torque]
    events.sort(key=lambda event: (event[0], event[1]))
    simulation = _seeded_simulation(records[0])
    results: list[StepResult] = []
    mount_names: list[tuple[str, ...]] = []
    for _, kind, item in events:
        if kind == 0:
            simulation.rebuild(item.config.system.design(), item.config.frame_id)
        elif kind == 1:
            simulation.reset()
        else:
            result = simulation.accept(_stamp_ns(item), item.header.frame_id, _wrench(item))
            if isinstance(result, StepResult):
                results.append(result)
                mount_names.append(simulation.mount_names)
    compared = min(len(results), len(response))
    notes: list[str] = []
    _count_problem(len(results), len(response), log.truncated, 'responses', problems, notes)
    deviation = {'position': 0.0, 'velocity': 0.0, 'effort': 0.0, 'mount_wrench': 0.0}
    relative = 0.0
    if compared:
        for key in ('position', 'velocity', 'effort'):
            simulated = np.array([getattr(r, key) for r in results[:compared]])
            recorded = np.array([list(getattr(m, key)) for _, _, m in response[:compared]])
            difference = simulated - recorded
            deviation[key] = float(np.abs(difference).max())
            relative = max(relative, _relative(difference, recorded))
        stamps = [r.stamp_ns for r in results[:compared]]
        recorded_stamps = [_stamp_ns(m) for _, _, m in response[:compared]]
        if stamps != recorded_stamps:
            problems.append('the re-simulated stamps differ from the recorded response stamps')
            relative = max(relative, 1.0)
    deviation['mount_wrench'], mount_relative = _compare_mounts(log, roles, results,
                                                                mount_names, problems, notes)
    relative = max(relative, mount_relative)
    return {
        'messages': len(torque),
        'accepted': len(results),
        'dropped': dict(simulation.dropped),
        'compared': compared,
        'max_abs_deviation': deviation,
        'max_relative_deviation': relative,
        'tolerance': tolerance,
        'ok': bool(compared) and relative <= tolerance and not problems,
        'problems': problems,
        'notes': notes,
    }


def _count_problem(simulated: int, recorded: int, truncated: bool, what: str,
                   problems: list[str], notes: list[str]) -> None:
    """Report a count mismatch; one message short at the end of a truncated log is normal."""
    if simulated == recorded:
        return
    text = f'{simulated} torque messages were accepted in the re-simulation, {recorded} {what} ' \
        'are recorded'
    if truncated and 0 < simulated - recorded <= 1:
        notes.append(text + ' (the file was cut between them)')
    else:
        problems.append(text)


def _compare_mounts(log: Log, roles: TopicRoles, results: Sequence[StepResult],
                    mount_names: Sequence[tuple[str, ...]], problems: list[str],
                    notes: list[str]) -> tuple[float, float]:
    """Compare the simulated mount wrenches with each recorded mount topic, in order."""
    expected: dict[str, list[np.ndarray]] = {}
    for result, names in zip(results, mount_names):
        for name, row in zip(names, result.mount_wrenches):
            expected.setdefault(name, []).append(row)
    largest_abs, largest_relative = 0.0, 0.0
    for name, rows in expected.items():
        topic = roles.mount_topic(name)
        if topic not in log.messages:
            problems.append(f'mount {name}: no recorded messages on {topic}')
            continue
        recorded = [_wrench(m) for _, _, m in log.decoded(topic)]
        count = min(len(rows), len(recorded))
        _count_problem(len(rows), len(recorded), log.truncated, f'forces of mount {name}',
                       problems, notes)
        if count:
            difference = np.array(rows[:count]) - np.array(recorded[:count])
            largest_abs = max(largest_abs, float(np.abs(difference).max()))
            largest_relative = max(largest_relative,
                                   _relative(difference, np.array(recorded[:count])))
    return largest_abs, largest_relative


# --------------------------------------------------------------------------------------------
# FRF estimate


@dataclass(frozen=True)
class FrfEstimate:
    """
    The torque-to-response FRF estimated from a log, and the model's FRF.

    Attributes
    ----------
    frequency_hz : numpy.ndarray, shape (F,)
        The estimate's frequencies inside the band.
    estimate : numpy.ndarray, shape (F, 6), complex
        H1 = S_uy / S_uu per dof (m or rad per N m), corrected for the zero-order hold.
    coherence : numpy.ndarray, shape (F, 6)
        Ordinary coherence of torque and each dof.
    model : numpy.ndarray, shape (F, 6), complex
        The recorded model's FRF Q(w) = (K - w^2 M + j w C)^-1 T.
    sample_rate_hz : float
        1 / median sample interval.
    segment : int
        Samples per Welch segment.
    samples : int
        Samples used.
    band_hz : tuple of float
        The band compared.
    problems : list of str
        Warnings (irregular sampling, input not along the torque axis, model changes).

    """

    frequency_hz: np.ndarray
    estimate: np.ndarray
    coherence: np.ndarray
    model: np.ndarray
    sample_rate_hz: float
    segment: int
    samples: int
    band_hz: tuple[float, float]
    problems: list[str]

    def errors(self) -> dict[str, Any]:
        """
        Return the error figures of the estimate against the model, per dof and overall.

        Per dof: ``max_relative_error``, the largest |H_est - H| / |H| over the frequencies
        where the coherence exceeds :data:`COHERENCE_THRESHOLD` and |H| is at least
        :data:`SIGNIFICANT_FRACTION` of the dof's peak in the band;
        ``max_error_of_peak``, the largest |H_est - H| there over the dof's peak |H|;
        ``min_coherence`` over the band; ``counted`` frequencies.  Dofs whose model FRF is
        numerically zero (below :data:`ZERO_FRACTION` of the largest of the translations or
        of the rotations) are reported as ``zero``.

        Returns
        -------
        dict
            ``dofs`` (name to figures), ``max_relative_error`` and ``max_error_of_peak``
            (largest over the non-zero dofs), ``min_coherence`` (smallest over them).

        """
        magnitude = np.abs(self.model)
        peaks = magnitude.max(axis=0)
        group_peak = [peaks[:3].max(), peaks[3:].max()]
        dofs, relative, of_peak, coherence = {}, [], [], []
        for j, name in enumerate(DOF_NAMES):
            if peaks[j] <= ZERO_FRACTION * group_peak[j // 3]:
                dofs[name] = {'zero': True}
                continue
            good = self.coherence[:, j] > COHERENCE_THRESHOLD
            counted = good & (magnitude[:, j] >= SIGNIFICANT_FRACTION * peaks[j])
            error = np.abs(self.estimate[:, j] - self.model[:, j])
            figures = {
                'zero': False,
                'counted': int(counted.sum()),
                'max_relative_error': float((error[counted] / magnitude[counted, j]).max())
                if counted.any() else math.nan,
                'max_error_of_peak': float(error[good].max() / peaks[j])
                if good.any() else math.nan,
                'min_coherence': float(self.coherence[:, j].min()),
            }
            dofs[name] = figures
            relative.append(figures['max_relative_error'])
            of_peak.append(figures['max_error_of_peak'])
            coherence.append(figures['min_coherence'])
        return {'dofs': dofs,
                'max_relative_error': max(relative, default=math.nan),
                'max_error_of_peak': max(of_peak, default=math.nan),
                'min_coherence': min(coherence, default=math.nan)}

    def document(self) -> dict[str, Any]:
        """Return the estimate's settings and error figures (JSON-ready)."""
        return {'band_hz': list(self.band_hz), 'sample_rate_hz': self.sample_rate_hz,
                'segment': self.segment, 'samples': self.samples,
                'frequencies': int(self.frequency_hz.size),
                'coherence_threshold': COHERENCE_THRESHOLD,
                'significant_fraction': SIGNIFICANT_FRACTION,
                **self.errors(), 'problems': list(self.problems)}


def _uniform(stamps: np.ndarray, values: np.ndarray,
             problems: list[str]) -> tuple[np.ndarray, float]:
    """Return the samples on a uniform grid (linear interpolation if the stamps jitter)."""
    intervals = np.diff(stamps)
    step = float(np.median(intervals))
    if step <= 0:
        raise ReplayError('the response stamps do not increase')
    if np.abs(intervals - step).max() <= 1e-6 * step:
        return values, step
    problems.append(f'the samples are not evenly spaced (intervals {intervals.min() * 1e3:.4g}'
                    f' to {intervals.max() * 1e3:.4g} ms): interpolated onto a uniform grid')
    grid = np.arange(stamps[0], stamps[-1], step)
    return np.column_stack([np.interp(grid, stamps, column) for column in values.T]), step


def _default_segment(samples: int) -> int:
    """Return the largest power of two giving at least MIN_SEGMENTS (50 % overlap) segments."""
    return 1 << max(int(math.floor(math.log2(max(samples, 2) * 2 / (MIN_SEGMENTS + 1)))), 1)


def estimate_frf(log: Log, band_hz: Optional[tuple[float, float]] = None,
                 segment: Optional[int] = None) -> FrfEstimate:
    """
    Estimate the torque-to-response FRF from the recorded ``~/response`` (H1, Welch).

    The input is the recorded effort (the generalised force held from each stamp) projected
    on the model's torque vector T, the output each dof of the position.  With
    ``scipy.signal.csd``/``welch`` (Hann window, 50 % overlap) H1 = S_uy / S_uu and the
    coherence |S_uy|^2 / (S_uu S_yy).  The node holds each input sample until the next (zero
    order hold) and samples the output at the stamps, so the sampled system is
    H(w) exp(-j w dt / 2) sinc(w dt / 2) up to aliasing; the estimate is divided by that
    factor before it is compared with the continuous model FRF.  Only the span before the
    first parameter change or reset is used.

    Parameters
    ----------
    log : Log
        A log read with the response topic kept.
    band_hz : tuple of float, optional
        The band compared; default the recorded model's ``analysis.band_hz``, clipped to
        0.45 of the sample rate.
    segment : int, optional
        Samples per Welch segment; default the largest power of two that gives at least
        four segments.

    Returns
    -------
    FrfEstimate

    Raises
    ------
    ReplayError
        Without model metadata, a response topic or enough samples.

    """
    from scipy import signal

    records, problems = recorded_models(log)
    if not records:
        raise ReplayError(f'--frf needs the recorded model, but the log has no usable '
                          f'{MODEL_RECORD} metadata')
    roles = topic_roles(log)
    try:
        response = _decoded(log, roles.response)
    except LogError as error:
        raise ReplayError(f'--frf cannot decode the responses: {error}') from None
    end = min([r.time_ns for r in records[1:]]
              + [int(d.get('time_ns', 0)) for d in log.metadata_records(RESET_RECORD)],
              default=None)
    if end is not None:
        problems.append('the model changed or the simulation was reset during the log: only '
                        'the samples before that are used')
        response = [item for item in response if item[0] < end]
    if len(response) < 64:
        raise ReplayError(f'--frf needs at least 64 response samples, the log has '
                          f'{len(response)} on {roles.response or "no response topic"}')
    matrices = records[0].config.system.design().matrices()
    torque_vector = matrices.T[0]
    stamps_ns = np.array([_stamp_ns(m) for _, _, m in response], dtype=np.int64)
    stamps = (stamps_ns - stamps_ns[0]).astype(float) / NANOSECONDS
    effort = np.array([list(m.effort) for _, _, m in response])
    position = np.array([list(m.position) for _, _, m in response])
    u = effort @ torque_vector / float(torque_vector @ torque_vector)
    residual = effort - np.outer(u, torque_vector)
    if np.linalg.norm(residual) > 1e-6 * max(np.linalg.norm(effort), np.finfo(float).tiny):
        problems.append('the recorded input has components other than the torque about the '
                        'torque axis: the single-input estimate is biased by them')
    values, step = _uniform(stamps, np.column_stack([u, position]), problems)
    rate = 1.0 / step
    count = values.shape[0]
    size = _default_segment(count) if segment is None else int(segment)
    if not 16 <= size <= count:
        raise ReplayError(f'the Welch segment must have 16 to {count} samples, got {size}')
    low, high = records[0].config.settings.band_hz if band_hz is None else band_hz
    high = min(high, 0.45 * rate)
    if not low < high:
        raise ReplayError(f'the band {low:g}-{high:g} Hz is empty at {rate:g} Hz sampling')
    frequency, s_uu = signal.welch(values[:, 0], rate, nperseg=size)
    _, s_yy = signal.welch(values[:, 1:], rate, nperseg=size, axis=0)
    _, s_uy = signal.csd(values[:, :1], values[:, 1:], rate, nperseg=size, axis=0)
    inside = (frequency >= low) & (frequency <= high)
    if inside.sum() < 2:
        raise ReplayError(f'the band {low:g}-{high:g} Hz holds fewer than two frequencies of '
                          f'the estimate (resolution {rate / size:.3g} Hz)')
    frequency, s_uu, s_yy, s_uy = (frequency[inside], s_uu[inside], s_yy[inside],
                                   s_uy[inside])
    omega = 2.0 * np.pi * frequency
    half = omega * step / 2.0
    hold = np.exp(-1j * half) * np.sinc(half / np.pi)
    tiny = np.finfo(float).tiny
    estimate = s_uy / np.maximum(s_uu, tiny)[:, None] / hold[:, None]
    coherence = np.abs(s_uy) ** 2 / np.maximum(s_uu[:, None] * s_yy, tiny)
    model = frequency_response(matrices.M, matrices.K, matrices.C, matrices.T, omega)[0]
    return FrfEstimate(frequency, estimate, np.clip(coherence, 0.0, 1.0), model, rate, size,
                       count, (float(low), float(high)), problems)


def frf_comparison_figure(estimate: FrfEstimate, title: str) -> Any:
    """
    Draw six panels: |H| estimated and modelled per dof, with the coherence on a right axis.

    Parameters
    ----------
    estimate : FrfEstimate
        From :func:`estimate_frf`.
    title : str
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure

    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from mount_analysis.plots import DOF_LABELS, FRF_UNITS

    figure = Figure(figsize=(13.0, 7.5), layout='constrained')
    FigureCanvasAgg(figure)
    axes = figure.subplots(2, 3).ravel()
    figure.suptitle(title)
    errors = estimate.errors()['dofs']
    frequency = estimate.frequency_hz
    handles = []
    for j, axis in enumerate(axes):
        scale, unit = FRF_UNITS[j // 3]
        model = np.abs(estimate.model[:, j]) * scale
        measured = np.abs(estimate.estimate[:, j]) * scale
        axis.plot(frequency, model, color='black', linewidth=1.4, label='model')
        axis.plot(frequency, measured, color='tab:red', linestyle='--', linewidth=1.2,
                  label='H1 from the log')
        name = DOF_NAMES[j]
        if errors[name]['zero']:
            axis.text(0.5, 0.8, 'model: ~0', transform=axis.transAxes, ha='center',
                      color='0.35')
        else:
            axis.set_yscale('log')
            axis.text(0.02, 0.04, f'max rel. error {errors[name]["max_relative_error"]:.2%}',
                      transform=axis.transAxes, fontsize=8)
        right = axis.twinx()
        line = right.plot(frequency, estimate.coherence[:, j], color='tab:blue', linewidth=0.8,
                          alpha=0.6, label='coherence')
        right.set_ylim(0.0, 1.05)
        right.set_ylabel('coherence', color='tab:blue')
        axis.set_xlim(frequency[0], frequency[-1])
        axis.set_title(f'({"abcdef"[j]}) {DOF_LABELS[j]}')
        axis.set_xlabel('frequency (Hz)')
        axis.set_ylabel(f'|{DOF_LABELS[j]}| ({unit})')
        axis.grid(True, alpha=0.3)
        if j == 0:
            handles = axis.get_legend_handles_labels()[0] + line
    figure.legend(handles, ['model', 'H1 from the log', 'coherence'],
                  loc='outside lower center', ncols=3)
    return figure
