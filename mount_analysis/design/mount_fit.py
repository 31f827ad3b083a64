"""
Fit a mount's axial branches to measured dynamic stiffness (magnitude and loss angle).

The model is K*(w) = k_a + i w c_a + N Maxwell branches (+ an inertia track) of
:mod:`mount_analysis.mount_dynamics`. Every parameter is bounded below by 0, so any fit is
passive. The residual of a point is (K*_model - K*_data) / |K*_data| (real and imaginary
parts), so every frequency weighs the same whatever the stiffness level; a few starting points
are tried (branch time constants spread over the band, the track tuned near the loss-angle
peak) and the best kept.

Data measured at several compression amplitudes X (the column ``amplitude_m``) are fitted by
:mod:`mount_analysis.design.amplitude_fit` with the amplitude models of
:mod:`mount_analysis.amplitude_models` (K*(w, X) of :func:`amplitude_dynamic_stiffness`).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
import io
from pathlib import Path
from typing import Sequence

import numpy as np

from mount_analysis.amplitude_models import AmplitudeModels
from mount_analysis.mount_dynamics import axial_dynamic_stiffness, branch_dynamic_stiffness
from mount_analysis.parameter_files import read_text_file
from mount_analysis.parameter_specs import ParameterError

COLUMNS = ('frequency_hz', 'stiffness_n_per_m', 'loss_angle_deg')
#: The columns of data measured at several amplitudes: X is the compression amplitude (m, zero
#: to peak of the sinusoidal compression along the mount's axis) of each row.
AMPLITUDE_COLUMNS = ('frequency_hz', 'amplitude_m', 'stiffness_n_per_m', 'loss_angle_deg')
TWO_PI = 2.0 * np.pi
#: Largest frequency (Hz) and dynamic stiffness magnitude (N/m) a data row may hold: far
#: beyond any engine mount, small enough that the fit's arithmetic stays finite.
MAX_FREQUENCY_HZ = 1e5
MAX_STIFFNESS_N_PER_M = 1e12
#: Longest cell of a data file (characters): a number needs far fewer.
MAX_CELL_CHARS = 64
#: The cost bound of a fit: at most this many data rows, at most MAX_AMPLITUDES distinct
#: amplitudes, each with at least MIN_ROWS_PER_AMPLITUDE rows, every amplitude at most
#: MAX_AMPLITUDE_M (the largest Payne corner amplitude the parameters accept).
MAX_DATA_ROWS = 4000
MAX_AMPLITUDES = 16
MIN_ROWS_PER_AMPLITUDE = 3
MAX_AMPLITUDE_M = 0.1


class MountDataError(ValueError):
    """A mount data file that cannot be read (wrong columns, non-numbers, too few points)."""


@dataclass(frozen=True)
class MountData:
    """
    Measured dynamic stiffness of a mount along its compression axis.

    Attributes
    ----------
    frequency_hz : numpy.ndarray, shape (D,)
    stiffness : numpy.ndarray, shape (D,), complex
        K* = |K*| exp(i loss angle) (N/m).
    amplitude_m : numpy.ndarray, shape (D,), optional
        Compression amplitude X of each row (m); None: data at one amplitude, not given.

    """

    frequency_hz: np.ndarray
    stiffness: np.ndarray
    amplitude_m: np.ndarray | None = None

    @property
    def omega(self) -> np.ndarray:
        """Return the angular frequencies (rad/s)."""
        return TWO_PI * self.frequency_hz

    @property
    def amplitudes(self) -> np.ndarray:
        """Return the distinct amplitudes X (m), ascending; empty without the column."""
        return np.zeros(0) if self.amplitude_m is None else np.unique(self.amplitude_m)

    def at_amplitude(self, amplitude: float) -> 'MountData':
        """Return the rows measured at the amplitude ``amplitude`` (m)."""
        rows = self.amplitude_m == amplitude
        return MountData(self.frequency_hz[rows], self.stiffness[rows], self.amplitude_m[rows])


def _row_values(row: Sequence[str], line: int, source: str, count: int) -> list[float]:
    """Return the ``count`` numbers of a data row."""
    if len(row) != count:
        raise MountDataError(f'{source}: line {line}: expected {count} values, got '
                             f'{len(row)}')
    if any(len(cell) > MAX_CELL_CHARS for cell in row):
        raise MountDataError(f'{source}: line {line}: a value longer than {MAX_CELL_CHARS} '
                             'characters')
    try:
        return [float(cell) for cell in row]
    except ValueError:
        raise MountDataError(f'{source}: line {line}: not a number in {row!r}') from None


def _amplitude_column(amplitude: np.ndarray, source: str) -> np.ndarray:
    """Check the amplitudes of the rows: positive, bounded, few, each with enough rows."""
    if not (np.all(np.isfinite(amplitude)) and np.all(amplitude > 0.0)):
        raise MountDataError(f'{source}: amplitudes must be positive and finite (m)')
    if np.any(amplitude > MAX_AMPLITUDE_M):
        raise MountDataError(f'{source}: amplitudes are at most {MAX_AMPLITUDE_M:g} m '
                             '(compression amplitude in metres, not millimetres?)')
    values, counts = np.unique(amplitude, return_counts=True)
    if values.size > MAX_AMPLITUDES:
        raise MountDataError(f'{source}: at most {MAX_AMPLITUDES} distinct amplitudes, got '
                             f'{values.size}')
    if np.any(counts < MIN_ROWS_PER_AMPLITUDE):
        raise MountDataError(f'{source}: amplitude {values[np.argmin(counts)]:g} m has '
                             f'{counts.min()} rows; each amplitude needs at least '
                             f'{MIN_ROWS_PER_AMPLITUDE}')
    return amplitude


def parse_mount_csv(text: str, source: str = '<string>') -> MountData:
    """
    Read ``frequency_hz, stiffness_n_per_m, loss_angle_deg`` rows (with that header).

    With the header ``frequency_hz, amplitude_m, stiffness_n_per_m, loss_angle_deg`` each row
    also gives its compression amplitude X (m).

    Raises
    ------
    MountDataError
        When the header is not those columns, a value is not a positive finite number (the
        loss angle may be any finite number of degrees in [0, 90)), fewer than 3 rows or more
        than ``MAX_DATA_ROWS``, or the amplitudes break the bounds of :func:`_amplitude_column`.

    """
    try:
        rows = [row for row in csv.reader(io.StringIO(text))
                if row and not row[0].startswith('#')]
    except csv.Error as error:
        raise MountDataError(f'{source}: not a CSV file: {error}') from None
    if not rows:
        raise MountDataError(f'{source}: empty; expected the columns {", ".join(COLUMNS)}')
    header = tuple(cell.strip().lower() for cell in rows[0])
    if header not in (COLUMNS, AMPLITUDE_COLUMNS):
        raise MountDataError(f'{source}: bad columns {", ".join(header) or "(none)"}; '
                             f'expected {", ".join(COLUMNS)} (or {", ".join(AMPLITUDE_COLUMNS)})')
    if len(rows) - 1 > MAX_DATA_ROWS:
        raise MountDataError(f'{source}: at most {MAX_DATA_ROWS} data rows, got {len(rows) - 1}')
    values = np.array([_row_values(row, i + 2, source, len(header))
                       for i, row in enumerate(rows[1:])]).reshape(-1, len(header))
    if values.shape[0] < 3:
        raise MountDataError(f'{source}: needs at least 3 data rows, got {values.shape[0]}')
    frequency, magnitude, angle = values[:, 0], values[:, -2], values[:, -1]
    measured = values[:, [0, -2, -1]]
    if not (np.all(np.isfinite(measured)) and np.all(frequency > 0) and np.all(magnitude > 0)):
        raise MountDataError(f'{source}: frequencies and stiffness must be positive and finite')
    if np.any(frequency > MAX_FREQUENCY_HZ) or np.any(magnitude > MAX_STIFFNESS_N_PER_M):
        raise MountDataError(f'{source}: frequencies are at most {MAX_FREQUENCY_HZ:g} Hz and '
                             f'stiffness at most {MAX_STIFFNESS_N_PER_M:g} N/m')
    if np.any((angle < 0.0) | (angle >= 90.0)):
        raise MountDataError(f'{source}: a passive loss angle is in [0, 90) deg')
    amplitude = _amplitude_column(values[:, 1], source) if header == AMPLITUDE_COLUMNS else None
    return MountData(frequency, magnitude * np.exp(1j * np.radians(angle)), amplitude)


def read_mount_csv(path: str | Path) -> MountData:
    """Read a mount data file (see :func:`parse_mount_csv`)."""
    try:
        text = read_text_file(path)
    except ParameterError as error:
        raise MountDataError(str(error)) from None
    return parse_mount_csv(text, str(path))


def mount_csv_text(frequency_hz: np.ndarray, stiffness: np.ndarray,
                   amplitude_m: np.ndarray | None = None) -> str:
    """Return the CSV text of dynamic-stiffness curves (the format of :func:`parse_mount_csv`)."""
    if amplitude_m is None:
        lines = [','.join(COLUMNS)]
        for f, k in zip(frequency_hz, stiffness):
            lines.append(f'{f:.6g},{abs(k):.10g},{np.degrees(np.angle(k)):.10g}')
        return '\n'.join(lines) + '\n'
    lines = [','.join(AMPLITUDE_COLUMNS)]
    for f, x, k in zip(frequency_hz, amplitude_m, stiffness):
        lines.append(f'{f:.10g},{x:.6g},{abs(k):.10g},{np.degrees(np.angle(k)):.10g}')
    return '\n'.join(lines) + '\n'


def amplitude_dynamic_stiffness(stiffness: float, damping: float, maxwell_stiffness,
                                maxwell_damping, track, decoupler_gap_m: float, payne,
                                omega: np.ndarray, amplitude: np.ndarray) -> np.ndarray:
    """
    Return a mount's describing-function K*(w, X) along its compression axis.

    Parameters
    ----------
    stiffness, damping, maxwell_stiffness, maxwell_damping, track
        The frequency model, as :func:`mount_analysis.mount_dynamics.axial_dynamic_stiffness`
        takes it (``track`` the linear, fully engaged one).
    decoupler_gap_m : float
        Decoupler half-gap delta (m); 0: none.
    payne : array_like, shape (3,) or (0,)
        [ratio_inf, x_c (m), exponent] or empty.
    omega, amplitude : numpy.ndarray, shape (F,)
        Angular frequency (rad/s) and compression amplitude X (m) of each point.

    Returns
    -------
    numpy.ndarray, shape (F,), complex
        K*(w) changed by :meth:`mount_analysis.amplitude_models.AmplitudeModels.stiffness_change`.

    """
    omega = np.asarray(omega, dtype=float)
    track = np.asarray(track, dtype=float)
    linear = axial_dynamic_stiffness(stiffness, damping, maxwell_stiffness, maxwell_damping,
                                     track, omega)
    payne = np.asarray(payne, dtype=float)
    models = AmplitudeModels(np.array([float(decoupler_gap_m)]),
                             (payne if payne.size else np.ones(3)).reshape(1, 3),
                             np.array([float(stiffness)]))
    branch = branch_dynamic_stiffness(np.zeros(0), np.zeros(0),
                                      track if track.size else np.zeros(3), omega)
    change = models.stiffness_change(np.asarray(amplitude, dtype=float)[:, None],
                                     branch[:, None])[:, 0]
    return linear + change


@dataclass(frozen=True)
class MountFit:
    """
    Fitted branch parameters of one mount.

    Attributes
    ----------
    stiffness, damping : float
        k_a (N/m) and c_a (N s/m); with a Payne model k_a is the small-amplitude rate.
    maxwell_stiffness, maxwell_damping : numpy.ndarray, shape (N,)
        Maxwell branches, ordered by relaxation frequency k_j / c_j.
    track : numpy.ndarray, shape (3,) or (0,)
        [k_t, c_t, m_t] or empty (with a decoupler: the track fully engaged).
    data : MountData
    rms_error : float
        Root mean square of the relative complex error |K*_model - K*_data| / |K*_data|.
    decoupler_gap_m : float
        Fitted decoupler half-gap (m); 0: none (the default, and data at one amplitude).
    payne : numpy.ndarray, shape (3,) or (0,)
        Fitted [ratio_inf, x_c (m), exponent]; empty: none.

    """

    stiffness: float
    damping: float
    maxwell_stiffness: np.ndarray
    maxwell_damping: np.ndarray
    track: np.ndarray
    data: MountData
    rms_error: float
    decoupler_gap_m: float = 0.0
    payne: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def model(self, omega: np.ndarray, amplitude: np.ndarray | None = None) -> np.ndarray:
        """Return the fitted K*(w) at ``omega`` (rad/s), or K*(w, X) at ``amplitude`` (m)."""
        if amplitude is None:
            return axial_dynamic_stiffness(self.stiffness, self.damping, self.maxwell_stiffness,
                                           self.maxwell_damping, self.track, omega)
        return amplitude_dynamic_stiffness(self.stiffness, self.damping, self.maxwell_stiffness,
                                           self.maxwell_damping, self.track,
                                           self.decoupler_gap_m, self.payne, omega,
                                           np.broadcast_to(amplitude, np.shape(omega)))

    def data_model(self) -> np.ndarray:
        """Return the fitted K* at the data's points (at their amplitudes, if given)."""
        return self.model(self.data.omega, self.data.amplitude_m)

    def point_errors(self) -> tuple[np.ndarray, np.ndarray]:
        """Return per point the magnitude error (percent) and the loss-angle error (deg)."""
        model, data = self.data_model(), self.data.stiffness
        magnitude = 100.0 * (np.abs(model) - np.abs(data)) / np.abs(data)
        return magnitude, np.degrees(np.angle(model) - np.angle(data))

    def amplitude_errors(self) -> np.ndarray:
        """Return the rms relative complex error at each of ``data.amplitudes``."""
        error = np.abs(self.data_model() - self.data.stiffness) / np.abs(self.data.stiffness)
        return np.array([np.sqrt(np.mean(error[self.data.amplitude_m == x] ** 2))
                         for x in self.data.amplitudes])


