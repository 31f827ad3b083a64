"""
Fit a mount's frequency model jointly with its amplitude models to data at several amplitudes.

The data are K*(w, X) measured at a few compression amplitudes X; the model is the
describing-function stiffness
(:func:`mount_analysis.design.mount_fit.amplitude_dynamic_stiffness`)
k_a P(X) + i w c_a + Maxwell branches + N(X / delta) K_t*(w), with the Payne factor P of
``payne: [ratio_inf, x_c, exponent]`` and the dead-zone describing function N of the decoupler
half-gap delta (:mod:`mount_analysis.amplitude_models`). All rows are fitted at once by bounded
least squares on the relative complex error, from starts built in three steps:

1. the frequency model alone is fitted to the rows of the largest amplitude
   (:func:`mount_analysis.design.mount_fit.fit_mount`);
2. at every amplitude the static rate k(X) and the track's scale s(X) are fitted linearly with
   the other branches of step 1 held;
3. delta is the gap whose N(X / delta) / N(X_max / delta) matches s(X) best (a grid), and the
   Payne parameters those whose k_a P(X) matches k(X) best (a grid of x_c and exponents, k_a
   and ratio_inf linear at each).

Identifiability: Payne needs four distinct amplitudes (k_a, ratio_inf, x_c and the exponent are
seen only through k(X)), the decoupler two, and a track.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from mount_analysis.amplitude_models import dead_zone_describing_function, payne_factor
from mount_analysis.design.mount_fit import amplitude_dynamic_stiffness, fit_mount, MountData
from mount_analysis.design.mount_fit import MountFit, starting_points, unpack_parameters
from mount_analysis.mount_dynamics import branch_dynamic_stiffness
from mount_analysis.parameter_table import DECOUPLER_GAP_MAX_M, PAYNE_AMPLITUDE_M
from mount_analysis.parameter_table import PAYNE_EXPONENT

#: Distinct amplitudes the models need: a Payne model four (four unknowns seen through k(X)),
#: a decoupler two (its gap against the track's scale).
PAYNE_MIN_AMPLITUDES = 4
DECOUPLER_MIN_AMPLITUDES = 2
#: The start grids: decoupler gaps over (0, X_max), Payne corners about the measured amplitudes
#: and exponents about Kraus's 0.5-0.7; the best PAYNE_STARTS Payne candidates are refined.
GAP_GRID_POINTS = 200
CORNER_GRID_POINTS = 41
EXPONENT_GRID = (0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 5.0)
PAYNE_STARTS = 3
#: A start parameter of the frequency model is at least this share of the heuristic start of
#: :func:`mount_analysis.design.mount_fit.starting_points`: a 0 would stay 0 in the scaled fit.
START_FLOOR = 1e-6
#: The cost bound of the fit: the start of step 1 needs only a few digits, the joint fit stops
#: at these tolerances or after this many evaluations per parameter.
START_TOLERANCE = 1e-10
START_EVALUATIONS = 100
JOINT_TOLERANCE = 1e-15
JOINT_EVALUATIONS = 200


def _held_branches(fit: MountFit, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return i w c_a + the Maxwell branches, and the track's branch, of a fit at ``omega``."""
    rest = 1j * omega * fit.damping + branch_dynamic_stiffness(
        fit.maxwell_stiffness, fit.maxwell_damping, np.zeros(3), omega)
    track = fit.track if fit.track.size else np.zeros(3)
    return rest, branch_dynamic_stiffness(np.zeros(0), np.zeros(0), track, omega)


def _rate_and_scale(top: MountFit, data: MountData) -> tuple[np.ndarray, np.ndarray]:
    """Return k(X) and s(X) at every amplitude: K* - held = k(X) + s(X) K_t,top*(w), linearly."""
    rates, scales = [], []
    for amplitude in data.amplitudes:
        rows = data.at_amplitude(amplitude)
        rest, track = _held_branches(top, rows.omega)
        weight = 1.0 / np.abs(rows.stiffness)
        target = (rows.stiffness - rest) * weight
        columns = [weight + 0j] + ([track * weight] if top.track.size else [])
        matrix = np.stack([np.concatenate([c.real, c.imag]) for c in columns], axis=1)
        solution = np.linalg.lstsq(matrix, np.concatenate([target.real, target.imag]),
                                   rcond=None)[0]
        rates.append(solution[0])
        scales.append(solution[1] if top.track.size else 1.0)
    return np.array(rates), np.array(scales)


