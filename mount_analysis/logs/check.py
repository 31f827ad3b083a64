"""
Re-simulation check of a recorded log (no ROS).

:func:`check` re-simulates the recorded torque through the recorded model with
:class:`mount_analysis.simulation.Simulation` (the node's own event-driven ZOH rule) and compares
the result with the recorded response and mount forces.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mount_analysis.logs.reader import Log, LogError
from mount_analysis.simulation import Simulation, StepResult
from mount_analysis.logs.format import compare_mounts, count_problem, decoded_messages
from mount_analysis.logs.format import MODEL_RECORD, ModelRecord, recorded_models
from mount_analysis.logs.format import relative_deviation, ReplayError, RESET_RECORD, stamp_ns
from mount_analysis.logs.format import topic_roles, wrench_values


def _seeded_simulation(record: ModelRecord) -> Simulation:
    """Return a simulation of the record's model in the recorded state at the start."""
    simulation = Simulation(record.config.system.design(), record.config.frame_id)
    state = record.simulation_state
    if state and state.get('previous_stamp_ns') is not None:
        simulation.restore(state['state'], state['held_force'], state['previous_stamp_ns'])
    return simulation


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
        torque = decoded_messages(log, roles.torque)
        response = decoded_messages(log, roles.response)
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
            result = simulation.accept(stamp_ns(item), item.header.frame_id, wrench_values(item))
            if isinstance(result, StepResult):
                results.append(result)
                mount_names.append(simulation.mount_names)
    compared = min(len(results), len(response))
    notes: list[str] = []
    count_problem(len(results), len(response), log.truncated, 'responses', problems, notes)
    deviation = {'position': 0.0, 'velocity': 0.0, 'effort': 0.0, 'mount_wrench': 0.0}
    relative = 0.0
    if compared:
        for key in ('position', 'velocity', 'effort'):
            simulated = np.array([getattr(r, key) for r in results[:compared]])
            recorded = np.array([list(getattr(m, key)) for _, _, m in response[:compared]])
            difference = simulated - recorded
            deviation[key] = float(np.abs(difference).max())
            relative = max(relative, relative_deviation(difference, recorded))
        stamps = [r.stamp_ns for r in results[:compared]]
        recorded_stamps = [stamp_ns(m) for _, _, m in response[:compared]]
        if stamps != recorded_stamps:
            problems.append('the re-simulated stamps differ from the recorded response stamps')
            relative = max(relative, 1.0)
    deviation['mount_wrench'], mount_relative = compare_mounts(log, roles, results,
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
