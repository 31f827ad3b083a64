"""
Re-simulation check of a recorded log (no ROS), streaming: memory independent of its length.

:func:`check` re-simulates the recorded torque through the recorded model with
:class:`mount_analysis.simulation.Simulation` (the node's own event-driven ZOH rule) and compares
the result with the recorded response and mount forces.  The messages are read in one
streaming pass (:func:`mount_analysis.logs.reader.read_log` with ``visit``), each compared as
soon as both sides of a pair are there and then dropped; only the running largest deviations
are kept.
"""

from __future__ import annotations

from collections import deque
from enum import IntEnum
from typing import Any, NamedTuple, Optional

import numpy as np

from mount_analysis.logs.format import count_problem, MODEL_RECORD, ModelRecord
from mount_analysis.logs.format import recorded_models, ReplayError, RESET_RECORD
from mount_analysis.logs.format import topic_roles, TopicRoles, wrench_values
from mount_analysis.logs.reader import Log, LogError, LogMessage, read_log
from mount_analysis.operating_point import operating_system
from mount_analysis.simulation import header_stamp_ns, NANOSECONDS, Simulation, StepResult

# Simulated results (or recorded messages) waiting for their other half: in a log of the node
# the response is written right after its torque, so this stays tiny; the bound keeps a
# malformed log (a topic that stops) from growing it with the length of the log.
MAX_PENDING = 10000


class EventKind(IntEnum):
    """What a replayed metadata event does; events at the same time apply in this order."""

    MODEL_CHANGE = 0
    RESET = 1


class ReplayEvent(NamedTuple):
    """A parameter change or a reset at node-clock time ``time_ns``."""

    time_ns: int
    kind: EventKind
    record: Optional[ModelRecord]  # MODEL_CHANGE: the new model; RESET: None


def metadata_events(log: Log, records: list[ModelRecord]) -> list[ReplayEvent]:
    """
    Return the parameter changes and resets of a log in the order they apply.

    A torque message is simulated after every event at or before its log time.
    """
    events = [ReplayEvent(r.time_ns, EventKind.MODEL_CHANGE, r) for r in records[1:]]
    events += [ReplayEvent(int(data.get('time_ns', 0)), EventKind.RESET, None)
               for data in log.metadata_records(RESET_RECORD)]
    events.sort(key=lambda event: (event.time_ns, event.kind))
    return events


TINY = np.finfo(float).tiny


def _seeded_simulation(record: ModelRecord) -> Simulation:
    """Return a simulation of the record's model in the recorded state at the start."""
    simulation = Simulation(operating_system(record.config).design(), record.config.node.frame_id)
    _configure(simulation, record)
    state = record.simulation_state
    if state and state.get('previous_stamp_ns') is not None:
        simulation.restore(state['state'], state['held_force'], state['previous_stamp_ns'])
    return simulation


def _configure(simulation: Simulation, record: ModelRecord) -> None:
    """Use the recorded time-jump threshold (absent in older logs: every jump is dropped)."""
    if 'stream.time_jump_reset_s' in record.parameters:
        simulation.time_jump_reset_ns = int(round(record.config.node.stream.time_jump_reset_s
                                                  * NANOSECONDS))


class _Deviation:
    """Running largest absolute deviation and, per column, deviation and recorded magnitude."""

    def __init__(self, columns: int) -> None:
        self.largest = 0.0
        self.error = np.zeros(columns)
        self.scale = np.zeros(columns)

    def add(self, simulated: np.ndarray, recorded: np.ndarray) -> None:
        difference = np.abs(simulated - recorded)
        self.largest = max(self.largest, float(difference.max()))
        np.maximum(self.error, difference, out=self.error)
        np.maximum(self.scale, np.abs(recorded), out=self.scale)

    def relative(self) -> float:
        """
        Return max |difference| / max |recorded| per column, the largest over columns.

        A column recorded as all zero (a dof the excitation leaves exactly at rest) is measured
        against the largest column instead: round-off there is no deviation.
        """
        overall = float(self.scale.max(initial=0.0))
        at_rest = self.error / overall if overall > TINY else np.where(self.error > 0, 1.0, 0.0)
        ratios = np.where(self.scale > TINY, self.error / np.maximum(self.scale, TINY), at_rest)
        return float(ratios.max()) if ratios.size else 0.0


