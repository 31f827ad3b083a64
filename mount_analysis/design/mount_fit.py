"""
Fit a mount's axial branches to measured dynamic stiffness (magnitude and loss angle).

The model is K*(w) = k_a + i w c_a + N Maxwell branches (+ an inertia track) of
:mod:`mount_analysis.mount_dynamics`. Every parameter is bounded below by 0, so any fit is
passive. The residual of a point is (K*_model - K*_data) / |K*_data| (real and imaginary
parts), so every frequency weighs the same whatever the stiffness level; a few starting points
are tried (branch time constants spread over the band, the track tuned near the loss-angle
peak) and the best kept.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
import io
from pathlib import Path
from typing import Sequence

import numpy as np

from mount_analysis.mount_dynamics import axial_dynamic_stiffness
from mount_analysis.parameter_files import read_text_file
from mount_analysis.parameter_specs import ParameterError

COLUMNS = ('frequency_hz', 'stiffness_n_per_m', 'loss_angle_deg')
TWO_PI = 2.0 * np.pi
#: Largest frequency (Hz) and dynamic stiffness magnitude (N/m) a data row may hold: far
#: beyond any engine mount, small enough that the fit's arithmetic stays finite.
MAX_FREQUENCY_HZ = 1e5
MAX_STIFFNESS_N_PER_M = 1e12
#: Longest cell of a data file (characters): a number needs far fewer.
MAX_CELL_CHARS = 64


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

    """

    frequency_hz: np.ndarray
    stiffness: np.ndarray

    @property
    def omega(self) -> np.ndarray:
        """Return the angular frequencies (rad/s)."""
        return TWO_PI * self.frequency_hz


def _row_values(row: Sequence[str], line: int, source: str) -> list[float]:
    """Return the three numbers of a data row."""
    if len(row) != len(COLUMNS):
        raise MountDataError(f'{source}: line {line}: expected {len(COLUMNS)} values, got '
                             f'{len(row)}')
    if any(len(cell) > MAX_CELL_CHARS for cell in row):
        raise MountDataError(f'{source}: line {line}: a value longer than {MAX_CELL_CHARS} '
                             'characters')
    try:
        return [float(cell) for cell in row]
    except ValueError:
        raise MountDataError(f'{source}: line {line}: not a number in {row!r}') from None


def parse_mount_csv(text: str, source: str = '<string>') -> MountData:
    """
    Read ``frequency_hz, stiffness_n_per_m, loss_angle_deg`` rows (with that header).

    Raises
    ------
    MountDataError
        When the header is not those columns, a value is not a positive finite number (the
        loss angle may be any finite number of degrees in [0, 90)), or fewer than 3 rows.

    """
    try:
        rows = [row for row in csv.reader(io.StringIO(text))
                if row and not row[0].startswith('#')]
    except csv.Error as error:
        raise MountDataError(f'{source}: not a CSV file: {error}') from None
    if not rows:
        raise MountDataError(f'{source}: empty; expected the columns {", ".join(COLUMNS)}')
    header = tuple(cell.strip().lower() for cell in rows[0])
    if header != COLUMNS:
        raise MountDataError(f'{source}: bad columns {", ".join(header) or "(none)"}; '
                             f'expected {", ".join(COLUMNS)}')
    values = np.array([_row_values(row, i + 2, source) for i, row in enumerate(rows[1:])])
    if values.shape[0] < 3:
        raise MountDataError(f'{source}: needs at least 3 data rows, got {values.shape[0]}')
    frequency, magnitude, angle = values.T
    if not (np.all(np.isfinite(values)) and np.all(frequency > 0) and np.all(magnitude > 0)):
        raise MountDataError(f'{source}: frequencies and stiffness must be positive and finite')
    if np.any(frequency > MAX_FREQUENCY_HZ) or np.any(magnitude > MAX_STIFFNESS_N_PER_M):
        raise MountDataError(f'{source}: frequencies are at most {MAX_FREQUENCY_HZ:g} Hz and '
                             f'stiffness at most {MAX_STIFFNESS_N_PER_M:g} N/m')
    if np.any((angle < 0.0) | (angle >= 90.0)):
        raise MountDataError(f'{source}: a passive loss angle is in [0, 90) deg')
    return MountData(frequency, magnitude * np.exp(1j * np.radians(angle)))