def unpack_parameters(values: np.ndarray, maxwell: int, track: bool):
    """Split the parameter vector into (k_a, c_a, k_j, c_j, track)."""
    branches = values[2:2 + 2 * maxwell].reshape(maxwell, 2)
    return (values[0], values[1], branches[:, 0], branches[:, 1],
            values[2 + 2 * maxwell:] if track else np.zeros(0))


def starting_points(data: MountData, maxwell: int, track: bool) -> list[np.ndarray]:
    """Return starting parameter vectors: time constants over the band, track near the peak."""
    w = data.omega
    low, high = data.stiffness[np.argmin(w)], data.stiffness[np.argmax(w)]
    static = max(low.real, 1e-3 * abs(low))
    rise = max(high.real - static, 0.1 * static)
    peak = w[np.argmax(np.angle(data.stiffness))]
    starts = []
    for spread in (1.0, 0.5, 2.0):
        for tuning in ((1.0, 1.3, 0.8) if track else (1.0,)):
            share = rise / (maxwell + (2 if track else 0) or 1)
            relax = np.geomspace(w.min(), w.max(), maxwell + 2)[1:-1] * spread
            values = [static, max(high.imag / w.max(), 1e-6 * static / w.max()) * 0.5]
            for rate in relax:
                values += [share, share / rate]
            if track:
                k_t = 2.0 * share
                m_t = k_t / (tuning * peak) ** 2
                values += [k_t, 0.6 * np.sqrt(k_t * m_t), m_t]
            starts.append(np.array(values))
    return starts


