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

import time
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from mount_analysis import __version__
from mount_analysis.design.changes import changed_parameters, tie_entries, variable_entries
from mount_analysis.design.measurements import FREQUENCY_KINDS, Measurements, ModalData
from mount_analysis.design.measurements import modal_data, pair_modes
from mount_analysis.design.solvers import batched_jacobian, CountedResiduals, local_fit
from mount_analysis.design.variables import DesignError, DesignProblem, FreeVariable
from mount_analysis.params import Configuration

SCHEMA = 'mount_analysis/identify/1'
CHANGE_WEIGHT = 1e-3
BOUND_FRACTION = 1e-6
POLISH_TOLERANCE = 1e-12
POORLY_DETERMINED = 1e-3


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

    return {
        'frequency_hz': [float(v) for v in frequency],
        'damping_ratio': [float(v) for v in modes.damping_ratio[0]],
        'paired_frequency_hz': _listed(paired),
        'frequency_error_hz': _listed(error),
        'frequency_error_percent': _listed(relative),
        'rms_frequency_error_percent': float(np.sqrt(np.mean(relative[finite] ** 2))),
        'max_frequency_error_percent': float(np.max(np.abs(relative[finite]))),
        'paired_damping_ratio': _listed(zeta),
        'damping_ratio_error': _listed(zeta_error),
    }


@dataclass(frozen=True)
class IdentifyResult:
    """
    What the model updating found (:func:`identify`); :func:`identify_document` writes it.

    Attributes
    ----------
    problem : DesignProblem
        The variables.
    measurements : Measurements
        The measured modes.
    frequencies : str
        The model frequencies fitted ('undamped', 'natural' or 'damped').
    values : numpy.ndarray, shape (n,)
        The free variables' fitted values.
    pairing : numpy.ndarray of int, shape (m,)
        The model mode paired with each measured mode during the (last) fit.
    alignment_before, alignment_after : numpy.ndarray, shape (m,)
        Shape alignment of each pair on the starting and on the fitted model (NaN: no shape).
    refits : int
        1 when the pairing changed after the first fit and the fit was run again.
    stable : bool
        The fitted model pairs the modes as the fit did.
    before, after : ModalData
        The modes of the starting and of the fitted model.
    sensitivity : numpy.ndarray, shape (n,)
        Norm of the residuals' derivative per variable (per bound half-width) at the fit.
    points, calls : int
        Designs evaluated and batched evaluations made.
    seconds : float
        Wall time of the fit.

    """

    problem: DesignProblem
    measurements: Measurements
    frequencies: str
    values: np.ndarray
    pairing: np.ndarray
    alignment_before: np.ndarray
    alignment_after: np.ndarray
    refits: int
    stable: bool
    before: ModalData
    after: ModalData
    sensitivity: np.ndarray
    points: int
    calls: int
    seconds: float

    @property
    def poorly_determined(self) -> list[str]:
        """Return the names of the variables the measurements hardly depend on."""
        largest = self.sensitivity.max() if self.sensitivity.size else 0.0
        return [free.variable.name for free, value in zip(self.problem.free, self.sensitivity)
                if value < POORLY_DETERMINED * largest]


def _frequency_kind(measurements: Measurements, frequencies: str | None) -> str:
    """Return the model frequencies to fit: the one asked for, or the default."""
    if frequencies is None:
        return 'damped' if measurements.has_damping else 'undamped'
    if frequencies not in FREQUENCY_KINDS:
        raise DesignError('frequencies', f'must be one of {", ".join(FREQUENCY_KINDS)}')
    if frequencies == 'undamped' and measurements.has_damping:
        raise DesignError('measured_zeta', 'damping ratios need the damped model (natural or '
                          'damped frequencies)')
    return frequencies