def read_mount_csv(path: str | Path) -> MountData:
    """Read a mount data file (see :func:`parse_mount_csv`)."""
    try:
        text = read_text_file(path)
    except ParameterError as error:
        raise MountDataError(str(error)) from None
    return parse_mount_csv(text, str(path))


def mount_csv_text(frequency_hz: np.ndarray, stiffness: np.ndarray) -> str:
    """Return the CSV text of a dynamic-stiffness curve (the format of :func:`parse_mount_csv`)."""
    lines = [','.join(COLUMNS)]
    for f, k in zip(frequency_hz, stiffness):
        lines.append(f'{f:.6g},{abs(k):.10g},{np.degrees(np.angle(k)):.10g}')
    return '\n'.join(lines) + '\n'


@dataclass(frozen=True)
class MountFit:
    """
    Fitted branch parameters of one mount.

    Attributes
    ----------
    stiffness, damping : float
        k_a (N/m) and c_a (N s/m).
    maxwell_stiffness, maxwell_damping : numpy.ndarray, shape (N,)
        Maxwell branches, ordered by relaxation frequency k_j / c_j.
    track : numpy.ndarray, shape (3,) or (0,)
        [k_t, c_t, m_t] or empty.
    data : MountData
    rms_error : float
        Root mean square of the relative complex error |K*_model - K*_data| / |K*_data|.

    """

    stiffness: float
    damping: float
    maxwell_stiffness: np.ndarray
    maxwell_damping: np.ndarray
    track: np.ndarray
    data: MountData
    rms_error: float

    def model(self, omega: np.ndarray) -> np.ndarray:
        """Return the fitted K*(w) at ``omega`` (rad/s)."""
        return axial_dynamic_stiffness(self.stiffness, self.damping, self.maxwell_stiffness,
                                       self.maxwell_damping, self.track, omega)

    def point_errors(self) -> tuple[np.ndarray, np.ndarray]:
        """Return per point the magnitude error (percent) and the loss-angle error (deg)."""
        model, data = self.model(self.data.omega), self.data.stiffness
        magnitude = 100.0 * (np.abs(model) - np.abs(data)) / np.abs(data)
        return magnitude, np.degrees(np.angle(model) - np.angle(data))


def _unpack(values: np.ndarray, maxwell: int, track: bool):
    """Split the parameter vector into (k_a, c_a, k_j, c_j, track)."""
    branches = values[2:2 + 2 * maxwell].reshape(maxwell, 2)
    return (values[0], values[1], branches[:, 0], branches[:, 1],
            values[2 + 2 * maxwell:] if track else np.zeros(0))


def _starts(data: MountData, maxwell: int, track: bool) -> list[np.ndarray]:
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


def fit_mount(data: MountData, maxwell: int, track: bool = False) -> MountFit:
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

    Returns
    -------
    MountFit
        The best fit over the starting points; all parameters >= 0.

    """
    from scipy.optimize import least_squares  # loaded when a fit runs, not at start-up

    if maxwell < 0:
        raise ValueError(f'the number of Maxwell branches must be >= 0, got {maxwell}')
    best = None
    for start in _starts(data, maxwell, track):
        def residual(unit: np.ndarray, start: np.ndarray = start) -> np.ndarray:
            model = axial_dynamic_stiffness(*_unpack(unit * start, maxwell, track), data.omega)
            error = (model - data.stiffness) / np.abs(data.stiffness)
            return np.concatenate([error.real, error.imag])

        result = least_squares(residual, np.ones(start.size), bounds=(0.0, np.inf),
                               method='trf', x_scale='jac', ftol=1e-15, xtol=1e-15,
                               gtol=1e-15, max_nfev=2000 * start.size)
        if best is None or result.cost < best[0]:
            best = (result.cost, result.x * start)
    k_a, c_a, k_j, c_j, track_values = _unpack(best[1], maxwell, track)
    order = np.argsort(k_j / np.where(c_j > 0.0, c_j, np.inf))
    fit = MountFit(float(k_a), float(c_a), k_j[order], c_j[order], np.array(track_values),
                   data, 0.0)
    error = np.abs(fit.model(data.omega) - data.stiffness) / np.abs(data.stiffness)
    return MountFit(fit.stiffness, fit.damping, fit.maxwell_stiffness, fit.maxwell_damping,
                    fit.track, data, float(np.sqrt(np.mean(error ** 2))))
