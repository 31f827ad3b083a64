"""
Engine run-ups: the steady-state response to each engine order at each engine speed.

At engine speed n (rpm) order k excites the body at w = 2 pi k n / 60 with the generalised
force of :mod:`mount_analysis.engine_orders`: Q = H(w) F_k(n), with H(w) the exact FRF (each
mount's K*(w) included when a mount has Maxwell or inertia-track branches). Every (order,
speed) pair is one frequency point of one batched solve.

With amplitude-dependent mounts (a decoupler, Payne softening:
:mod:`mount_analysis.amplitude_models`) each (order, speed) pair is solved by the harmonic
balance of :mod:`mount_analysis.amplitude_response` at its own force, so the torque amplitude
of each order at each speed (the torque map's) sets the mounts' compression amplitudes, and
with them their stiffness, at that point.

The Campbell diagram sets the damped natural frequencies against the order lines
f = k n / 60: order k crosses a mode of damped frequency f_d at n = 60 f_d / k.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from mount_analysis.amplitude_models import AmplitudeModels
from mount_analysis.amplitude_response import harmonic_balance
from mount_analysis.dynamic_analysis import augmented_modes
from mount_analysis.engine_orders import EngineGeometry, shaking_amplitude
from mount_analysis.modal import complex_modes
from mount_analysis.model import DesignArrays, MountingSystem
from mount_analysis.mount_axes import local_force_maps, local_forces
from mount_analysis.mount_dynamics import dynamic_frequency_response, dynamic_mount_wrenches
from mount_analysis.response import frequency_response

SECONDS_PER_MINUTE = 60.0


@dataclass(frozen=True)
class Crossing:
    """An order line crossing a damped natural frequency: order, mode (1-based) and rpm."""

    order: float
    mode: int
    rpm: float


@dataclass(frozen=True)
class RunUp:
    """
    The run-up of one design over R engine speeds and O orders.

    Attributes
    ----------
    rpm : numpy.ndarray, shape (R,)
    orders : tuple of float
    force : numpy.ndarray, shape (O, R, 6), complex
        Generalised force of each order at each speed.
    response : numpy.ndarray, shape (O, R, 6), complex
        Steady-state response Q (m, rad).
    local_forces : numpy.ndarray, shape (O, R, n, 3), complex
        Each mount's force into the chassis along its p, q, r axes (N).
    damped_frequency_hz : numpy.ndarray, shape (6,)
        Damped natural frequencies of the body modes, ascending.
    crossings : tuple of Crossing
    mount_amplitude_m : numpy.ndarray, shape (O, R, n), or None
        Each mount's compression amplitude (m) of the harmonic balance; None without
        amplitude models (the linear run-up).

    """

    rpm: np.ndarray
    orders: tuple[float, ...]
    force: np.ndarray
    response: np.ndarray
    local_forces: np.ndarray
    damped_frequency_hz: np.ndarray
    crossings: tuple[Crossing, ...]
    mount_amplitude_m: np.ndarray | None = None


def order_frequencies_hz(rpm: np.ndarray, orders: Sequence[float]) -> np.ndarray:
    """Return the excitation frequency k n / 60 of each order at each speed, shape (O, R)."""
    return np.asarray(orders, dtype=float)[:, None] * np.asarray(rpm, dtype=float)[None] \
        / SECONDS_PER_MINUTE


def order_forces(design: DesignArrays, engine: EngineGeometry, rpm: np.ndarray,
                 orders: Sequence[float], torque_amplitude: np.ndarray) -> np.ndarray:
    """
    Return the generalised force of each order at each speed, shape (O, R, 6), complex.

    Parameters
    ----------
    design : DesignArrays
        Design 0 gives the torque axis (the crank axis).
    engine : EngineGeometry
        Reciprocating masses and crank (no cylinders: torque only).
    rpm : numpy.ndarray, shape (R,)
        Engine speeds (rpm).
    orders : sequence of float, length O
        Engine orders.
    torque_amplitude : numpy.ndarray, shape (O, R)
        Crank-torque amplitude of each order at each speed (N m).

    """
    axis = design.torque_axis[0]
    crank_speed2 = (2.0 * np.pi * np.asarray(rpm, dtype=float) / SECONDS_PER_MINUTE) ** 2
    torque = design.torque_vector()[0]
    forces = np.asarray(torque_amplitude, dtype=float)[..., None] * torque
    shaking = np.array([shaking_amplitude(engine, axis, order) for order in orders])
    return forces + crank_speed2[None, :, None] * shaking.reshape(len(orders), 1, 6)


def damped_frequencies_hz(design: DesignArrays) -> np.ndarray:
    """Return the damped frequencies of design 0's six body modes (Hz), ascending."""
    if design.has_internal_states:
        modes = augmented_modes(design)[0]
    else:
        matrices = design.matrices()
        modes = complex_modes(matrices.M, matrices.K, matrices.C)
    return np.sort(modes.damped_frequency_hz[0])


