"""
Bounded least squares on batched residual functions, with a global fallback.

The residual functions here take a whole batch of points, ``u`` of shape (S, n), and return
residual vectors of shape (S, m): a finite-difference Jacobian is then one call on 2n points,
and a differential-evolution population is one call too.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from scipy.optimize import differential_evolution, least_squares, minimize, OptimizeResult

BatchedResiduals = Callable[[np.ndarray], np.ndarray]
JACOBIAN_STEP = 1e-6


class CountedResiduals:
    """
    A batched residual function that counts its calls and the points it evaluated.

    Parameters
    ----------
    function : callable
        u (S, n) -> residuals (S, m).

    """

    def __init__(self, function: BatchedResiduals) -> None:
        self.function = function
        self.points = 0
        self.calls = 0

    def __call__(self, u: np.ndarray) -> np.ndarray:
        """Evaluate a batch of points."""
        u = np.atleast_2d(u)
        self.points += u.shape[0]
        self.calls += 1
        return self.function(u)


def batched_jacobian(function: BatchedResiduals, u: np.ndarray,
                     step: float = JACOBIAN_STEP) -> np.ndarray:
    """Return the central-difference Jacobian (m, n) at u (n,) from one batched call."""
    n = u.size
    offsets = step * np.eye(n)
    values = function(np.concatenate([u + offsets, u - offsets]))
    return ((values[:n] - values[n:]) / (2.0 * step)).T


def local_fit(function: BatchedResiduals, start: np.ndarray, lower: np.ndarray,
              upper: np.ndarray, batched: bool = True,
              max_evaluations: int | None = None, tolerance: float = 1e-8) -> OptimizeResult:
    """
    Minimise the sum of squares of ``function`` within bounds from ``start``.

    Parameters
    ----------
    function : callable
        Batched residuals, u (S, n) -> (S, m).
    start, lower, upper : numpy.ndarray, shape (n,)
        Starting point (clipped into the bounds) and bounds.
    batched : bool
        Use :func:`batched_jacobian` (one call per Jacobian); False: scipy's default
        2-point differences, one call per point (the baseline of the benchmark).
    max_evaluations : int, optional
        Limit of residual evaluations (scipy's ``max_nfev``; default 100 n).
    tolerance : float
        scipy's ``ftol``, ``xtol`` and ``gtol``.

    Returns
    -------
    scipy.optimize.OptimizeResult
        Of :func:`scipy.optimize.least_squares`.

    """
    start = np.clip(start, lower, upper)

    def single(u: np.ndarray) -> np.ndarray:
        return function(u[None])[0]

    jacobian = (lambda u: batched_jacobian(function, u)) if batched else '2-point'
    return least_squares(single, start, jac=jacobian, bounds=(lower, upper), method='trf',
                         max_nfev=max_evaluations, ftol=tolerance, xtol=tolerance,
                         gtol=tolerance)


def global_search(function: BatchedResiduals, lower: np.ndarray, upper: np.ndarray,
                  good_enough: Callable[[np.ndarray], bool], seed: int = 0,
                  max_generations: int = 60) -> np.ndarray:
    """
    Search the whole box with differential evolution (one batched call per generation).

    Parameters
    ----------
    function : callable
        Batched residuals; the sum of their squares is minimised.
    lower : numpy.ndarray, shape (n,)
        Lower bounds.
    upper : numpy.ndarray, shape (n,)
        Upper bounds.
    good_enough : callable
        Stops the search early when it returns True for the best point so far.
    seed : int
        Seed of the population (the search is reproducible).
    max_generations : int
        Largest number of generations.

    Returns
    -------
    numpy.ndarray, shape (n,)
        The best point found.

    """
    def cost(population: np.ndarray) -> np.ndarray:
        return np.sum(function(population.T) ** 2, axis=-1)

    def stop(intermediate_result: OptimizeResult) -> bool:
        return good_enough(intermediate_result.x)

    result = differential_evolution(cost, list(zip(lower, upper)), vectorized=True,
                                    updating='deferred', polish=False, seed=seed,
                                    maxiter=max_generations, tol=1e-10, callback=stop)
    return result.x


def constrained_fit(change: BatchedResiduals, constraints: BatchedResiduals,
                    start: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> OptimizeResult:
    """
    Minimise |change(u)|^2 subject to constraints(u) >= 0 within bounds (SLSQP).

    Parameters
    ----------
    change, constraints : callable
        Batched, u (S, n) -> (S, m) and (S, c); derivatives by :func:`batched_jacobian`.
    start, lower, upper : numpy.ndarray, shape (n,)
        Starting point (clipped into the bounds) and bounds.

    Returns
    -------
    scipy.optimize.OptimizeResult
        Of :func:`scipy.optimize.minimize`.

    """
    def cost(u: np.ndarray) -> float:
        return float(np.sum(change(u[None])[0] ** 2))

    def gradient(u: np.ndarray) -> np.ndarray:
        return 2.0 * batched_jacobian(change, u).T @ change(u[None])[0]

    condition = {'type': 'ineq', 'fun': lambda u: constraints(u[None])[0],
                 'jac': lambda u: batched_jacobian(constraints, u)}
    return minimize(cost, np.clip(start, lower, upper), jac=gradient, method='SLSQP',
                    bounds=list(zip(lower, upper)), constraints=[condition],
                    options={'maxiter': 100, 'ftol': 1e-10})
