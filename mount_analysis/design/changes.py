"""
The design change a solver found, as the decouple and identify documents write it.

Both documents list the free variables (name, unit, bounds, old and new value), the tied
variables (source, sign, old and new value) and the parameters that changed (whole parameter
values, old and new), computed here once for both.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mount_analysis.design.variables import DesignProblem
from mount_analysis.params import Configuration, parameters_from_configuration


def variable_entries(problem: DesignProblem, values: np.ndarray) -> list[dict[str, Any]]:
    """Return, per free variable of ``problem``, name, unit, low, high, old, new (values)."""
    return [{'name': free.variable.name, 'unit': free.variable.unit, 'low': free.low,
             'high': free.high, 'old': free.old, 'new': float(values[i])}
            for i, free in enumerate(problem.free)]


def tie_entries(problem: DesignProblem, values: np.ndarray) -> list[dict[str, Any]]:
    """Return, per tied variable, name, source, sign (+-1), old and new for free ``values``."""
    every = problem.all_values(np.asarray(values, dtype=float)[None])[0]
    return [{'name': tie.variable.name, 'source': tie.source_name,
             'sign': -1 if tie.sign < 0.0 else 1, 'old': tie.old,
             'new': float(every[problem.size + k])}
            for k, tie in enumerate(problem.ties)]


def changed_parameters(config: Configuration, problem: DesignProblem,
                       values: np.ndarray) -> dict[str, dict[str, Any]]:
    """
    Return {parameter: {old, new}} for the whole parameter values the new design changes.

    Parameters
    ----------
    config : Configuration
        The design before the change.
    problem : DesignProblem
        The variables.
    values : numpy.ndarray, shape (n,)
        The free variables' new values.

    """
    old = parameters_from_configuration(config)
    return {name: {'old': old[name], 'new': value}
            for name, value in problem.parameter_changes(values).items() if value != old[name]}
