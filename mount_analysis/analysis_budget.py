"""
The time budget of a model change: its cost estimated from its size before anything runs.

A model change costs two things: the switch of the stream (the ZOH decomposition of the
augmented state space, made where torque messages are simulated) and the analyses of the new
model (its augmented modes, the FRF over ``analysis.points`` frequencies, the TRA status, the
scene). Both grow with the model's size: the eigen-decompositions as the cube of the total
number of states, the FRF as ``analysis.points`` times the work per frequency (a 6 x 6 solve
plus every mount's branches). :func:`change_cost` estimates both in floating-point
operations from the total states, mounts, branches and points alone, and
:func:`check_change_budget` refuses a model whose estimate exceeds :data:`SWITCH_BUDGET_S` or
:data:`ANALYSIS_BUDGET_S` at :data:`REFERENCE_FLOP_RATE`. The constants are operation
counts of the leading terms (the eigen-decompositions with their LAPACK constant) and effective
counts of the rest (Python loops per state, numpy work per frequency), chosen on a 2-core
machine under a load average of 10 to 12 so that the estimate stays above the time taken
there in most cases; on a quiet machine it is pessimistic. With the state bound of
:mod:`mount_analysis.state_bounds` (at most 128 internal states, 140 in all) the switch is
estimated at most 0.50 s; 64 mounts with 128 internal states are analysed within the budget at
400 ``analysis.points`` and refused at 10,000 (estimated 5.9 s; the analysis itself runs in a
worker process, off the torque path, and bench/bench_parameter_change_stream.py measures what
both cost the stream).
"""

from __future__ import annotations

from dataclasses import dataclass

from mount_analysis.branch_arrays import branch_structure, MountList
from mount_analysis.parameter_specs import ParameterError

RIGID_BODY_STATES = 12
"""States of the rigid body: q and dq/dt."""
TRACK_STATES = 2
"""States of one inertia track: its fluid displacement and velocity."""
REFERENCE_FLOP_RATE = 5e8
"""Floating-point operations per second assumed for the estimate (one busy core, pessimistic)."""
SWITCH_BUDGET_S = 0.5
"""
Longest estimated stream switch (ZOH decomposition) of an accepted change, in seconds.

Half of what the torque queue (keep-last 1000) holds at 1 kHz: a switch within the budget
loses no message at that rate.
"""
ANALYSIS_BUDGET_S = 2.0
"""
Longest estimated analysis (modes, FRF, TRA, scene) of an accepted change, in seconds.

The analysis runs in a process of its own, off the torque path; the budget bounds how long the
services wait for the new model's documents and the CPU a change takes from the stream.
"""
EIGEN_FLOPS_PER_CUBE = 40.0
"""Operations per n**3 of a real nonsymmetric eigen-decomposition with vectors and inverse."""
FLOPS_PER_STATE = 1e6
"""Operations per state of building the state space and its caches (Python loops included)."""
SOLVE_FLOPS_PER_FREQUENCY = 3e4
"""Operations per frequency of the rigid body's 6 x 6 solve, the FRF and its TRA measures."""
MOUNT_FLOPS_PER_FREQUENCY = 3e3
"""Operations per frequency and mount: its branches' sum and its rank-one update."""
BRANCH_FLOPS_PER_FREQUENCY = 500.0
"""Operations per frequency and branch (Maxwell branch or track): its complex stiffness."""


@dataclass(frozen=True)
class ChangeCost:
    """
    The estimated cost of switching to a model and analysing it.

    Attributes
    ----------
    states, mounts, branches, points : int
        Total states of the augmented state space, mounts, branches (Maxwell branches and
        tracks) and ``analysis.points``.
    switch_flops, analysis_flops : float
        Estimated operations of the stream switch and of the analyses.

    """

    states: int
    mounts: int
    branches: int
    points: int
    switch_flops: float
    analysis_flops: float

    @property
    def switch_s(self) -> float:
        """Return the estimated stream switch at :data:`REFERENCE_FLOP_RATE`, in seconds."""
        return self.switch_flops / REFERENCE_FLOP_RATE

    @property
    def analysis_s(self) -> float:
        """Return the estimated analysis at :data:`REFERENCE_FLOP_RATE`, in seconds."""
        return self.analysis_flops / REFERENCE_FLOP_RATE


def change_cost(system: MountList, points: int) -> ChangeCost:
    """
    Estimate the cost of switching the stream to ``system`` and analysing it.

    Parameters
    ----------
    system : MountList
        The would-be model (a :class:`~mount_analysis.model.MountingSystem`).
    points : int
        ``analysis.points``: the frequencies of the FRF.

    Returns
    -------
    ChangeCost
        The sizes and the estimated operations.

    """
    structure = branch_structure(system)
    maxwell = sum(count for count, _ in structure)
    tracks = sum(1 for _, track in structure if track)
    states = RIGID_BODY_STATES + maxwell + TRACK_STATES * tracks
    switch = EIGEN_FLOPS_PER_CUBE * float(states) ** 3 + FLOPS_PER_STATE * states
    mounts = len(structure)
    per_frequency = (SOLVE_FLOPS_PER_FREQUENCY + MOUNT_FLOPS_PER_FREQUENCY * mounts
                     + BRANCH_FLOPS_PER_FREQUENCY * (maxwell + tracks))
    return ChangeCost(states=states, mounts=mounts, branches=maxwell + tracks, points=points,
                      switch_flops=switch, analysis_flops=switch + per_frequency * points)


def check_change_budget(system: MountList, points: int) -> ChangeCost:
    """
    Refuse a model whose switch or analysis is over the time budget of a change.

    Parameters
    ----------
    system : MountList
        The would-be model.
    points : int
        ``analysis.points``.

    Returns
    -------
    ChangeCost
        The estimate, when within the budget.

    Raises
    ------
    ParameterError
        Naming ``analysis.points`` when the FRF makes most of an analysis over the budget,
        else ``mount_names``; the reason gives the estimate, the budget and the sizes.

    """
    cost = change_cost(system, points)
    sizes = (f'{cost.states} states, {cost.mounts} mounts, {cost.branches} branches, '
             f'{cost.points} analysis.points')
    if cost.switch_s > SWITCH_BUDGET_S:
        raise ParameterError('mount_names', (
            f'the stream switch would take about {cost.switch_s:.3g} s, over the budget of '
            f'{SWITCH_BUDGET_S:g} s ({sizes})'))
    if cost.analysis_s > ANALYSIS_BUDGET_S:
        blamed = 'analysis.points' if cost.analysis_flops > 2.0 * cost.switch_flops \
            else 'mount_names'
        raise ParameterError(blamed, (
            f'the analysis would take about {cost.analysis_s:.3g} s, over the budget of '
            f'{ANALYSIS_BUDGET_S:g} s ({sizes})'))
    return cost
