"""
Model updating: fit design variables to measured natural frequencies and damping ratios.

The paper's Table 2 compares measured natural frequencies of the V6 engine with the model's and
perturbs the inertia (up to 5 %) and the mount angles (up to 12 %) to bring them closer. Here the
variables (:mod:`mount_analysis.design.variables`; relative bounds such as
``body.inertia[0]~5%``) are fitted by bounded least squares on the relative frequency errors
(and the damping-ratio differences, where measured), each measured mode paired with one model mode:

- by order: the k-th measurement with the k-th model mode (a blank, ``nan`` or ``-``, skips a
  mode: Table 2's 12.47 Hz is the sixth mode, not the fifth);
- by shape, where measured shapes are given: the pairing that maximises the sum of the
  mass-weighted cosines (MAC-like) between measured and model shapes; measurements without a
  shape take the remaining modes in order.

The pairing is made on the starting model, kept during the fit, checked on the fitted model
and, if it changed, the fit is run once more with the new pairing.

The model frequencies are the undamped ones (real eigensolution) by default; ``damped``
(Im lambda / 2 pi of the complex modes, the paper's "damped (complex eigensolution)" column of
Table 2, and the default when damping ratios are measured) or ``natural`` (|lambda| / 2 pi) use
the damped model.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from mount_analysis import __version__
from mount_analysis.design.variables import DesignError, DesignProblem
from mount_analysis.modal import complex_modes, mode_alignment, undamped_modes
from mount_analysis.model import DesignArrays
from mount_analysis.design.solvers import batched_jacobian, CountedResiduals, local_fit
from mount_analysis.params import Configuration, parameters_from_configuration

SCHEMA = 'mount_analysis/identify/1'
FREQUENCY_KINDS = ('undamped', 'natural', 'damped')
BLANKS = ('-', '', 'nan', 'none', 'null', '_')
MODE_COUNT = 6
CHANGE_WEIGHT = 1e-3
BOUND_FRACTION = 1e-6
POLISH_TOLERANCE = 1e-12
POORLY_DETERMINED = 1e-3


def parse_measurements(values: Sequence[str | float | None], option: str,
                       positive: bool = True) -> np.ndarray:
    """
    Read measured values where blanks (``-``, ``nan``, empty, None) mark missing ones.

    Parameters
    ----------
    values : sequence of str, float or None
        One entry per mode, in ascending order.
    option : str
        Name used in error messages (e.g. ``--measured-hz``).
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
        frequency = parse_measurements(frequency_hz, '--measured-hz')
        if not np.any(np.isfinite(frequency)):
            raise DesignError('--measured-hz', 'needs at least one measured frequency')
        zeta = np.full(frequency.size, math.nan)
        if damping_ratio is not None:
            zeta = parse_measurements(damping_ratio, '--measured-zeta', positive=False)
            if zeta.size != frequency.size:
                raise DesignError('--measured-zeta', f'needs {frequency.size} values (as '
                                  f'--measured-hz, - for a blank), got {zeta.size}')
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
    from scipy.optimize import linear_sum_assignment  # imported here: slow to import

    rows, columns = linear_sum_assignment(-cosines)
    pairing[with_shape[rows]] = columns
    alignment[with_shape[rows]] = cosines[rows, columns]
    rest = [k for k in range(count) if k not in set(with_shape)]
    free_modes = [r for r in range(MODE_COUNT) if r not in set(columns)]
    pairing[rest] = free_modes[:len(rest)]
    return pairing, alignment