class _Pairs:
    """The k-th simulated item against the k-th recorded one of one topic, in order."""

    def __init__(self, columns: int) -> None:
        self.simulated: deque[Any] = deque()
        self.recorded: deque[Any] = deque()
        self.simulated_count = 0
        self.recorded_count = 0
        self.compared = 0
        self.deviation = _Deviation(columns)
        self.stamps_differ = False

    def add_simulated(self, item: tuple[int, np.ndarray]) -> None:
        self.simulated_count += 1
        self._add(self.simulated, item)

    def add_recorded(self, item: tuple[int, np.ndarray]) -> None:
        self.recorded_count += 1
        self._add(self.recorded, item)

    def _add(self, queue: deque[Any], item: tuple[int, np.ndarray]) -> None:
        if len(queue) < MAX_PENDING:
            queue.append(item)
        while self.simulated and self.recorded:
            (sim_stamp, sim_values), (rec_stamp, rec_values) = (self.simulated.popleft(),
                                                                self.recorded.popleft())
            self.deviation.add(sim_values, rec_values)
            self.stamps_differ |= sim_stamp != rec_stamp
            self.compared += 1


class _Replay:
    """One streaming pass: events in node-clock order, comparisons as pairs complete."""

    def __init__(self, log: Log, records: list[ModelRecord], roles: TopicRoles) -> None:
        self.roles = roles
        self.simulation = _seeded_simulation(records[0])
        self.events = deque(metadata_events(log, records))
        self.messages = 0
        self.response = _Pairs(18)
        self.mounts: dict[str, _Pairs] = {}
        self.mount_topics = {roles.mount_topic(name): name
                             for name in self._all_mount_names(records)}

    @staticmethod
    def _all_mount_names(records: list[ModelRecord]) -> list[str]:
        names: dict[str, None] = {}
        for record in records:
            names.update(dict.fromkeys(record.config.system.mount_names))
        return list(names)

    def topics(self) -> list[str]:
        return [self.roles.torque, self.roles.response, *self.mount_topics]

    def visit(self, message: LogMessage) -> None:
        topic = message.channel.topic
        if topic == self.roles.torque:
            self._torque(message)
        elif topic == self.roles.response:
            decoded = message.decode()
            values = np.array([*decoded.position, *decoded.velocity, *decoded.effort], float)
            self.response.add_recorded((header_stamp_ns(decoded), values))
        else:
            name = self.mount_topics[topic]
            self._mount(name).add_recorded((0, np.array(wrench_values(message.decode()))))

    def _mount(self, name: str) -> _Pairs:
        return self.mounts.setdefault(name, _Pairs(6))

    def _torque(self, message: LogMessage) -> None:
        self.messages += 1
        simulation = self.simulation
        while self.events and self.events[0][0] <= message.log_time_ns:
            _, kind, record = self.events.popleft()
            if kind is EventKind.MODEL_CHANGE:
                simulation.rebuild(operating_system(record.config).design(),
                                   record.config.node.frame_id)
                _configure(simulation, record)
            else:
                simulation.reset()
        item = message.decode()
        result = simulation.accept(header_stamp_ns(item), item.header.frame_id,
                                   wrench_values(item))
        if not isinstance(result, StepResult):
            return
        self.response.add_simulated((result.stamp_ns, np.concatenate(
            [result.position, result.velocity, result.effort])))
        for name, row in zip(simulation.mount_names, result.mount_wrenches):
            self._mount(name).add_simulated((0, row))


def _empty_result(tolerance: float, roles: TopicRoles) -> dict[str, Any]:
    """Return the result for a log without torque messages: nothing to check."""
    return {
        'messages': 0, 'accepted': 0, 'dropped': {}, 'compared': 0,
        'max_abs_deviation': {'position': 0.0, 'velocity': 0.0, 'effort': 0.0,
                              'mount_wrench': 0.0},
        'max_relative_deviation': 0.0, 'tolerance': tolerance, 'ok': True,
        'nothing_to_check': True, 'problems': [],
        'notes': [f'nothing to check: the log has no torque messages '
                  f'(on {roles.torque or "a torque topic"})'],
    }


