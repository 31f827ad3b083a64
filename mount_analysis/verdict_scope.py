"""
Where a TRA verdict holds: the frequency, the amplitude and the decoupled bands behind it.

With constant linear mounts the TRA residuals of Eqs. (30a,b) of Park & Singh (J. Sound Vib.
313(3-5):841-857, 2008) do not depend on frequency or amplitude, and a verdict holds
everywhere. With frequency-dependent mounts (Maxwell branches, an inertia track) the verdict is
taken at ``analysis.evaluation_hz`` and holds in a band around it, if at all; with
amplitude-dependent mounts (a decoupler, Payne softening) at one amplitude: linear, or
linearised at ``simulation.operating_amplitude_m`` when that is set. The scope of a
verdict states both and, over the analysis band at the torque amplitude
``analysis.torque_amplitude_nm`` (0: linear), the bands where both residuals are below the
tolerance and those where the forced response's coupling is
(:func:`mount_analysis.amplitude_band.amplitude_band`): the residual window and the response
window are different things.

The band is sampled at :data:`SCOPE_POINTS` log-spaced frequencies (and ``evaluation_hz``);
each band edge is then narrowed between the two samples around it, all edges at once, by
:data:`EDGE_PASSES` passes of :data:`EDGE_SUBDIVISIONS` samples: to 1 / 256 of the sample
spacing (0.01 % of the frequency over 200 samples of 1-80 Hz).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from mount_analysis.amplitude_band import amplitude_band, flagged_runs
from mount_analysis.amplitude_models import AmplitudeModels
from mount_analysis.amplitude_response import HarmonicBalanceError
from mount_analysis.model import MountingSystem
from mount_analysis.operating_point import operating_amplitude, operating_system
from mount_analysis.params import Configuration

SCOPE_POINTS = 200
EDGE_SUBDIVISIONS = 15
EDGE_PASSES = 2


@dataclass(frozen=True)
class VerdictScope:
    """
    Where a verdict holds.

    Attributes
    ----------
    evaluation_hz : float or None
        The frequency the verdict's residuals are evaluated at (Hz); None when the mounts do
        not depend on frequency.
    torque_amplitude_nm : float
        ``analysis.torque_amplitude_nm`` (N m); 0: linear.
    linear : bool
        The bands are those of the linear mounts: at 0 N m, or without amplitude models (the
        amplitude then changes nothing), and no operating amplitude.
    band_hz : tuple of float
        The analysis band searched (Hz).
    points : int
        Frequencies sampled before the edges are refined.
    residual_decoupled_bands_hz, forced_decoupled_bands_hz : list of [float, float] or None
        [first, last] frequency (Hz) of each band where both residuals, and where the forced
        response's coupling ratio, are below the tolerance; None when the harmonic balance
        fails (``failure`` says where).
    failure : str
        Empty, or why the bands at the torque amplitude could not be computed.
    operating_amplitude_m : float
        ``simulation.operating_amplitude_m`` (m): the verdict and the bands are those of the
        model linearised at that compression amplitude
        (:func:`mount_analysis.operating_point.operating_system`); 0: none.

    """

    evaluation_hz: float | None
    torque_amplitude_nm: float
    linear: bool
    band_hz: tuple[float, float]
    points: int
    residual_decoupled_bands_hz: list[list[float]] | None
    forced_decoupled_bands_hz: list[list[float]] | None
    failure: str = ''
    operating_amplitude_m: float = 0.0

    def entry(self) -> dict[str, Any]:
        """Return the scope as the ``holds`` entry of ``mount_analysis/tra/1``."""
        entry = {'evaluation_hz': self.evaluation_hz,
                 'torque_amplitude_nm': self.torque_amplitude_nm,
                 'linear': self.linear,
                 'band_hz': [float(f) for f in self.band_hz], 'points': self.points,
                 'residual_decoupled_bands_hz': self.residual_decoupled_bands_hz,
                 'forced_decoupled_bands_hz': self.forced_decoupled_bands_hz}
        if self.failure:
            entry['failure'] = self.failure
        if self.operating_amplitude_m:
            entry['operating_amplitude_m'] = self.operating_amplitude_m
        return entry


def depends_on_frequency_or_amplitude(system: MountingSystem) -> bool:
    """Return whether any mount has internal states or an amplitude model."""
    return system.design().has_internal_states or AmplitudeModels.of_mounts(system.mounts).active


def _flags(system: MountingSystem, frequency_hz: np.ndarray, tolerance: float,
           torque_nm: float) -> np.ndarray:
    """Return (2, F): both residuals below the tolerance; the forced coupling below it."""
    band = amplitude_band(system, frequency_hz, tolerance, torque_nm)
    return np.array([band.residuals.decoupled, band.forced_coupling < tolerance])


def _refined_edges(system: MountingSystem, inside: np.ndarray, outside: np.ndarray,
                   criterion: np.ndarray, tolerance: float, torque_nm: float) -> np.ndarray:
    """
    Return the flagged end of each edge interval, narrowed :data:`EDGE_PASSES` times.

    Each pass samples :data:`EDGE_SUBDIVISIONS` log-spaced frequencies inside every interval
    (all edges in one evaluation) and keeps the two around the first unflagged one.
    """
    inside, outside = inside.astype(float), outside.astype(float)
    share = np.arange(EDGE_SUBDIVISIONS + 2) / (EDGE_SUBDIVISIONS + 1)
    rows = np.arange(inside.size)
    for _ in range(EDGE_PASSES):
        points = inside[:, None] ** (1.0 - share) * outside[:, None] ** share
        inner = points[:, 1:-1]
        flagged = _flags(system, inner.reshape(-1), tolerance, torque_nm)[
            np.repeat(criterion, EDGE_SUBDIVISIONS), np.arange(inner.size)]
        flagged = np.concatenate([np.ones((inside.size, 1), dtype=bool),
                                  flagged.reshape(inner.shape),
                                  np.zeros((inside.size, 1), dtype=bool)], axis=1)
        first_out = np.argmax(~flagged, axis=1)
        inside, outside = points[rows, first_out - 1], points[rows, first_out]
    return inside


def scoped_bands(system: MountingSystem, frequency_hz: np.ndarray, tolerance: float,
                 torque_nm: float) -> tuple[list[list[float]], list[list[float]]]:
    """
    Return the residual and the forced-response decoupled bands, edges refined.

    Parameters
    ----------
    system : MountingSystem
        The design and its amplitude models.
    frequency_hz : numpy.ndarray, shape (F,)
        The samples, ascending (Hz).
    tolerance : float
        The decoupling tolerance of both residuals and of the coupling ratio.
    torque_nm : float
        Torque amplitude (N m); 0: linear.

    Raises
    ------
    mount_analysis.amplitude_response.HarmonicBalanceError
        Where the harmonic balance does not converge.

    """
    flags = _flags(system, frequency_hz, tolerance, torque_nm)
    change = np.argwhere(flags[:, 1:] != flags[:, :-1])  # rows (criterion, i): i -> i + 1
    criterion, index = change[:, 0], change[:, 1]
    first_in = flags[criterion, index]
    inside = np.where(first_in, frequency_hz[index], frequency_hz[index + 1])
    outside = np.where(first_in, frequency_hz[index + 1], frequency_hz[index])
    edges = _refined_edges(system, inside, outside, criterion, tolerance, torque_nm) \
        if change.size else np.zeros(0)
    refined = {(int(c), int(i)): float(e) for c, i, e in zip(criterion, index, edges)}
    last = frequency_hz.size - 1

    def bands(row: int) -> list[list[float]]:
        return [[refined[(row, start - 1)] if start > 0 else float(frequency_hz[0]),
                 refined[(row, end)] if end < last else float(frequency_hz[-1])]
                for start, end in flagged_runs(flags[row])]

    return bands(0), bands(1)


def verdict_scope(config: Configuration) -> VerdictScope | None:
    """
    Return where the TRA verdict of a configuration holds; None for constant linear mounts.

    The bands are those of ``analysis.band_hz`` at ``analysis.torque_amplitude_nm``, of the
    model the verdict is taken on (linearised at ``simulation.operating_amplitude_m`` when that
    is set); a harmonic balance that does not converge leaves them None and says why in
    ``failure``.
    """
    settings = config.settings
    if not depends_on_frequency_or_amplitude(config.system):
        return None
    operating = operating_amplitude(config)
    system = operating_system(config)
    dynamic = system.design().has_internal_states
    low, high = (float(f) for f in settings.band_hz)
    frequency = np.geomspace(low, high, SCOPE_POINTS)
    evaluation = float(settings.evaluation_hz) if dynamic else None
    if evaluation is not None and low < evaluation < high:
        frequency = np.union1d(frequency, [evaluation])
    torque = float(settings.torque_amplitude_nm)
    linear = not operating and not (torque and AmplitudeModels.of_mounts(system.mounts).active)
    try:
        residual, forced = scoped_bands(system, frequency, float(settings.tolerance), torque)
    except HarmonicBalanceError as error:
        return VerdictScope(evaluation, torque, linear, (low, high), SCOPE_POINTS, None, None,
                            f'torque amplitude {torque:g} N m: {error}', operating)
    return VerdictScope(evaluation, torque, linear, (low, high), SCOPE_POINTS, residual,
                        forced, operating_amplitude_m=operating)