class _Fit:
    """Batched residuals of the fit for one pairing."""

    def __init__(self, problem: DesignProblem, measurements: Measurements, kind: str) -> None:
        self.problem = problem
        self.measurements = measurements
        self.kind = kind
        self.counter = CountedResiduals(self._modes)
        self.frequency_mask = np.isfinite(measurements.frequency_hz)
        self.damping_mask = np.isfinite(measurements.damping_ratio)

    def physical(self, u: np.ndarray) -> np.ndarray:
        return self.problem.old + u * self.problem.scale

    def _modes(self, u: np.ndarray) -> ModalData:
        return modal_data(self.problem.designs(self.physical(u)), self.kind)

    def residuals(self, pairing: np.ndarray, weight: float):
        measured_f = self.measurements.frequency_hz[self.frequency_mask]
        measured_z = self.measurements.damping_ratio[self.damping_mask]

        def function(u: np.ndarray) -> np.ndarray:
            modes = self.counter(u)
            frequency = modes.frequency_hz[:, pairing[self.frequency_mask]]
            zeta = modes.damping_ratio[:, pairing[self.damping_mask]]
            parts = [(frequency - measured_f) / measured_f, zeta - measured_z]
            if weight > 0.0:
                parts.append(weight * u)
            values = np.concatenate(parts, axis=-1)
            return np.where(np.isfinite(values), values, 1.0)
        return function

    def fit(self, start: np.ndarray, pairing: np.ndarray, batched: bool) -> np.ndarray:
        lower = (self.problem.lower - self.problem.old) / self.problem.scale
        upper = (self.problem.upper - self.problem.old) / self.problem.scale
        regularised = local_fit(self.residuals(pairing, CHANGE_WEIGHT), start, lower, upper,
                                batched).x
        return local_fit(self.residuals(pairing, 0.0), regularised, lower, upper, batched,
                         tolerance=POLISH_TOLERANCE).x

    def sensitivity(self, u: np.ndarray, pairing: np.ndarray) -> np.ndarray:
        """Return the norm of each Jacobian column at u (per unit of scaled change)."""
        return np.linalg.norm(batched_jacobian(self.residuals(pairing, 0.0), u), axis=0)


def _errors(measurements: Measurements, modes: ModalData, pairing: np.ndarray) -> dict[str, Any]:
    frequency = modes.frequency_hz[0]
    paired = frequency[pairing]
    measured = measurements.frequency_hz
    error = paired - measured
    relative = 100.0 * error / measured
    finite = np.isfinite(relative)
    zeta = modes.damping_ratio[0][pairing]
    zeta_error = zeta - measurements.damping_ratio

    def listed(values: np.ndarray) -> list[float | None]:
        return [float(v) if np.isfinite(v) else None for v in values]

    return {
        'frequency_hz': [float(v) for v in frequency],
        'damping_ratio': [float(v) for v in modes.damping_ratio[0]],
        'paired_frequency_hz': listed(paired),
        'frequency_error_hz': listed(error),
        'frequency_error_percent': listed(relative),
        'rms_frequency_error_percent': float(np.sqrt(np.mean(relative[finite] ** 2))),
        'max_frequency_error_percent': float(np.max(np.abs(relative[finite]))),
        'paired_damping_ratio': listed(zeta),
        'damping_ratio_error': listed(zeta_error),
    }


