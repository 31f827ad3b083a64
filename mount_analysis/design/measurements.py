"""
The measured modes of model updating, the model's modes in the same terms, and their pairing.

:class:`Measurements` holds measured natural frequencies, damping ratios and shapes (blanks
where a mode was not measured); :func:`modal_data` gives a batch of designs' modes as the fit
compares them; :func:`pair_modes` pairs each measured mode with a model mode, by order or by
shape (the assignment that maximises the sum of mass-weighted cosines).
"""

from __future__ import annotations

from dataclasses import dataclass
import json
import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from mount_analysis.design.specs import DesignError
from mount_analysis.modal import complex_modes, mode_alignment, undamped_modes
from mount_analysis.model import DesignArrays

FREQUENCY_KINDS = ('undamped', 'natural', 'damped')
BLANKS = ('-', '', 'nan', 'none', 'null', '_')
MODE_COUNT = 6


def parse_measurements(values: Sequence[str | float | None], option: str,
                       positive: bool = True) -> np.ndarray:
    """
    Read measured values where blanks (``-``, ``nan``, empty, None) mark missing ones.

    Parameters
    ----------
    values : sequence of str, float or None
        One entry per mode, in ascending order.
    option : str
        Name used in error messages (e.g. ``measured_hz``).
    positive : bool
        Require values > 0 (frequencies); otherwise >= 0 (damping ratios).

    Returns
    -------
    numpy.ndarray, shape (m,)
        NaN where missing.

    Raises
    ------
    DesignError
        For non-numbers, out-of-range values or more than six entries.

    """
    if len(values) > MODE_COUNT:
        raise DesignError(option, f'at most {MODE_COUNT} values (one per mode), got '
                          f'{len(values)}')
    parsed = []
    for value in values:
        if value is None or (isinstance(value, str) and value.strip().lower() in BLANKS):
            parsed.append(math.nan)
            continue
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise DesignError(option, f'{value!r} is not a number (use - for a blank)') from None
        if math.isnan(number):
            parsed.append(number)
            continue
        if not math.isfinite(number) or number < 0.0 or (positive and number == 0.0):
            raise DesignError(option, f'{value!r} is out of range')
        parsed.append(number)
    return np.array(parsed, dtype=float)


def load_shapes(path: str, count: int) -> np.ndarray:
    """
    Read measured mode shapes from a JSON file.

    Parameters
    ----------
    path : str
        JSON: a list (or ``{"shapes": [...]}``) with one entry per measured frequency, each
        null or six numbers [x, y, z, theta_x, theta_y, theta_z] (m, rad; any scale).
    count : int
        Number of measured frequencies.

    Returns
    -------
    numpy.ndarray, shape (count, 6)
        NaN rows where no shape is given.

    Raises
    ------
    DesignError
        When the file cannot be read or does not hold such a list.

    """
    try:
        document = json.loads(Path(path).read_text(encoding='utf-8'))
    except (OSError, ValueError) as error:
        raise DesignError(path, f'cannot read measured shapes: {error}') from None
    if isinstance(document, dict):
        document = document.get('shapes')
    if not isinstance(document, list) or len(document) != count:
        raise DesignError(path, f'must list {count} shapes (one per measured frequency, '
                          'null where none)')
    shapes = np.full((count, MODE_COUNT), math.nan)
    for k, shape in enumerate(document):
        if shape is None:
            continue
        try:
            row = np.array(shape, dtype=float)
        except (TypeError, ValueError):
            row = np.zeros(0)
        if row.shape != (MODE_COUNT,) or not np.all(np.isfinite(row)) or not np.any(row):
            raise DesignError(path, f'shape {k}: must be null or six finite numbers, not all 0')
        shapes[k] = row
    return shapes


