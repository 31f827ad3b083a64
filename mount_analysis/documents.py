"""
The versioned JSON documents shared by the CLI, the services and the recorder.

Each function returns a plain ``dict`` (JSON-ready: floats, ints, strings, lists) with a
``schema`` key such as ``mount_analysis/modes/1``. Units are SI: Hz, m, rad, N, N m.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from mount_analysis import __version__
from mount_analysis.amplitude_models import AmplitudeModels
from mount_analysis.amplitude_response import harmonic_balance
from mount_analysis.analysis import Analysis
from mount_analysis.load_documents import local_force_entries, screw_entry
from mount_analysis.modal import mode_alignment
from mount_analysis.model import DOF_NAMES
from mount_analysis.mount_dynamics import augmented_impulse_states, compression_axes
from mount_analysis.mount_dynamics import dynamic_frequency_response, dynamic_mount_wrenches
from mount_analysis.params import Configuration
from mount_analysis.response import frequency_response, impulse_response, TimeResponse
from mount_analysis.response import mount_wrench_response
from mount_analysis.static import twist_screw


def json_ready(value: Any) -> Any:
    """Return a document with NaN and infinities replaced by None (strict JSON has neither)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {key: json_ready(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(item) for item in value]
    return value


def json_text(document: Any) -> str:
    """Return a document as strict JSON text (non-finite numbers as null), one line."""
    return json.dumps(json_ready(document), allow_nan=False)


def _floats(values: Any) -> Any:
    return np.asarray(values, dtype=float).tolist()


def matrices_document(config: Configuration) -> dict[str, Any]:
    """Return ``mount_analysis/matrices/1``: M, K, C (6x6, SI) and the unit torque T."""
    matrices = config.system.matrices()
    return {'schema': 'mount_analysis/matrices/1', 'dof_names': list(DOF_NAMES),
            'M': _floats(matrices.M), 'K': _floats(matrices.K), 'C': _floats(matrices.C),
            'T': _floats(matrices.T)}


def modes_document(analysis: Analysis) -> dict[str, Any]:
    """
    Return ``mount_analysis/modes/1``: undamped and damped modes, ascending.

    An undamped mode's ``modal_damping_ratio`` is u^T C u / (2 w) (u^T M u = 1): the damping
    ratio the mode would have if C were proportional (then it equals the complex mode's).
    """
    undamped, damped = analysis.undamped, analysis.damped
    direction = analysis.tra.direction
    undamped_alignment = mode_alignment(analysis.matrices.M, undamped.shapes, direction)[0]
    damped_alignment = mode_alignment(analysis.matrices.M, damped.shapes, direction)[0]
    modal_damping = np.einsum('ir,ij,jr->r', undamped.shapes[0], analysis.matrices.C[0],
                              undamped.shapes[0])
    omega = 2.0 * np.pi * np.abs(undamped.frequency_hz[0])
    undamped_list = [
        {'frequency_hz': float(undamped.frequency_hz[0, r]),
         'modal_damping_ratio': float(modal_damping[r] / (2.0 * omega[r]))
         if omega[r] > 0.0 else None,
         'shape': _floats(undamped.shapes[0, :, r]),
         'ked_percent': _floats(undamped.ked_percent[0, :, r]),
         'dominant_dof': DOF_NAMES[int(undamped.dominant_dof[0, r])],
         'tra_alignment': float(undamped_alignment[r])}
        for r in range(6)]
    damped_list = [
        {'natural_frequency_hz': float(damped.natural_frequency_hz[0, r]),
         'damped_frequency_hz': float(damped.damped_frequency_hz[0, r]),
         'damping_ratio': float(damped.damping_ratio[0, r]),
         'shape_magnitude': _floats(np.abs(damped.shapes[0, :, r])),
         'shape_phase_deg': _floats(np.degrees(np.angle(damped.shapes[0, :, r]))),
         'complexity': float(damped.complexity[0, r]),
         'tra_alignment': float(damped_alignment[r])}
        for r in range(6)]
    return {
        'schema': 'mount_analysis/modes/1',
        'version': __version__,
        'dof_names': list(DOF_NAMES),
        'damping_model': analysis.config.system.damping_model,
        'undamped': undamped_list,
        'damped': damped_list,
        'stable': bool(damped.stable[0]),
        'nonproportionality_index': float(analysis.nonproportionality.sigma[0]),
        'nonproportionality_index_normalised': float(analysis.nonproportionality.normalised[0]),
        'warnings': list(analysis.config.warnings),
        **_dynamic_modes_entries(analysis),
    }


def _dynamic_modes_entries(analysis: Analysis) -> dict[str, Any]:
    """Return the extra modes keys of frequency-dependent mounts (none without them)."""
    if analysis.internal_modes is None:
        return {}
    internal = [{'label': mode.label, 'natural_frequency_hz': mode.natural_frequency_hz,
                 'damped_frequency_hz': float(mode.pole.imag / (2.0 * np.pi)),
                 'damping_ratio': mode.damping_ratio,
                 'body_energy_fraction': mode.body_energy_fraction}
                for mode in analysis.internal_modes]
    return {'evaluation_hz': float(analysis.config.settings.evaluation_hz),
            'internal_modes': internal, 'augmented_stable': bool(analysis.stable)}


def tra_document(analysis: Analysis) -> dict[str, Any]:
    """
    Return ``mount_analysis/tra/1``: the TRA direction and the decoupling status.

    Beside the TRA, ``etra_axis`` is the elastic torque roll axis (the unit rotation part of
    ``static_deflection`` = K^-1 T, m and rad per N m), ``tra_axis`` the unit rotation part of
    q_TRA and ``tra_etra_angle_deg`` the angle between the two axes. ``etra_screw`` is the
    screw of that static twist (:func:`mount_analysis.static.twist_screw`): its axis
    ``direction``, the ``point`` of the axis nearest the CG (m), its ``distance_m`` from the
    CG and the ``pitch_m_per_rad``. With frequency- or amplitude-dependent mounts ``holds``
    says where the verdict holds (:class:`mount_analysis.verdict_scope.VerdictScope`).
    """
    status = analysis.tra
    settings = analysis.config.settings
    return {
        'schema': 'mount_analysis/tra/1',
        'version': __version__,
        'dof_names': list(DOF_NAMES),
        'tra_direction': _floats(status.direction[0]),
        'stiffness_residual': float(status.stiffness_residual[0]),
        'damping_residual': float(status.damping_residual[0]),
        'lambda_k': float(status.lambda_k[0]),
        'lambda_c': float(status.lambda_c[0]),
        'tra_mode_index': int(status.mode_index[0]),
        'tra_mode_alignment': float(status.mode_alignment[0]),
        'frf_coupling_ratio': float(status.coupling_ratio[0]),
        'decoupled': bool(status.decoupled[0]),
        'tolerance': float(settings.tolerance),
        'damping_model': analysis.config.system.damping_model,
        'band_hz': _floats(settings.band_hz),
        **({} if analysis.internal_modes is None
           else {'evaluation_hz': float(settings.evaluation_hz)}),
        'tra_axis': _floats(status.elastic.tra_axis[0]),
        'etra_axis': _floats(status.elastic.axis[0]),
        'static_deflection': _floats(status.elastic.deflection[0]),
        'tra_etra_angle_deg': float(status.elastic.angle_deg[0]),
        'etra_screw': screw_entry(twist_screw(status.elastic.deflection)),
        **({} if analysis.scope is None else {'holds': analysis.scope.entry()}),
    }


def frf_document(config: Configuration, frequency_hz: np.ndarray) -> dict[str, Any]:
    """
    Return ``mount_analysis/frf/1``: response to a unit torque about the torque axis.

    ``real``/``imag`` hold Q (m, rad per N m) per frequency; ``mount_force_magnitude`` the
    magnitude of each mount's force into the chassis (N per N m, body x, y, z);
    ``mount_force_local`` the same force along the mount's own p, q, r axes (Theta_i^T F_i:
    ``real``, ``imag`` and ``magnitude`` per frequency).
    """
    design = config.system.design()
    matrices = design.matrices()
    omega = 2.0 * np.pi * np.asarray(frequency_hz, dtype=float)
    if design.has_internal_states:  # each mount's exact K*(w)
        response = dynamic_frequency_response(design, omega)
        wrenches = dynamic_mount_wrenches(design, response, omega)
    else:
        response = frequency_response(matrices.M, matrices.K, matrices.C, matrices.T, omega)
        wrenches = mount_wrench_response(design.mount_stiffness_matrices(),
                                         design.mount_damping_matrices(), response, omega)
    return {
        'schema': 'mount_analysis/frf/1',
        'dof_names': list(DOF_NAMES),
        'frequency_hz': _floats(frequency_hz),
        'real': _floats(response[0].real),
        'imag': _floats(response[0].imag),
        'mount_force_magnitude': {
            name: _floats(np.abs(wrenches[0, :, i, :3]))
            for i, name in enumerate(design.mount_names)},
        'mount_force_local': local_force_entries(design, wrenches[0]),
    }


def impulse_document(config: Configuration, duration: float, dt: float) -> dict[str, Any]:
    """
    Return ``mount_analysis/impulse/1``: response to a 1 N m s torque impulse.

    ``q`` holds the response per sample (m, rad); ``mount_force_local`` per mount the force it
    puts into the chassis along its own p, q, r axes (``value`` [[p, q, r] per sample], N),
    the Maxwell and inertia-track branches included.
    """
    design = config.system.design()
    if design.has_internal_states:
        states, model = augmented_impulse_states(design, duration, dt)
        response = TimeResponse(dt * np.arange(states.shape[0]), states[:, :6], states[:, 6:12])
        wrenches = (states @ model.mount_map.T).reshape(states.shape[0], -1, 6)
    else:
        response = impulse_response(config.system.matrices(), duration, dt)
        wrenches = np.einsum('mij,tj->tmi', design.mount_stiffness_matrices()[0], response.q) \
            + np.einsum('mij,tj->tmi', design.mount_damping_matrices()[0], response.velocity)
    return {'schema': 'mount_analysis/impulse/1', 'dof_names': list(DOF_NAMES),
            'impulse_n_m_s': 1.0, 't': _floats(response.t), 'q': _floats(response.q),
            'mount_force_local': local_force_entries(design, wrenches)}


def amplitude_frf_document(config: Configuration, frequency_hz: np.ndarray,
                           torque_nm: float = 0.0) -> dict[str, Any]:
    """
    Return ``mount_analysis/frf/1`` at a torque amplitude (0: the linear document itself).

    At T0 > 0 ``real``/``imag``, ``mount_force_magnitude`` and ``mount_force_local`` hold the
    describing-function response per unit torque (Q / T0) and the key ``amplitude`` is added:
    ``torque_nm``, ``iterations`` and ``max_residual`` of the fixed point and each mount's
    compression amplitude ``mount_amplitude_m`` (m) per frequency. Without amplitude models the
    response is the linear one, exactly.
    """
    document = frf_document(config, frequency_hz)
    if not torque_nm:
        return document
    system = config.system
    omega = 2.0 * np.pi * np.asarray(frequency_hz, dtype=float)
    names = system.mount_names
    if AmplitudeModels.of_mounts(system.mounts).active:
        balance = harmonic_balance(system, omega, torque_nm)
        document.update({
            'real': _floats(balance.response.real), 'imag': _floats(balance.response.imag),
            'mount_force_magnitude': {name: _floats(np.abs(balance.wrenches[:, i, :3]))
                                      for i, name in enumerate(names)},
            'mount_force_local': local_force_entries(system.design(), balance.wrenches)})
        amplitude, iterations = balance.mount_amplitude_m, balance.iterations.tolist()
        residual = float(balance.residual.max(initial=0.0))
    else:
        response = np.asarray(document['real']) + 1j * np.asarray(document['imag'])
        amplitude = torque_nm * np.abs(response @ compression_axes(system.design())[0].T)
        iterations, residual = [0] * omega.size, 0.0
    document['amplitude'] = {
        'torque_nm': float(torque_nm), 'iterations': iterations, 'max_residual': residual,
        'mount_amplitude_m': {name: _floats(amplitude[:, i]) for i, name in enumerate(names)}}
    return document
