"""
Design synthesis: choose design variables so that the TRA decoupling conditions hold.

The conditions are Eqs. (30a,b) of the paper: K q_TRA = lambda_k M q_TRA (always) and
C q_TRA = lambda_c M q_TRA (for a non-proportional damping model, such as 'mount'). Their residuals
are the sines of :func:`mount_analysis.tra.eigen_residual`; here they are also written as
vectors, the part of L^-1 X q_TRA orthogonal to L^T q_TRA (M = L L^T), whose norms over
|L^-1 X q_TRA| are those sines, so that the optimisers see smooth functions.

The change of a design is measured on every variable (free and tied), each over the half-width
of its bounds. The search runs in stages, all within the bounds:

1. feasibility: trust-region least squares from the current design on the residual vectors
   (over the tolerance and their length at the current design: unlike the sines they do not
   saturate far from a solution) plus a small change penalty (weight 0.01);
2. when that ends above half the tolerance, a differential-evolution search of the whole box
   (the residuals shrunk by half the tolerance, plus the penalty), polished as in 1;
3. when the residuals are then (nearly) zero, at most 1e-3 of the tolerance, that exact design
   is the answer (for a single free variable it is the exact focalization, e.g.); when they
   are below the tolerance but not zero, SLSQP finds the design closest to the current one
   with every residual at most half the tolerance (or the residual reached, if larger);
4. otherwise the request is infeasible: the design with the smallest residual is reported,
   with success false.

Every Jacobian (central differences) and every population is one batched model evaluation
(:class:`mount_analysis.model.DesignArrays` with many designs).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from mount_analysis import __version__
from mount_analysis.design.changes import changed_parameters, tie_entries, variable_entries
from mount_analysis.design.variables import DesignProblem
from mount_analysis.analysis import analyse
from mount_analysis.damping_models import damping_condition_checked
from mount_analysis.documents import tra_document
from mount_analysis.model import SystemMatrices
from mount_analysis.mount_dynamics import evaluation_matrices
from mount_analysis.design.solvers import constrained_fit, CountedResiduals, global_search
from mount_analysis.design.solvers import local_fit
from mount_analysis.params import Configuration, configuration_from_parameters
from mount_analysis.params import ParameterError, parameters_to_yaml
from mount_analysis.tra import tra_direction

SCHEMA = 'mount_analysis/decouple/1'
CHANGE_WEIGHT = 1e-2
EXACT_FRACTION = 1e-3
MARGIN_FRACTION = 0.5
FEASIBILITY_EVALUATIONS = 60
DEFAULT_POSITION_RANGE_M = 0.05
DEFAULT_DAMPER_RANGE_M = 0.15
HIGH_DAMPING_FRACTION = 0.5


@dataclass(frozen=True)
class TraConditions:
    """
    The decoupling conditions of a batch of designs as vectors.

    Attributes
    ----------
    perpendicular : numpy.ndarray, shape (N, k, 6)
        Per condition (k = 1: Eq. 30a; k = 2: and Eq. 30b), the part of L^-1 X q_TRA
        orthogonal to L^T q_TRA (M = L L^T, q_TRA^T M q_TRA = 1); zero when it holds.
    image_norm : numpy.ndarray, shape (N, k)
        |L^-1 X q_TRA|.
    valid : numpy.ndarray of bool, shape (N,)
        False where M is not positive definite (those designs have no meaningful values).

    """

    perpendicular: np.ndarray
    image_norm: np.ndarray
    valid: np.ndarray

    @property
    def residuals(self) -> np.ndarray:
        """Residual sines (N, k) as :func:`mount_analysis.tra.eigen_residual` (1 if invalid)."""
        norm = np.linalg.norm(self.perpendicular, axis=-1)
        safe = np.where(self.image_norm > 0.0, self.image_norm, 1.0)
        sine = np.where(self.image_norm > 0.0, norm / safe, 0.0)
        return np.where(self.valid[:, None], sine, 1.0)


def tra_conditions(matrices: SystemMatrices, with_damping: bool) -> TraConditions:
    """Return Eq. (30a) (and, ``with_damping``, Eq. 30b) as vectors for a batch of designs."""
    mass = matrices.M
    valid = np.all(np.linalg.eigvalsh(mass) > 0.0, axis=-1)
    mass = np.where(valid[:, None, None], mass, np.eye(6))
    chol = np.linalg.cholesky(mass)
    direction = tra_direction(mass, matrices.T)
    along = np.einsum('nji,nj->ni', chol, direction)
    matrix = np.stack([matrices.K, matrices.C] if with_damping else [matrices.K], axis=1)
    image = np.linalg.solve(chol[:, None], np.einsum('nkij,nj->nki', matrix, direction)[..., None])
    image = image[..., 0]
    perpendicular = image - np.einsum('ni,nki->nk', along, image)[..., None] * along[:, None]
    return TraConditions(perpendicular, np.linalg.norm(image, axis=-1), valid)


def default_variable_specs(config: Configuration) -> list[str]:
    """
    Return the variables decouple uses when none are given.

    For a non-proportional damping model with a damping residual above the tolerance: the damper
    positions y and z of the most damped mounts (c_a at least half the largest) within
    +-0.15 m; when the stiffness residual is above the tolerance (or for the other damping
    models): the z positions of all the springs within +-50 mm (and then no dampers when all
    the mounts are equally damped: dampers that follow their springs move with them).
    """
    system = config.system
    with_damping = damping_condition_checked(system.damping_model)
    residual = tra_conditions(evaluation_matrices(system.design(), config.settings.evaluation_hz),
                              with_damping).residuals[0]
    tolerance = config.settings.tolerance
    springs = [f'mounts.{m}.position[2]~{DEFAULT_POSITION_RANGE_M}' for m in system.mount_names]
    if not with_damping:
        return springs
    specs = springs if residual[0] >= tolerance else []
    damping = np.array([mount.damping[0] for mount in system.mounts])
    high = [mount.name for mount, value in zip(system.mounts, damping)
            if value >= HIGH_DAMPING_FRACTION * damping.max()]
    if residual[1] >= tolerance and not (specs and len(high) == len(system.mounts)):
        specs += [f'mounts.{name}.damper_position[{i}]~{DEFAULT_DAMPER_RANGE_M}'
                  for name in high for i in (1, 2)]
    return specs or springs


@dataclass(frozen=True)
class DecoupleOutcome:
    """
    What the solver found (:func:`solve`); :func:`decouple_document` writes it.

    Attributes
    ----------
    problem : DesignProblem
        The variables; ``values`` (n,) are the free ones' new values.
    values : numpy.ndarray
    residual_before, residual_after : numpy.ndarray, shape (1,) or (2,)
        Stiffness (and damping) residual sines.
    success : bool
        Every residual below the tolerance.
    method : str
    points, calls : int
        Designs evaluated and batched evaluations made.
    seconds : float
        Wall time of the solve.

    """

    problem: DesignProblem
    values: np.ndarray
    residual_before: np.ndarray
    residual_after: np.ndarray
    success: bool
    method: str
    points: int
    calls: int
    seconds: float


class _Objective:
    """
    Scaled residuals of the free changes u, for least squares and differential evolution.

    Each condition's vector ``perpendicular`` is shrunk by ``target`` times ``image_norm`` (so
    it vanishes once the residual sine is at most ``target``), divided by the tolerance and
    by its length at the current design (a constant: unlike the sine the vector does not
    saturate far from a solution), and followed by the change penalty w u.
    """

    def __init__(self, problem: DesignProblem, tolerance: float, with_damping: bool) -> None:
        self.problem = problem
        self.tolerance = tolerance
        self.with_damping = with_damping
        self.counter = CountedResiduals(self._conditions)
        self.old_values = problem.all_values(problem.old[None])[0]
        self.value_scale = np.concatenate([problem.scale, [problem.scale[t.source] if t.source
                                                           is not None else 1.0
                                                           for t in problem.ties]])
        self.reference = np.maximum(self.conditions(np.zeros((1, problem.size))).image_norm[0],
                                    1e-300)

    def physical(self, u: np.ndarray) -> np.ndarray:
        return self.problem.old + u * self.problem.scale

    def _conditions(self, u: np.ndarray) -> TraConditions:
        return tra_conditions(evaluation_matrices(self.problem.designs(self.physical(u)),
                                                  self.problem.config.settings.evaluation_hz),
                              self.with_damping)

    def conditions(self, u: np.ndarray) -> TraConditions:
        return self.counter(u)

    def residuals(self, target: float):
        def function(u: np.ndarray) -> np.ndarray:
            found = self.conditions(u)
            vectors = found.perpendicular
            norm = np.linalg.norm(vectors, axis=-1, keepdims=True)
            excess = np.maximum(norm - target * found.image_norm[..., None], 0.0)
            shrunk = vectors * excess / np.where(norm > 0.0, norm, 1.0)
            scaled = shrunk / (self.tolerance * self.reference[:, None])
            scaled[~found.valid] = 1.0 / self.tolerance
            return np.concatenate([scaled.reshape(len(u), -1), CHANGE_WEIGHT * self.change(u)],
                                  axis=-1)
        return function

    def change(self, u: np.ndarray) -> np.ndarray:
        """Scaled change of every variable, free and tied (a tie to a constant: none)."""
        values = self.problem.all_values(self.physical(np.atleast_2d(u)))
        return (values - self.old_values) / self.value_scale

    def constraints(self, target: float):
        """Return the batched, scaled constraints target^2 |image|^2 - |perpendicular|^2 >= 0."""
        def function(u: np.ndarray) -> np.ndarray:
            found = self.conditions(u)
            slack = ((target * found.image_norm) ** 2
                     - np.sum(found.perpendicular ** 2, axis=-1))
            slack = slack / (self.tolerance * self.reference) ** 2
            slack[~found.valid] = -1.0 / self.tolerance ** 2
            return slack
        return function

    def worst(self, u: np.ndarray) -> float:
        return float(np.max(self.conditions(u).residuals))


def solve(config: Configuration, specs: Sequence[str], batched: bool = True) -> DecoupleOutcome:
    """
    Find the smallest change of the variables that decouples the TRA (see module doc).

    Parameters
    ----------
    config : Configuration
        The current design.
    specs : sequence of str
        Variable specifications (:mod:`mount_analysis.design.variables`); empty: the defaults of
        :func:`default_variable_specs`.
    batched : bool
        False uses scipy's one-point-at-a-time finite differences (benchmark baseline).

    Raises
    ------
    DesignError
        For unusable specifications.

    """
    started = time.perf_counter()
    problem = DesignProblem(config, list(specs) or default_variable_specs(config))
    tolerance = config.settings.tolerance
    with_damping = damping_condition_checked(config.system.damping_model)
    objective = _Objective(problem, tolerance, with_damping)
    lower = (problem.lower - problem.old) / problem.scale
    upper = (problem.upper - problem.old) / problem.scale
    start = np.zeros(problem.size)
    evaluation_hz = config.settings.evaluation_hz
    before = tra_conditions(evaluation_matrices(config.system.design(), evaluation_hz),
                            with_damping).residuals[0]
    inside = bool(np.all(lower <= 0.0) and np.all(upper >= 0.0))
    tied = [tie.old for tie in problem.ties]
    unchanged = np.array_equal(problem.all_values(problem.old[None])[0],
                               np.concatenate([problem.old, tied]))
    if problem.size == 0 or (inside and unchanged and np.max(before) < tolerance):
        best, method = start, 'none (already decoupled)' if problem.size else 'none'
    else:
        best, method = _search(objective, start, lower, upper, batched)
    values = problem.final_values(best)
    after = tra_conditions(evaluation_matrices(problem.designs(values[None]), evaluation_hz),
                           with_damping).residuals[0]
    return DecoupleOutcome(problem, values, before, after,
                           bool(np.max(after) < tolerance), method,
                           objective.counter.points, objective.counter.calls,
                           time.perf_counter() - started)


def _search(objective: _Objective, start: np.ndarray, lower: np.ndarray, upper: np.ndarray,
            batched: bool) -> tuple[np.ndarray, str]:
    """Run the stages of the module docstring; return the best free changes and the method."""
    tolerance = objective.tolerance
    target = MARGIN_FRACTION * tolerance
    exact = objective.residuals(0.0)
    best = local_fit(exact, start, lower, upper, batched,
                     max_evaluations=FEASIBILITY_EVALUATIONS).x
    method = 'least_squares'
    if objective.worst(best) > target:
        found = global_search(objective.residuals(target), lower, upper,
                              good_enough=lambda u: objective.worst(u) <= target)
        polished = local_fit(exact, found, lower, upper, batched,
                             max_evaluations=FEASIBILITY_EVALUATIONS).x
        method += ', differential_evolution + least_squares'
        if objective.worst(polished) < objective.worst(best):
            best = polished
    worst = objective.worst(best)
    if worst <= EXACT_FRACTION * tolerance:
        return best, method + ' (exact)'
    if worst >= tolerance:
        return best, method + ' (infeasible)'
    closest = constrained_fit(objective.change, objective.constraints(max(target, worst)),
                              best, lower, upper).x
    if (objective.worst(closest) < tolerance and np.linalg.norm(objective.change(closest))
            < np.linalg.norm(objective.change(best))):
        return closest, method + ', SLSQP (margin)'
    return best, method


def _summary(analysis) -> dict[str, Any]:
    return {'tra': tra_document(analysis),
            'natural_frequencies_hz': [float(f) for f in analysis.undamped.frequency_hz[0]],
            'frf_coupling_ratio': float(analysis.tra.coupling_ratio[0])}


def _message(outcome: DecoupleOutcome, tolerance: float, invalid: str | None) -> str:
    names = ('stiffness', 'damping')
    text = ', '.join(f'{names[i]} residual {value:.3g}'
                     for i, value in enumerate(outcome.residual_after))
    if invalid:
        return f'the design found is not valid: {invalid}'
    if outcome.success:
        return f'decoupled: {text} (tolerance {tolerance:g})'
    return (f'not decoupled within the bounds: best {text} (tolerance {tolerance:g}); '
            'widen the bounds or vary other parameters')


def decouple_document(config: Configuration, variable_specs: Sequence[str],
                      source: str | None = None) -> dict[str, Any]:
    """
    Run decouple and return the ``mount_analysis/decouple/1`` document.

    Parameters
    ----------
    config : Configuration
        The current design.
    variable_specs : sequence of str
        ``NAME=LOW:HIGH``, ``NAME~WIDTH``, ``NAME`` or ``NAME=[-]OTHER`` (ties); empty: the
        defaults of :func:`default_variable_specs`.
    source : str, optional
        Where the configuration came from (recorded in the document).

    Returns
    -------
    dict
        JSON-ready: ``success``, ``message``, ``variables`` (name, unit, low, high, old, new),
        ``ties``, ``changed_parameters`` ({name: {old, new}}, whole parameter values),
        ``residual_before``/``residual_after``, ``before``/``after`` (each with ``tra``
        (``mount_analysis/tra/1``), ``natural_frequencies_hz`` (undamped) and
        ``frf_coupling_ratio``), ``evaluations`` (designs evaluated), ``batched_calls``,
        ``time_s``, ``method`` and ``parameters`` (the whole new flat parameter set).
        ``after`` is None when the design found is not a valid configuration.

    Raises
    ------
    DesignError
        For unusable specifications (a ``ValueError``).

    """
    outcome = solve(config, variable_specs)
    problem = outcome.problem
    parameters = problem.parameters(outcome.values)
    invalid = None
    try:
        after = _summary(analyse(configuration_from_parameters(parameters)))
    except ParameterError as error:
        invalid, after = str(error), None
    tolerance = config.settings.tolerance
    names = ('stiffness', 'damping')
    return {
        'schema': SCHEMA,
        'version': __version__,
        'source': source,
        'success': bool(outcome.success and invalid is None),
        'message': _message(outcome, tolerance, invalid),
        'damping_model': config.system.damping_model,
        'tolerance': float(tolerance),
        'conditions': list(names[:outcome.residual_after.size]),
        'variables': variable_entries(problem, outcome.values),
        'ties': tie_entries(problem, outcome.values),
        'changed_parameters': changed_parameters(config, problem, outcome.values),
        'residual_before': dict(zip(names, map(float, outcome.residual_before))),
        'residual_after': dict(zip(names, map(float, outcome.residual_after))),
        'before': _summary(analyse(config)),
        'after': after,
        'evaluations': outcome.points,
        'batched_calls': outcome.calls,
        'time_s': outcome.seconds,
        'method': outcome.method,
        'parameters': parameters,
    }


def apply_result(document: dict[str, Any]) -> dict[str, Any]:
    """
    Return the parameter changes {name: new value} of a successful decouple document.

    An unsuccessful document gives {} (nothing to apply). The values are whole parameter
    values (lists for arrays), ready for a node's ``set_parameters``.
    """
    if not document.get('success'):
        return {}
    return {name: change['new'] for name, change in document['changed_parameters'].items()}


def result_yaml(document: dict[str, Any], command: str = 'decouple') -> str:
    """
    Return the new design of a decouple (or identify) document as a parameters-file text.

    Parameters
    ----------
    document : dict
        A ``mount_analysis/decouple/1`` or ``mount_analysis/identify/1`` document.
    command : str
        The command named in the header comment.

    Returns
    -------
    str
        A ROS 2 parameters file with a header comment naming the command, the source file
        and the outcome.

    """
    header = (f'# Made by mount-analysis {command} from '
              f'{document.get("source") or "a design"}:\n# {document["message"]}\n')
    return parameters_to_yaml(document['parameters'], header=header)