def _gap_start(amplitudes: np.ndarray, scales: np.ndarray) -> float:
    """Return the gap delta in [0, X_max) whose N(X / delta) / N(X_max / delta) fits s(X)."""
    largest = amplitudes[-1]
    gaps = np.concatenate([[0.0], np.geomspace(1e-3 * amplitudes[0], 0.999 * largest,
                                               GAP_GRID_POINTS)])
    gaps = gaps[gaps <= DECOUPLER_GAP_MAX_M]
    safe = np.where(gaps > 0.0, gaps, 1.0)[:, None]
    factor = np.where(gaps[:, None] > 0.0,
                      dead_zone_describing_function(amplitudes[None, :] / safe), 1.0)
    predicted = factor / factor[:, -1:]
    return float(gaps[np.argmin(np.sum((predicted - scales[None, :]) ** 2, axis=1))])


def _payne_starts(amplitudes: np.ndarray, rates: np.ndarray) -> list[tuple[float, np.ndarray]]:
    """Return the best (k_a, [ratio_inf, x_c, exponent]) whose k_a P(X) fits k(X)."""
    from scipy.optimize import nnls

    low, high = PAYNE_AMPLITUDE_M
    corners = np.clip(np.geomspace(amplitudes[0] / 10.0, amplitudes[-1] * 10.0,
                                   CORNER_GRID_POINTS), low, high)
    candidates = []
    for corner in corners:
        for exponent in EXPONENT_GRID:
            shape = payne_factor(amplitudes, 0.0, corner, exponent)
            (steady, soft), misfit = nnls(np.stack([np.ones_like(shape), shape], axis=1),
                                          np.maximum(rates, 0.0))
            if steady + soft > 0.0:
                candidates.append((misfit, steady + soft,
                                   np.array([steady / (steady + soft), corner, exponent])))
    candidates.sort(key=lambda candidate: candidate[0])
    return [(k_a, payne) for _, k_a, payne in candidates[:PAYNE_STARTS]]


class _JointModel:
    """The parameter vector of the joint fit: scaled frequency model, gap, Payne."""

    def __init__(self, data: MountData, maxwell: int, track: bool, payne: bool,
                 decoupler: bool, frequency_start: np.ndarray) -> None:
        self.data, self.maxwell, self.track = data, maxwell, track
        self.payne, self.decoupler = payne, decoupler
        floor = START_FLOOR * starting_points(data, maxwell, track)[0]
        self.scale = np.maximum(frequency_start, floor)
        self.largest = float(data.amplitudes[-1])
        gap_limit = min(DECOUPLER_GAP_MAX_M, self.largest) / self.largest
        corner = np.log(np.array(PAYNE_AMPLITUDE_M) / self.largest)
        lower = [0.0] * frequency_start.size + ([0.0] if decoupler else []) \
            + ([0.0, corner[0], PAYNE_EXPONENT[0]] if payne else [])
        upper = [np.inf] * frequency_start.size + ([gap_limit] if decoupler else []) \
            + ([1.0, corner[1], PAYNE_EXPONENT[1]] if payne else [])
        self.bounds = (np.array(lower), np.array(upper))

    def vector(self, gap: float, payne: np.ndarray) -> np.ndarray:
        """Return the start vector of a gap and a Payne candidate."""
        values = [np.ones(self.scale.size)]
        if self.decoupler:
            values.append([gap / self.largest])
        if self.payne:
            values.append([payne[0], np.log(payne[1] / self.largest), payne[2]])
        return np.clip(np.concatenate(values), *self.bounds)

    def parameters(self, vector: np.ndarray) -> tuple:
        """Return (k_a, c_a, k_j, c_j, track, gap, payne) of a vector."""
        count = self.scale.size
        frequency = unpack_parameters(vector[:count] * self.scale, self.maxwell, self.track)
        rest = vector[count:]
        gap = float(rest[0] * self.largest) if self.decoupler else 0.0
        payne = rest[-3:] if self.payne else np.zeros(0)
        if payne.size:
            payne = np.array([payne[0], self.largest * np.exp(payne[1]), payne[2]])
        return frequency + (gap, payne)

    def residual(self, vector: np.ndarray) -> np.ndarray:
        """Return the relative complex error at every row, real and imaginary parts."""
        model = amplitude_dynamic_stiffness(*self.parameters(vector), self.data.omega,
                                            self.data.amplitude_m)
        error = (model - self.data.stiffness) / np.abs(self.data.stiffness)
        return np.concatenate([error.real, error.imag])


