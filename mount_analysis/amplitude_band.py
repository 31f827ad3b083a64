"""
Where a verdict holds at a torque amplitude: TRA residuals and forced-response coupling.

At a torque amplitude T0 each mount's compression amplitude X_i(w) comes from the harmonic
balance (:mod:`mount_analysis.amplitude_response`), and the TRA residuals of Eqs. (30a,b) of
Park & Singh (J. Sound Vib. 313(3-5):841-857, 2008) are evaluated at each frequency with
K(w) = Re K*(w, X(w)) and C_eq(w) = Im K*(w, X(w)) / w. Beside them, the forced response's
coupling at each frequency, |Q_perp|_M / |Q_par|_M of the (describing-function) response to
the torque (:func:`mount_analysis.tra.coupling_ratio` at one frequency): the residual window
and the response window are different things, and a verdict says both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mount_analysis.amplitude_models import AmplitudeModels
from mount_analysis.amplitude_response import harmonic_balance
from mount_analysis.dynamic_analysis import BandResiduals, residuals_over_band
from mount_analysis.mount_dynamics import branch_dynamic_stiffness, dynamic_frequency_response
from mount_analysis.model import MountingSystem
from mount_analysis.tra import coupling_ratio, tra_direction


@dataclass(frozen=True)
class AmplitudeBand:
    """
    The TRA residuals and the forced-response coupling over a band at one torque amplitude.

    Attributes
    ----------
    torque_nm : float
        T0 (N m); 0: the linear model.
    residuals : BandResiduals
        Both residuals at each frequency, with K*(w, X(w)).
    forced_coupling : numpy.ndarray, shape (F,)
        |Q_perp|_M / |Q_par|_M of the response at each frequency.
    mount_amplitude_m : numpy.ndarray, shape (F, n)
        Compression amplitudes X_i(w) (m); zeros for T0 = 0.

    """

    torque_nm: float
    residuals: BandResiduals
    forced_coupling: np.ndarray
    mount_amplitude_m: np.ndarray


def flagged_runs(flags: np.ndarray) -> list[tuple[int, int]]:
    """Return the (first, last) indices of each run of True in ``flags``."""
    runs, start = [], None
    for index, flag in enumerate(flags):
        if flag and start is None:
            start = index
        if start is not None and (not flag or index == len(flags) - 1):
            runs.append((start, index if flag else index - 1))
            start = None
    return runs


def flagged_bands(frequency_hz: np.ndarray, flags: np.ndarray) -> list[list[float]]:
    """Return the [first, last] frequencies (Hz) of each run of flagged frequencies."""
    return [[float(frequency_hz[start]), float(frequency_hz[end])]
            for start, end in flagged_runs(flags)]


def forced_coupling(system: MountingSystem, response: np.ndarray) -> np.ndarray:
    """Return the coupling ratio of the response (F, 6) at each of its frequencies."""
    matrices = system.design().matrices()
    count = response.shape[0]
    mass = np.repeat(matrices.M, count, axis=0)
    direction = np.repeat(tra_direction(matrices.M, matrices.T), count, axis=0)
    return coupling_ratio(mass, direction, response[:, None, :])


def amplitude_band(system: MountingSystem, frequency_hz: np.ndarray, tolerance: float,
                   torque_nm: float = 0.0) -> AmplitudeBand:
    """
    Return the residuals and the forced coupling of a design over a band at ``torque_nm``.

    Raises
    ------
    mount_analysis.amplitude_response.HarmonicBalanceError
        Where the harmonic balance does not converge.

    """
    frequency_hz = np.asarray(frequency_hz, dtype=float)
    omega = 2.0 * np.pi * frequency_hz
    design = system.design()
    models = AmplitudeModels.of_mounts(system.mounts)
    if torque_nm and models.active:
        balance = harmonic_balance(system, omega, torque_nm)
        count = len(system.mounts)
        track = branch_dynamic_stiffness(np.zeros((count, 0)), np.zeros((count, 0)),
                                         design.track[0], omega).T
        change = models.stiffness_change(balance.mount_amplitude_m, track)
        residuals = residuals_over_band(design, frequency_hz, tolerance, change)
        response, amplitude = balance.response, balance.mount_amplitude_m
    else:
        residuals = residuals_over_band(design, frequency_hz, tolerance)
        response = dynamic_frequency_response(design, omega)[0]
        amplitude = np.zeros((frequency_hz.size, len(system.mounts)))
    return AmplitudeBand(float(torque_nm), residuals, forced_coupling(system, response),
                         amplitude)