def fit_mount(data: MountData, maxwell: int, track: bool = False, *, tolerance: float = 1e-15,
              evaluations_per_parameter: int = 2000) -> MountFit:
    """
    Fit k_a, c_a, ``maxwell`` Maxwell branches and optionally a track to the data.

    Parameters
    ----------
    data : MountData
        Measured K*(w).
    maxwell : int
        Number of Maxwell branches (0 or more).
    track : bool
        Include an inertia track [k_t, c_t, m_t].
    tolerance : float
        ``ftol``, ``xtol`` and ``gtol`` of each least-squares run.
    evaluations_per_parameter : int
        Each run stops after this many evaluations per parameter at most.

    Returns
    -------
    MountFit
        The best fit over the starting points; all parameters >= 0.

    """
    from scipy.optimize import least_squares  # loaded when a fit runs, not at start-up

    if maxwell < 0:
        raise ValueError(f'the number of Maxwell branches must be >= 0, got {maxwell}')
    best = None
    for start in starting_points(data, maxwell, track):
        def residual(unit: np.ndarray, start: np.ndarray = start) -> np.ndarray:
            model = axial_dynamic_stiffness(*unpack_parameters(unit * start, maxwell, track),
                                            data.omega)
            error = (model - data.stiffness) / np.abs(data.stiffness)
            return np.concatenate([error.real, error.imag])

        result = least_squares(residual, np.ones(start.size), bounds=(0.0, np.inf),
                               method='trf', x_scale='jac', ftol=tolerance, xtol=tolerance,
                               gtol=tolerance, max_nfev=evaluations_per_parameter * start.size)
        if best is None or result.cost < best[0]:
            best = (result.cost, result.x * start)
    k_a, c_a, k_j, c_j, track_values = unpack_parameters(best[1], maxwell, track)
    order = np.argsort(k_j / np.where(c_j > 0.0, c_j, np.inf))
    fit = MountFit(float(k_a), float(c_a), k_j[order], c_j[order], np.array(track_values),
                   data, 0.0)
    error = np.abs(fit.model(data.omega) - data.stiffness) / np.abs(data.stiffness)
    return MountFit(fit.stiffness, fit.damping, fit.maxwell_stiffness, fit.maxwell_damping,
                    fit.track, data, float(np.sqrt(np.mean(error ** 2))))