def check_amplitude_fit(data: MountData, track: bool, payne: bool, decoupler: bool) -> None:
    """
    Refuse amplitude models the data cannot identify.

    Raises
    ------
    ValueError
        Payne with fewer than four distinct amplitudes, a decoupler with fewer than two or
        without a track, or data without the amplitude column.

    """
    if data.amplitude_m is None:
        raise ValueError('the amplitude models need the column amplitude_m')
    count = data.amplitudes.size
    if payne and count < PAYNE_MIN_AMPLITUDES:
        raise ValueError(f'a Payne model needs at least {PAYNE_MIN_AMPLITUDES} distinct '
                         f'amplitudes, got {count}')
    if decoupler and not track:
        raise ValueError('a decoupler needs a track to bypass')
    if decoupler and count < DECOUPLER_MIN_AMPLITUDES:
        raise ValueError(f'a decoupler needs at least {DECOUPLER_MIN_AMPLITUDES} distinct '
                         f'amplitudes, got {count}')


def fit_amplitude_mount(data: MountData, maxwell: int, track: bool, payne: bool,
                        decoupler: bool,
                        progress: Callable[[int, int], None] | None = None) -> MountFit:
    """
    Fit the frequency model and the chosen amplitude models to all rows of ``data``.

    Parameters
    ----------
    data : MountData
        K* at several amplitudes (``amplitude_m`` given).
    maxwell : int
        Number of Maxwell branches.
    track : bool
        Include an inertia track (the linear, fully engaged one).
    payne : bool
        Fit ``payne: [ratio_inf, x_c, exponent]``.
    decoupler : bool
        Fit the decoupler half-gap (needs ``track``).
    progress : callable, optional
        Called as ``progress(done, total)`` after the start of step 1 and after each joint
        least-squares run.

    Returns
    -------
    MountFit
        With ``decoupler_gap_m`` and ``payne`` (0 and empty where not fitted); the best fit over
        the starts, every parameter within the bounds the node accepts.

    Raises
    ------
    ValueError
        See :func:`check_amplitude_fit`.

    """
    from scipy.optimize import least_squares  # loaded when a fit runs, not at start-up

    check_amplitude_fit(data, track, payne, decoupler)
    amplitudes = data.amplitudes
    top = fit_mount(data.at_amplitude(amplitudes[-1]), maxwell, track,
                    tolerance=START_TOLERANCE, evaluations_per_parameter=START_EVALUATIONS)
    rates, scales = _rate_and_scale(top, data)
    gap = _gap_start(amplitudes, scales) if decoupler else 0.0
    engaged = dead_zone_describing_function(amplitudes[-1] / gap) if gap > 0.0 else 1.0
    candidates = _payne_starts(amplitudes, rates) if payne \
        else [(float(np.mean(rates)), np.zeros(0))]
    if progress is not None:
        progress(1, len(candidates) + 1)
    fits = []
    for done, (k_a, payne_values) in enumerate(candidates, start=2):
        start = np.concatenate([[k_a, top.damping], np.column_stack(
            [top.maxwell_stiffness, top.maxwell_damping]).ravel(), top.track / engaged])
        joint = _JointModel(data, maxwell, track, payne, decoupler, start)
        result = least_squares(joint.residual, joint.vector(gap, payne_values),
                               bounds=joint.bounds, method='trf', x_scale='jac',
                               ftol=JOINT_TOLERANCE, xtol=JOINT_TOLERANCE, gtol=JOINT_TOLERANCE,
                               max_nfev=JOINT_EVALUATIONS * start.size)
        fits.append((result.cost, joint.parameters(result.x)))
        if progress is not None:
            progress(done, len(candidates) + 1)
    k_a, c_a, k_j, c_j, track_values, gap, payne_values = min(fits, key=lambda f: f[0])[1]
    order = np.argsort(k_j / np.where(c_j > 0.0, c_j, np.inf))
    fit = MountFit(float(k_a), float(c_a), k_j[order], c_j[order], np.array(track_values),
                   data, 0.0, gap, payne_values)
    error = np.abs(fit.data_model() - data.stiffness) / np.abs(data.stiffness)
    return MountFit(fit.stiffness, fit.damping, fit.maxwell_stiffness, fit.maxwell_damping,
                    fit.track, data, float(np.sqrt(np.mean(error ** 2))), gap, payne_values)