def check(log: Log, tolerance: float = 1e-9) -> dict[str, Any]:
    """
    Re-simulate the recorded torque through the recorded model; compare with the response.

    The torque messages, parameter changes and resets are replayed in node-clock order
    through :class:`~mount_analysis.simulation.Simulation`, starting from the recorded state.
    The k-th accepted torque message must give the k-th recorded ``~/response`` (position,
    velocity, effort) and the k-th message of every ``~/mounts/<name>/force``.  The messages
    are read again from ``log.path`` in one streaming pass, so ``log`` may be read without
    its messages (``read_log(path, topics=[])``) and memory does not grow with the log.

    Parameters
    ----------
    log : Log
        The log's channels and metadata (its kept messages are not used).
    tolerance : float
        Largest relative deviation counted as agreement (``ok``).

    Returns
    -------
    dict
        ``messages`` (torque messages), ``accepted``, ``dropped`` (per reason),
        ``compared`` (responses), ``max_abs_deviation`` (``position`` m/rad, ``velocity``,
        ``effort``, ``mount_wrench``), ``max_relative_deviation`` (per column the largest
        deviation over the largest recorded magnitude, the largest over all columns),
        ``tolerance``, ``ok``, ``nothing_to_check`` (true for a log without torque
        messages: ``ok`` then, with a note), ``problems`` and ``notes`` (count differences
        that a cut file explains).

    Raises
    ------
    ReplayError
        Without model metadata, or without a response topic for recorded torque.

    """
    records, problems = recorded_models(log)
    if not records:
        raise ReplayError(f'needs the recorded model, but the log has no usable '
                          f'{MODEL_RECORD} metadata' + (f' ({problems[0]})' if problems else ''))
    roles = topic_roles(log)
    torque = log.channels.get(roles.torque)
    if torque is None or torque.count == 0:
        return _empty_result(tolerance, roles)
    if not roles.response:
        raise ReplayError('needs the torque and response topics; the log has '
                          f'torque {roles.torque or "none"}, response none')
    replay = _Replay(log, records, roles)
    try:
        read_log(log.path, topics=replay.topics(), visit=replay.visit)
    except (LogError, OSError) as error:
        raise ReplayError(f'cannot decode the recorded messages: {error}') from None
    return _result(log, replay, tolerance, problems)


def _result(log: Log, replay: _Replay, tolerance: float,
            problems: list[str]) -> dict[str, Any]:
    """Turn the finished pass into the check document."""
    notes: list[str] = []
    response = replay.response
    count_problem(response.simulated_count, response.recorded_count, log.truncated,
                  'responses', problems, notes)
    columns = response.deviation
    deviation = {key: float(columns.error[slice(6 * k, 6 * k + 6)].max())
                 for k, key in enumerate(('position', 'velocity', 'effort'))}
    relative = columns.relative()
    if response.stamps_differ:
        problems.append('the re-simulated stamps differ from the recorded response stamps')
        relative = max(relative, 1.0)
    mount_abs = 0.0
    for name, pairs in replay.mounts.items():
        if pairs.simulated_count and not pairs.recorded_count:
            problems.append(f'mount {name}: no recorded messages on '
                            f'{replay.roles.mount_topic(name)}')
            continue
        count_problem(pairs.simulated_count, pairs.recorded_count, log.truncated,
                      f'forces of mount {name}', problems, notes)
        mount_abs = max(mount_abs, pairs.deviation.largest)
        relative = max(relative, pairs.deviation.relative())
    deviation['mount_wrench'] = mount_abs
    return {
        'messages': replay.messages,
        'accepted': response.simulated_count,
        'dropped': dict(replay.simulation.dropped),
        'compared': response.compared,
        'max_abs_deviation': deviation,
        'max_relative_deviation': relative,
        'tolerance': tolerance,
        'ok': bool(response.compared) and relative <= tolerance and not problems,
        'nothing_to_check': False,
        'problems': problems,
        'notes': notes,
    }