@dataclass(frozen=True)
class Measurements:
    """
    Measured modes, in ascending order.

    Attributes
    ----------
    frequency_hz : numpy.ndarray, shape (m,)
        NaN where missing.
    damping_ratio : numpy.ndarray, shape (m,)
        NaN where missing (all NaN when none were measured).
    shapes : numpy.ndarray, shape (m, 6)
        NaN rows where no shape was measured.

    """

    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    shapes: np.ndarray

    @classmethod
    def build(cls, frequency_hz: Sequence[Any], damping_ratio: Sequence[Any] | None = None,
              shapes: np.ndarray | None = None) -> 'Measurements':
        """Check and combine the measured frequencies, damping ratios and shapes."""
        frequency = parse_measurements(frequency_hz, 'measured_hz')
        if not np.any(np.isfinite(frequency)):
            raise DesignError('measured_hz', 'needs at least one measured frequency')
        zeta = np.full(frequency.size, math.nan)
        if damping_ratio is not None:
            zeta = parse_measurements(damping_ratio, 'measured_zeta', positive=False)
            if zeta.size != frequency.size:
                raise DesignError('measured_zeta', f'needs {frequency.size} values (one per '
                                  f'measured frequency, - for a blank), got {zeta.size}')
        if shapes is None:
            shapes = np.full((frequency.size, MODE_COUNT), math.nan)
        return cls(frequency, zeta, np.asarray(shapes, dtype=float))

    @property
    def has_damping(self) -> bool:
        """Tell whether any damping ratio was measured."""
        return bool(np.any(np.isfinite(self.damping_ratio)))


@dataclass(frozen=True)
class ModalData:
    """Model frequencies, damping ratios and shapes of a batch, as the fit uses them."""

    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    shapes: np.ndarray
    mass: np.ndarray
    valid: np.ndarray


def modal_data(designs: DesignArrays, kind: str) -> ModalData:
    """
    Return the modes of a batch of designs for the given frequency kind.

    Parameters
    ----------
    designs : DesignArrays
        Batch of N designs.
    kind : {'undamped', 'natural', 'damped'}
        Undamped frequencies (damping ratios 0), or the complex modes' |lambda| / 2 pi or
        Im(lambda) / 2 pi.

    Returns
    -------
    ModalData
        Arrays (N, 6) and shapes (N, 6, 6); ``valid`` is False where M is not positive
        definite (those designs get NaN).

    """
    matrices = designs.matrices()
    valid = np.all(np.linalg.eigvalsh(matrices.M) > 0.0, axis=-1)
    mass = np.where(valid[:, None, None], matrices.M, np.eye(6))
    if kind == 'undamped':
        modes = undamped_modes(mass, matrices.K)
        frequency, zeta, shapes = modes.frequency_hz, np.zeros_like(modes.frequency_hz), \
            modes.shapes
    else:
        modes = complex_modes(mass, matrices.K, matrices.C)
        frequency = (modes.natural_frequency_hz if kind == 'natural'
                     else modes.damped_frequency_hz)
        zeta, shapes = modes.damping_ratio, modes.shapes
    frequency = np.where(valid[:, None], frequency, math.nan)
    return ModalData(frequency, zeta, shapes, mass, valid)


def pair_modes(measurements: Measurements, modes: ModalData) -> tuple[np.ndarray, np.ndarray]:
    """
    Pair each measured mode with a model mode of design 0 of ``modes``.

    Parameters
    ----------
    measurements : Measurements
        The measured modes.
    modes : ModalData
        The model's modes.

    Returns
    -------
    pairing : numpy.ndarray of int, shape (m,)
        Model mode index of each measured mode.
    alignment : numpy.ndarray, shape (m,)
        Mass-weighted cosine of measured and model shape (NaN where no shape was measured).

    """
    count = measurements.frequency_hz.size
    with_shape = np.flatnonzero(np.all(np.isfinite(measurements.shapes), axis=-1))
    pairing = np.arange(count)
    alignment = np.full(count, math.nan)
    if with_shape.size == 0:
        return pairing, alignment
    cosines = np.stack([
        mode_alignment(modes.mass[:1], modes.shapes[:1], measurements.shapes[k][None])[0]
        for k in with_shape])
    from scipy.optimize import linear_sum_assignment  # only for a pairing by shape

    rows, columns = linear_sum_assignment(-cosines)
    pairing[with_shape[rows]] = columns
    alignment[with_shape[rows]] = cosines[rows, columns]
    rest = [k for k in range(count) if k not in set(with_shape)]
    free_modes = [r for r in range(MODE_COUNT) if r not in set(columns)]
    pairing[rest] = free_modes[:len(rest)]
    return pairing, alignment