def identify_document(config: Configuration, variable_specs: Sequence[str],
                      measured_hz: Sequence[Any], measured_zeta: Sequence[Any] | None = None,
                      frequencies: str | None = None, measured_shapes: np.ndarray | None = None,
                      source: str | None = None, batched: bool = True) -> dict[str, Any]:
    """
    Fit the variables to the measurements; return the ``mount_analysis/identify/1`` document.

    Parameters
    ----------
    config : Configuration
        The nominal model.
    variable_specs : sequence of str
        Variables and bounds (:mod:`mount_analysis.design.variables`), e.g. ``body.inertia[0]~5%``.
    measured_hz : sequence
        Measured frequencies, ascending; blanks (``-``, ``nan``, None) for modes not measured.
    measured_zeta : sequence, optional
        Measured damping ratios (fractions), same length, blanks allowed.
    frequencies : {'undamped', 'natural', 'damped'}, optional
        Which model frequencies to fit (module docstring); default 'damped' when damping
        ratios are given, else 'undamped'.
    measured_shapes : numpy.ndarray, shape (m, 6), optional
        Measured shapes (NaN rows where none) for the pairing by shape.
    source : str, optional
        Where the configuration came from (recorded in the document).
    batched : bool
        False uses scipy's one-point-at-a-time finite differences (benchmark baseline).

    Returns
    -------
    dict
        JSON-ready: ``success``, ``message``, ``frequencies``, ``measured``, ``variables``
        (name, unit, low, high, old, new, change_percent, at_bound, sensitivity: the norm of
        the residuals' derivative per bound half-width, poorly_determined), ``ties``, ``pairing``
        (method and, per measured mode, the model mode and the shape alignment),
        ``before``/``after`` (model frequencies, paired values and errors),
        ``changed_parameters``, ``parameters``, ``evaluations``, ``batched_calls``,
        ``time_s``.

    Raises
    ------
    DesignError
        For unusable variables or measurements (a ``ValueError``).

    """
    started = time.perf_counter()
    measurements = Measurements.build(measured_hz, measured_zeta, measured_shapes)
    if frequencies is None:
        frequencies = 'damped' if measurements.has_damping else 'undamped'
    if frequencies not in FREQUENCY_KINDS:
        raise DesignError('--frequencies', f'must be one of {", ".join(FREQUENCY_KINDS)}')
    if frequencies == 'undamped' and measurements.has_damping:
        raise DesignError('--measured-zeta', 'damping ratios need the damped model '
                          '(--frequencies natural or damped)')
    if not variable_specs:
        raise DesignError('--vary', 'give at least one variable to fit')
    problem = DesignProblem(config, variable_specs)
    fit = _Fit(problem, measurements, frequencies)
    start = np.zeros(problem.size)
    initial = fit.counter(start)
    pairing, alignment = pair_modes(measurements, initial)
    best = fit.fit(start, pairing, batched)
    new_pairing, _ = pair_modes(measurements, fit.counter(best))
    refits = 0
    if not np.array_equal(new_pairing, pairing):
        pairing, refits = new_pairing, 1
        best = fit.fit(best, pairing, batched)
    fitted = problem.final_values(best)
    final = modal_data(problem.designs(fitted[None]), frequencies)
    new_pairing, new_alignment = pair_modes(measurements, final)
    values = problem.all_values(fitted[None])[0]
    old_parameters = parameters_from_configuration(config)
    changes = problem.parameter_changes(fitted)
    before, after = _errors(measurements, initial, pairing), _errors(measurements, final, pairing)
    method = 'shape' if np.any(np.isfinite(alignment)) else 'order'
    stable = bool(np.array_equal(new_pairing, pairing))
    message = (f'rms frequency error {before["rms_frequency_error_percent"]:.3g} % -> '
               f'{after["rms_frequency_error_percent"]:.3g} % (largest '
               f'{after["max_frequency_error_percent"]:.3g} %)')
    sensitivity = fit.sensitivity(best, pairing)
    poor = [free.variable.name for free, value in zip(problem.free, sensitivity)
            if value < POORLY_DETERMINED * sensitivity.max()]
    if poor:
        message += '; the measurements hardly depend on ' + ', '.join(poor)
    if not stable:
        message += '; the pairing changed again during the fit: check it'

    def listed(array: np.ndarray) -> list[float | None]:
        return [float(v) if np.isfinite(v) else None for v in array]

    return {
        'schema': SCHEMA,
        'version': __version__,
        'source': source,
        'success': bool(stable and after['rms_frequency_error_percent']
                        <= before['rms_frequency_error_percent']),
        'message': message,
        'frequencies': frequencies,
        'measured': {'frequency_hz': listed(measurements.frequency_hz),
                     'damping_ratio': listed(measurements.damping_ratio),
                     'shapes_given': [bool(v) for v in
                                      np.all(np.isfinite(measurements.shapes), axis=-1)]},
        'variables': [_variable_entry(free, float(values[i]), float(sensitivity[i]), poor)
                      for i, free in enumerate(problem.free)],
        'ties': [{'name': tie.variable.name, 'source': tie.source_name,
                  'sign': -1 if tie.sign < 0.0 else 1, 'old': tie.old,
                  'new': float(values[problem.size + k])}
                 for k, tie in enumerate(problem.ties)],
        'pairing': {
            'method': method, 'refits': refits,
            'pairs': [{'measured': k, 'mode': int(pairing[k]),
                       'alignment_before': _finite(alignment[k]),
                       'alignment_after': _finite(new_alignment[k])}
                      for k in range(pairing.size)]},
        'before': before,
        'after': after,
        'changed_parameters': {
            name: {'old': old_parameters[name], 'new': value}
            for name, value in changes.items() if value != old_parameters[name]},
        'parameters': problem.parameters(fitted),
        'evaluations': fit.counter.points,
        'batched_calls': fit.counter.calls,
        'time_s': time.perf_counter() - started,
    }


def _finite(value: float) -> float | None:
    return float(value) if np.isfinite(value) else None


def _variable_entry(free, new: float, sensitivity: float, poor: list[str]) -> dict[str, Any]:
    width = free.high - free.low
    at_bound = min(new - free.low, free.high - new) <= BOUND_FRACTION * width
    return {'name': free.variable.name, 'unit': free.variable.unit, 'low': free.low,
            'high': free.high, 'old': free.old, 'new': new,
            'change_percent': 100.0 * (new - free.old) / free.old if free.old else None,
            'at_bound': bool(at_bound), 'sensitivity': sensitivity,
            'poorly_determined': free.variable.name in poor}
