"""
The bounds of a model's augmented state space and of its cost; no ROS.

The node simulates the augmented state x = [q, dq/dt, internal states] of
:func:`mount_analysis.mount_dynamics.state_space_model` exactly, by its eigen-decomposition or
the matrix exponential of its state matrix A. Both are only well defined, and affordable per
torque message, when

- there are at most :data:`~mount_analysis.parameter_table.MAX_INTERNAL_STATES` internal
  states (one per Maxwell branch, one or two per inertia track; at most
  :data:`~mount_analysis.parameter_table.MAX_BRANCHES` Maxwell branches per mount);
- every branch's time constants (Maxwell c / k; track c_t / k_t without fluid mass, m_t / c_t
  and sqrt(m_t / k_t) with it) are at least
  :data:`~mount_analysis.parameter_table.MIN_TIME_CONSTANT_S`: a shorter one is a pole
  beyond 1 / MIN_TIME_CONSTANT_S rad/s (``maxwell_damping: [1e-300]`` would be a pole at
  -1e310, an infinite A);
- A is finite and so are its eigenvalues, each of magnitude at most 1 / MIN_TIME_CONSTANT_S.

:func:`check_state_space` refuses any other model with a
:class:`~mount_analysis.parameter_specs.ParameterError` naming the parameter.
"""

from __future__ import annotations

import math

import numpy as np

from mount_analysis.model import MountingSystem
from mount_analysis.mount_dynamics import state_space_model
from mount_analysis.parameter_specs import ParameterError
from mount_analysis.parameter_table import MAX_INTERNAL_STATES, MIN_TIME_CONSTANT_S
from mount_analysis.parameter_table import mount_parameter_name

MAX_RATE = 1.0 / MIN_TIME_CONSTANT_S


def _time_constant(numerator: float, denominator: float) -> float:
    """Return numerator / denominator without overflow or underflow (inf for 0 / 0)."""
    if denominator == 0.0:
        return math.inf
    try:
        return numerator / denominator
    except OverflowError:
        return math.inf


def branch_time_constants(stiffness: float, damping: float, mass: float) -> list[float]:
    """
    Return the time constants (s) of one branch that transmits force.

    Parameters
    ----------
    stiffness, damping, mass : float
        A Maxwell branch (k, c, 0) or an inertia track (k_t, c_t, m_t).

    Returns
    -------
    list of float
        c / k without mass; m / c (when c > 0) and sqrt(m / k) with it.

    """
    if mass == 0.0:
        return [_time_constant(damping, stiffness)]
    constants = [math.sqrt(_time_constant(mass, stiffness))]
    if damping > 0.0:
        constants.append(_time_constant(mass, damping))
    return constants


def _check_branches(system: MountingSystem) -> None:
    """Refuse a branch with a time constant below MIN_TIME_CONSTANT_S, and too many states."""
    states = 0
    for mount in system.mounts:
        for k, c in zip(mount.maxwell_stiffness, mount.maxwell_damping):
            if k > 0.0 and c > 0.0:
                states += 1
                if _time_constant(float(c), float(k)) < MIN_TIME_CONSTANT_S:
                    raise ParameterError(
                        mount_parameter_name(mount.name, 'maxwell_damping'),
                        f'the time constant c / k of a branch is {c / k:.3g} s (k = {k:g} '
                        f'N/m, c = {c:g} N s/m); at least {MIN_TIME_CONSTANT_S:g} s')
        if len(mount.track):
            k, c, m = (float(v) for v in mount.track)
            if k > 0.0 and (c > 0.0 or m > 0.0):
                states += 2 if m > 0.0 else 1
                shortest = min(branch_time_constants(k, c, m))
                if not shortest >= MIN_TIME_CONSTANT_S:
                    raise ParameterError(
                        mount_parameter_name(mount.name, 'track'),
                        f'a time constant of the track is {shortest:.3g} s; at least '
                        f'{MIN_TIME_CONSTANT_S:g} s')
    if states > MAX_INTERNAL_STATES:
        raise ParameterError(
            'mounts', f'the Maxwell branches and tracks add {states} internal states; at most '
            f'{MAX_INTERNAL_STATES} in all')


def check_state_space(system: MountingSystem) -> None:
    """
    Refuse a model whose augmented state space is out of bounds (see the module docstring).

    Parameters
    ----------
    system : MountingSystem
        A model whose M, K and C are finite.

    Raises
    ------
    ParameterError
        Naming the branch parameter, or ``mounts`` for the whole state space.

    """
    _check_branches(system)
    with np.errstate(all='ignore'):
        model = state_space_model(system.design())
        matrix = model.system
        if not np.isfinite(matrix).all():
            raise ParameterError('mounts', 'the state matrix of the model is not finite')
        try:
            poles = np.linalg.eigvals(matrix)
        except np.linalg.LinAlgError as error:
            raise ParameterError('mounts', f'the state matrix has no eigenvalues ({error})') \
                from None
    if not np.isfinite(poles).all():
        raise ParameterError('mounts', 'the poles of the model are not finite')
    fastest = float(np.max(np.abs(poles), initial=0.0))
    if fastest > MAX_RATE:
        raise ParameterError(
            'mounts', f'the fastest pole of the model is {fastest:.3g} rad/s (a time constant '
            f'of {1.0 / fastest:.3g} s); at most {MAX_RATE:g} rad/s')