def campbell_crossings(damped_frequency_hz: np.ndarray, orders: Sequence[float],
                       rpm_low: float, rpm_high: float) -> tuple[Crossing, ...]:
    """Return where each order line crosses each mode within [rpm_low, rpm_high] (by order)."""
    crossings = []
    for order in orders:
        for mode, frequency in enumerate(damped_frequency_hz, start=1):
            rpm = SECONDS_PER_MINUTE * float(frequency) / order
            if frequency > 0.0 and rpm_low <= rpm <= rpm_high:
                crossings.append(Crossing(float(order), mode, rpm))
    return tuple(crossings)


def run_up(design: DesignArrays, rpm: np.ndarray, orders: Sequence[float],
           force: np.ndarray, damped_frequency_hz: np.ndarray,
           system: MountingSystem | None = None) -> RunUp:
    """
    Return the run-up of design 0: response and mount forces at every order and speed.

    Parameters
    ----------
    design : DesignArrays
        A batch of one design.
    rpm : numpy.ndarray, shape (R,)
        Engine speeds (rpm, positive).
    orders : sequence of float, length O
        Engine orders.
    force : numpy.ndarray, shape (O, R, 6), complex
        Generalised force of each order at each speed (:func:`order_forces`).
    damped_frequency_hz : numpy.ndarray, shape (6,)
        Damped natural frequencies of the body modes (for the Campbell crossings).
    system : MountingSystem, optional
        The design's system (``design`` is its :meth:`MountingSystem.design`): when a mount
        has an amplitude model, the harmonic balance at each pair's force.

    Returns
    -------
    RunUp

    Raises
    ------
    mount_analysis.amplitude_response.HarmonicBalanceError
        Naming the excitation frequencies where the harmonic balance does not converge.

    """
    rpm = np.asarray(rpm, dtype=float)
    count = len(orders)
    omega = 2.0 * np.pi * order_frequencies_hz(rpm, orders).reshape(-1)
    flat_force = force.reshape(1, -1, 6)
    amplitude = None
    if system is not None and AmplitudeModels.of_mounts(system.mounts).active:
        balance = harmonic_balance(system, omega, 1.0, flat_force[0])
        response = balance.response[None]
        local = local_forces(design, balance.wrenches[None])[0]
        amplitude = balance.mount_amplitude_m.reshape(count, rpm.size, -1)
    elif design.has_internal_states:
        response = dynamic_frequency_response(design, omega, flat_force)
        local = local_forces(design, dynamic_mount_wrenches(design, response, omega))[0]
    else:
        matrices = design.matrices()
        response = frequency_response(matrices.M, matrices.K, matrices.C, flat_force, omega)
        spring, damper = (rows[0] for rows in local_force_maps(design))
        local = (response[0] @ spring.T + 1j * omega[:, None] * (response[0] @ damper.T)
                 ).reshape(omega.size, -1, 3)
    frequencies = np.sort(np.asarray(damped_frequency_hz, dtype=float))
    shape = (count, rpm.size)
    return RunUp(rpm, tuple(float(o) for o in orders), force, response[0].reshape(shape + (6,)),
                 local.reshape(shape + local.shape[1:]), frequencies,
                 campbell_crossings(frequencies, orders, float(rpm.min()), float(rpm.max())),
                 amplitude)
