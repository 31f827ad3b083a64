"""
Re-simulation check of a recorded log (no ROS).

:func:`check` re-simulates the recorded torque through the recorded model with
:class:`mount_analysis.simulation.Simulation` (the node's own event-driven ZOH rule) and compares
the result with the recorded response and mount forces.
"""

from __future__ import annotations

from enum import IntEnum
from typing import Any, NamedTuple

import numpy as np

from mount_analysis.logs.reader import Log, LogError
from mount_analysis.simulation import header_stamp_ns, Simulation, StepResult
from mount_analysis.logs.format import compare_mounts, count_problem, decoded_messages
from mount_analysis.logs.format import MODEL_RECORD, ModelRecord, recorded_models
from mount_analysis.logs.format import relative_deviation, ReplayError, RESET_RECORD
from mount_analysis.logs.format import topic_roles, wrench_values


def _seeded_simulation(record: ModelRecord) -> Simulation:
    """Return a simulation of the record's model in the recorded state at the start."""
    simulation = Simulation(record.config.system.design(), record.config.frame_id)
    state = record.simulation_state
    if state and state.get('previous_stamp_ns') is not None:
        simulation.restore(state['state'], state['held_force'], state['previous_stamp_ns'])
    return simulation


class EventKind(IntEnum):
    """What a replayed event does; events at the same time apply in this order."""

    MODEL_CHANGE = 0
    RESET = 1
    TORQUE = 2


class ReplayEvent(NamedTuple):
    """One event of the re-simulation, at node-clock time ``time_ns``."""

    time_ns: int
    kind: EventKind
    item: Any  # MODEL_CHANGE: the ModelRecord; RESET: None; TORQUE: the decoded message


def replay_events(log: Log, records: list[ModelRecord],
                  torque: list[tuple[int, int, Any]]) -> list[ReplayEvent]:
    """
    Return the parameter changes, resets and torque messages of a log in the order applied.

    Parameters
    ----------
    log : Log
        The log (its reset metadata records are read).
    records : list of ModelRecord
        The model records; the first is the starting model, the others are changes.
    torque : list of (log time, publish time, message)
        The decoded torque messages.

    """
    events = [ReplayEvent(r.time_ns, EventKind.MODEL_CHANGE, r) for r in records[1:]]
    events += [ReplayEvent(int(data.get('time_ns', 0)), EventKind.RESET, None)
               for data in log.metadata_records(RESET_RECORD)]
    events += [ReplayEvent(log_time, EventKind.TORQUE, message) for log_time, _, message in torque]
    events.sort(key=lambda event: (event.time_ns, event.kind))
    return events


def resimulate(start: ModelRecord, events: list[ReplayEvent]) -> tuple[
        Simulation, list[StepResult], list[tuple[str, ...]]]:
    """
    Run the events through the node's simulation from the recorded start.

    Returns
    -------
    tuple of (Simulation, list of StepResult, list of tuple of str)
        The simulation at the end (its drop counters), the result of each accepted torque
        message and the mount names in force at each.

    """
    simulation = _seeded_simulation(start)
    results: list[StepResult] = []
    mount_names: list[tuple[str, ...]] = []
    for event in events:
        if event.kind is EventKind.MODEL_CHANGE:
            simulation.rebuild(event.item.config.system.design(), event.item.config.frame_id)
        elif event.kind is EventKind.RESET:
            simulation.reset()
        else:
            message = event.item
            result = simulation.accept(header_stamp_ns(message), message.header.frame_id,
                                       wrench_values(message))
            if isinstance(result, StepResult):
                results.append(result)
                mount_names.append(simulation.mount_names)
    return simulation, results, mount_names


def _compare_response(results: list[StepResult], response: list[tuple[int, int, Any]],
                      problems: list[str]) -> tuple[dict[str, float], float]:
    """Return the largest absolute deviation per field and the largest relative one."""
    compared = min(len(results), len(response))
    deviation = {'position': 0.0, 'velocity': 0.0, 'effort': 0.0, 'mount_wrench': 0.0}
    relative = 0.0
    if not compared:
        return deviation, relative
    for key in ('position', 'velocity', 'effort'):
        simulated = np.array([getattr(r, key) for r in results[:compared]])
        recorded = np.array([list(getattr(m, key)) for _, _, m in response[:compared]])
        difference = simulated - recorded
        deviation[key] = float(np.abs(difference).max())
        relative = max(relative, relative_deviation(difference, recorded))
    stamps = [r.stamp_ns for r in results[:compared]]
    recorded_stamps = [header_stamp_ns(m) for _, _, m in response[:compared]]
    if stamps != recorded_stamps:
        problems.append('the re-simulated stamps differ from the recorded response stamps')
        relative = max(relative, 1.0)
    return deviation, relative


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
        raise ReplayError(f'needs the recorded model, but the log has no usable '
                          f'{MODEL_RECORD} metadata' + (f' ({problems[0]})' if problems else ''))
    roles = topic_roles(log)
    if not roles.torque or not roles.response:
        raise ReplayError('needs the torque and response topics; the log has '
                          f'torque {roles.torque or "none"}, response {roles.response or "none"}')
    try:
        torque = decoded_messages(log, roles.torque)
        response = decoded_messages(log, roles.response)
    except LogError as error:
        raise ReplayError(f'cannot decode the recorded messages: {error}') from None
    simulation, results, mount_names = resimulate(records[0],
                                                  replay_events(log, records, torque))
    notes: list[str] = []
    count_problem(len(results), len(response), log.truncated, 'responses', problems, notes)
    deviation, relative = _compare_response(results, response, problems)
    deviation['mount_wrench'], mount_relative = compare_mounts(log, roles, results,
                                                               mount_names, problems, notes)
    compared = min(len(results), len(response))
    return {
        'messages': len(torque),
        'accepted': len(results),
        'dropped': dict(simulation.dropped),
        'compared': compared,
        'max_abs_deviation': deviation,
        'max_relative_deviation': max(relative, mount_relative),
        'tolerance': tolerance,
        'ok': bool(compared) and max(relative, mount_relative) <= tolerance and not problems,
        'problems': problems,
        'notes': notes,
    }
