"""
The JSON documents of the load analyses: ``mount_analysis/static/1`` and ``runup/1``.

Like :mod:`mount_analysis.documents`: plain ``dict`` values, SI units, a ``schema`` key.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from mount_analysis import __version__
from mount_analysis.model import DesignArrays, DOF_NAMES
from mount_analysis.mount_axes import local_forces
from mount_analysis.params import Configuration
from mount_analysis.runup import damped_frequencies_hz, order_forces, order_frequencies_hz
from mount_analysis.runup import run_up, RunUp
from mount_analysis.static import LoadCase, Screw, solve_load_cases, static_loads, static_screw
from mount_analysis.torque_map import TorqueMap

STATIC_SCHEMA = 'mount_analysis/static/1'
RUNUP_SCHEMA = 'mount_analysis/runup/1'


def _floats(values: Any) -> Any:
    return np.asarray(values, dtype=float).tolist()


def screw_entry(screw: Screw, index: int = 0) -> dict[str, Any]:
    """Return ``{direction, point, distance_m, pitch_m_per_rad}`` of design ``index``."""
    return {'direction': _floats(screw.direction[index]), 'point': _floats(screw.point[index]),
            'distance_m': float(screw.distance_m[index]),
            'pitch_m_per_rad': float(screw.pitch_m_per_rad[index])}


def local_force_entries(design: DesignArrays, wrenches: np.ndarray) -> dict[str, Any]:
    """
    Return per mount its force along p, q, r: ``{name: {real, imag, magnitude}}``.

    Parameters
    ----------
    design : DesignArrays
        A batch of one design.
    wrenches : numpy.ndarray, shape (P, n, 6), complex or real
        Each mount's wrench into the chassis (body frame) at P frequencies or times; for a
        real (time) response the entry has ``value`` [[p, q, r] per point] only.

    """
    local = local_forces(design, wrenches[None])[0]
    if not np.iscomplexobj(local):
        return {name: {'value': _floats(local[:, i])} for i, name in enumerate(design.mount_names)}
    return {name: {'real': _floats(local[:, i].real), 'imag': _floats(local[:, i].imag),
                   'magnitude': _floats(np.abs(local[:, i]))}
            for i, name in enumerate(design.mount_names)}


def _case_entry(case: LoadCase, names: Sequence[str]) -> dict[str, Any]:
    return {
        'name': case.name,
        'load': _floats(case.load),
        'displacement': _floats(case.displacement),
        'mounts': {name: {'deflection_local': _floats(case.deflection_local[i]),
                          'force_local': _floats(case.force_local[i]),
                          'force_body': _floats(case.wrenches[i, :3]),
                          'weight_share': float(case.weight_share[i])}
                   for i, name in enumerate(names)},
        'mount_wrench_sum': _floats(case.wrenches.sum(axis=0)),
        'equilibrium_residual': case.equilibrium_residual,
    }


def static_document(config: Configuration, torques: Sequence[float] | None = None,
                    gravity: Sequence[float] | None = None) -> dict[str, Any]:
    """
    Return ``mount_analysis/static/1``: the gravity case, each torque case and the eTRA screw.

    Parameters
    ----------
    config : Configuration
        The design and its ``static.*`` settings.
    torques : sequence of float, optional
        Static crank torques (N m); default ``static.torques``.
    gravity : sequence of float, shape (3,), optional
        Gravity in the body frame (m/s^2); default ``static.gravity``.

    Returns
    -------
    dict
        ``load_cases``: per case ``name``, ``load`` [6], ``displacement`` [6] and per mount
        ``deflection_local`` [p, q, r] (m), ``force_local`` [p, q, r] (N, on the chassis),
        ``force_body`` (N, body frame) and ``weight_share``, with the sum of the mounts'
        wrenches and its relative difference from the load; ``etra_screw`` of K^-1 T.

    Raises
    ------
    ValueError
        When K is singular.

    """
    loads = config.loads
    gravity = loads.gravity if gravity is None else tuple(gravity)
    torques = loads.torques if torques is None else tuple(torques)
    design = config.system.design()
    cases = solve_load_cases(design, static_loads(design, gravity, torques), gravity)
    names = design.mount_names
    return {
        'schema': STATIC_SCHEMA,
        'version': __version__,
        'dof_names': list(DOF_NAMES),
        'gravity': _floats(gravity),
        'weight_n': float(design.mass[0] * np.linalg.norm(gravity)),
        'torque_axis': _floats(design.torque_axis[0]),
        'load_cases': [_case_entry(case, names) for case in cases],
        'etra_screw': screw_entry(static_screw(design)),
    }


def order_key(order: float) -> str:
    """Return the key of an engine order in ``runup/1`` documents, e.g. ``'1.5'``."""
    return f'{order:g}'


def config_run_up(config: Configuration, rpm: np.ndarray, orders: Sequence[float],
                  torque_map: TorqueMap | None = None) -> RunUp:
    """
    Return the run-up of a configuration over ``rpm`` for ``orders``.

    The crank torque of each order comes from ``torque_map`` when given, else from
    ``excitation.torque_amplitude``; the shaking forces from ``engine.*``. With amplitude
    models each order and speed is solved by the harmonic balance at its force.

    Raises
    ------
    ValueError
        When an order has no torque amplitude (a map without its column, an rpm outside the
        map, per-order amplitudes that do not list it).

    """
    design = config.system.design()
    rpm = np.asarray(rpm, dtype=float)
    if torque_map is None:
        amplitude = np.array([[config.loads.amplitude_of(order)] * rpm.size
                              for order in orders]).reshape(len(orders), rpm.size)
    else:
        amplitude = torque_map.amplitudes(orders, rpm)
    force = order_forces(design, config.loads.engine, rpm, orders, amplitude)
    return run_up(design, rpm, orders, force, damped_frequencies_hz(design), config.system)


def runup_document(config: Configuration, result: RunUp, torque_source: str) -> dict[str, Any]:
    """
    Return ``mount_analysis/runup/1`` of a run-up.

    Keys: ``rpm``, ``orders``, ``response`` {order: [[6 magnitudes] per rpm]} (m, rad),
    ``mount_forces_local`` {order: {mount: [[|F_p|, |F_q|, |F_r|] per rpm]}} (N),
    ``campbell`` {``damped_frequencies_hz``, ``crossings`` [{order, mode (1-based,
    ascending frequency), rpm}]}, and ``order_frequencies_hz`` {order: [Hz per rpm]}. A
    harmonic-balance run-up (amplitude models) adds ``amplitude``: {``harmonic_balance``:
    true, ``mount_amplitude_m`` {order: {mount: [compression amplitude (m) per rpm]}}}.
    """
    names = config.system.mount_names
    keys = [order_key(order) for order in result.orders]
    response = np.abs(result.response)
    local = np.abs(result.local_forces)
    extra: dict[str, Any] = {}
    if result.mount_amplitude_m is not None:
        extra['amplitude'] = {'harmonic_balance': True, 'mount_amplitude_m': {
            key: {name: _floats(result.mount_amplitude_m[o, :, i])
                  for i, name in enumerate(names)} for o, key in enumerate(keys)}}
    return {
        'schema': RUNUP_SCHEMA,
        'version': __version__,
        'dof_names': list(DOF_NAMES),
        'mount_names': list(names),
        'torque_source': torque_source,
        'engine_cylinders': int(config.loads.engine.cylinders),
        'rpm': _floats(result.rpm),
        'orders': [float(order) for order in result.orders],
        'order_frequencies_hz': dict(zip(keys, _floats(
            order_frequencies_hz(result.rpm, result.orders)))),
        'response': {key: _floats(response[o]) for o, key in enumerate(keys)},
        'mount_forces_local': {key: {name: _floats(local[o, :, i])
                                     for i, name in enumerate(names)}
                               for o, key in enumerate(keys)},
        'campbell': {
            'damped_frequencies_hz': _floats(result.damped_frequency_hz),
            'crossings': [{'order': c.order, 'mode': c.mode, 'rpm': c.rpm}
                          for c in result.crossings],
        },
        **extra,
    }