def identify(config: Configuration, variable_specs: Sequence[str], measured_hz: Sequence[Any],
             measured_zeta: Sequence[Any] | None = None, frequencies: str | None = None,
             measured_shapes: np.ndarray | None = None, batched: bool = True) -> IdentifyResult:
    """
    Fit the variables to the measurements (see the module docstring).

    Parameters are those of :func:`identify_document` but ``source``.

    Returns
    -------
    IdentifyResult

    Raises
    ------
    DesignError
        For unusable variables or measurements (a ``ValueError``); its ``parameter`` is the
        argument's name (``measured_hz``, ``measured_zeta``, ``frequencies``,
        ``variable_specs``) or the offending specification.

    """
    started = time.perf_counter()
    measurements = Measurements.build(measured_hz, measured_zeta, measured_shapes)
    frequencies = _frequency_kind(measurements, frequencies)
    if not variable_specs:
        raise DesignError('variable_specs', 'give at least one variable to fit')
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
    return IdentifyResult(problem, measurements, frequencies, fitted, pairing, alignment,
                          new_alignment, refits, bool(np.array_equal(new_pairing, pairing)),
                          initial, final, fit.sensitivity(best, pairing), fit.counter.points,
                          fit.counter.calls, time.perf_counter() - started)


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
        As :func:`identify`.

    """
    result = identify(config, variable_specs, measured_hz, measured_zeta, frequencies,
                      measured_shapes, batched)
    return result_document(config, result, source)


def _message(result: IdentifyResult, before: dict[str, Any], after: dict[str, Any]) -> str:
    message = (f'rms frequency error {before["rms_frequency_error_percent"]:.3g} % -> '
               f'{after["rms_frequency_error_percent"]:.3g} % (largest '
               f'{after["max_frequency_error_percent"]:.3g} %)')
    if result.poorly_determined:
        message += '; the measurements hardly depend on ' + ', '.join(result.poorly_determined)
    if not result.stable:
        message += '; the pairing changed again during the fit: check it'
    return message


def _listed(array: np.ndarray) -> list[float | None]:
    return [float(v) if np.isfinite(v) else None for v in array]


def result_document(config: Configuration, result: IdentifyResult,
                    source: str | None = None) -> dict[str, Any]:
    """
    Return the ``mount_analysis/identify/1`` document of a fit (keys: :func:`identify_document`).

    Parameters
    ----------
    config : Configuration
        The nominal model the fit started from.
    result : IdentifyResult
        From :func:`identify`.
    source : str, optional
        Where the configuration came from.

    """
    measurements, pairing = result.measurements, result.pairing
    before = _errors(measurements, result.before, pairing)
    after = _errors(measurements, result.after, pairing)
    poor = result.poorly_determined
    variables = [
        _variable_entry(entry, free, float(result.sensitivity[i]), poor)
        for i, (entry, free) in enumerate(zip(variable_entries(result.problem, result.values),
                                              result.problem.free))]
    return {
        'schema': SCHEMA,
        'version': __version__,
        'source': source,
        'success': bool(result.stable and after['rms_frequency_error_percent']
                        <= before['rms_frequency_error_percent']),
        'message': _message(result, before, after),
        'frequencies': result.frequencies,
        'measured': {'frequency_hz': _listed(measurements.frequency_hz),
                     'damping_ratio': _listed(measurements.damping_ratio),
                     'shapes_given': [bool(v) for v in
                                      np.all(np.isfinite(measurements.shapes), axis=-1)]},
        'variables': variables,
        'ties': tie_entries(result.problem, result.values),
        'pairing': {
            'method': 'shape' if np.any(np.isfinite(result.alignment_before)) else 'order',
            'refits': result.refits,
            'pairs': [{'measured': k, 'mode': int(pairing[k]),
                       'alignment_before': _finite(result.alignment_before[k]),
                       'alignment_after': _finite(result.alignment_after[k])}
                      for k in range(pairing.size)]},
        'before': before,
        'after': after,
        'changed_parameters': changed_parameters(config, result.problem, result.values),
        'parameters': result.problem.parameters(result.values),
        'evaluations': result.points,
        'batched_calls': result.calls,
        'time_s': result.seconds,
    }


def _finite(value: float) -> float | None:
    return float(value) if np.isfinite(value) else None


def _variable_entry(entry: dict[str, Any], free: FreeVariable, sensitivity: float,
                    poor: list[str]) -> dict[str, Any]:
    """Return a variable's entry with its change, bound, sensitivity and determination."""
    new = entry['new']
    width = free.high - free.low
    at_bound = min(new - free.low, free.high - new) <= BOUND_FRACTION * width
    return {**entry,
            'change_percent': 100.0 * (new - free.old) / free.old if free.old else None,
            'at_bound': bool(at_bound), 'sensitivity': sensitivity,
            'poorly_determined': free.variable.name in poor}
