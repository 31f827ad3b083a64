"""
Parameter sweeps: a handful of designs analysed in one batched call and compared side by side.

A sweep is either one configuration with one or more varied variables (``NAME=V1,V2,...``, the
lists zipped: design k takes the k-th value of every list), or several configurations (one
design each). Variable names are those of :mod:`mount_analysis.design.variables`, e.g.
``mounts.m1.damping_scale`` (a factor on all three damping rates of mount m1, 1 for the
nominal design) or ``mounts.m1.position[2]``.

The paper's Fig. 9 (Park & Singh, J. Sound Vib. 313(3-5):841-857, 2008) varies one mount's
damping by 1, 3 and 10 times its nominal value and quotes the non-proportionality index sigma
of Eq. (31) "normalised with respect to the maximum value": :attr:`SweepResult.sigma_relative`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from mount_analysis import __version__
from mount_analysis.design.variables import apply_values, current_value, DesignError
from mount_analysis.design.variables import parameter_changes, parse_variable
from mount_analysis.modal import complex_modes, ComplexModes, undamped_modes, UndampedModes
from mount_analysis.model import DesignArrays, DOF_NAMES, SystemMatrices
from mount_analysis.params import Configuration, configuration_from_parameters, ParameterError
from mount_analysis.params import parameters_from_configuration
from mount_analysis.response import frequency_response, impulse_response, TimeResponse
from mount_analysis.tra import nonproportionality, NonProportionality, tra_status, TraStatus

SCHEMA = 'mount_analysis/sweep/1'
MAX_DESIGNS = 10


def parse_sweep(specs: Sequence[str], config: Configuration) -> list[tuple[str, list[float]]]:
    """
    Parse ``NAME=V1,V2,...`` specifications; every list must have the same length.

    Raises
    ------
    DesignError
        Unknown variable, a value that is not a number, or lists of different lengths.

    """
    parsed = []
    for spec in specs:
        name, sep, values = spec.partition('=')
        if not sep or not values.strip():
            raise DesignError(spec, 'expected NAME=V1,V2,... '
                              '(e.g. mounts.m1.damping_scale=1,3,10)')
        parse_variable(name, config)
        try:
            numbers = [float(value) for value in values.split(',')]
        except ValueError:
            raise DesignError(name.strip(), f'values must be numbers, got {values!r}') from None
        parsed.append((name.strip(), numbers))
    lengths = {len(values) for _, values in parsed}
    if len(lengths) > 1:
        raise DesignError(parsed[0][0], 'every --vary list needs the same number of values, '
                          f'got {sorted(lengths)}')
    if lengths and lengths.pop() > MAX_DESIGNS:
        raise DesignError(parsed[0][0], f'at most {MAX_DESIGNS} designs per sweep')
    return parsed


def _separate_dampers(config: Configuration) -> frozenset[tuple[int, str]]:
    """Return the (mount, field) pairs whose damper does not follow its spring."""
    pairs = set()
    for j, mount in enumerate(config.system.mounts):
        if mount.damper_position is not None:
            pairs.add((j, 'damper_position'))
        if mount.damper_orientation_deg is not None:
            pairs.add((j, 'damper_orientation_deg'))
    return frozenset(pairs)


def varied_designs(config: Configuration,
                   sweep: Sequence[tuple[str, list[float]]]) -> tuple[list[str], DesignArrays]:
    """
    Return the labels and the batch of designs of a one-configuration sweep.

    Every design must pass the rules of a parameters file (bounds, a valid model), as if it
    had been written as one.

    Parameters
    ----------
    config : Configuration
        The nominal design.
    sweep : sequence of (name, values)
        From :func:`parse_sweep`.

    Returns
    -------
    labels : list of str
        ``name=value`` of each design (all varied variables).
    designs : DesignArrays
        One design per value.

    """
    variables = [parse_variable(name, config) for name, _ in sweep]
    for variable in variables:
        current_value(variable, config)  # raises for an undefined ratio
    values = np.array([values for _, values in sweep], dtype=float).T
    labels = [', '.join(f'{name.removeprefix("mounts.")}={value:g}'
                        for (name, _), value in zip(sweep, row)) for row in values]
    designs = apply_values(config.system.design(), variables, values, _separate_dampers(config))
    parameters = parameters_from_configuration(config)
    for row, label in enumerate(labels):
        try:  # the rules of a parameters file, model checks included
            configuration_from_parameters(
                {**parameters, **parameter_changes(config, variables, designs, row)})
        except ParameterError as error:
            raise DesignError(error.parameter, f'{error.rule} (design {label})') from None
    return labels, designs


def stacked_designs(configs: Sequence[Configuration]) -> DesignArrays:
    """
    Return several configurations as one batch.

    Raises
    ------
    DesignError
        When they differ in their mount names or damping model (they cannot be batched).

    """
    try:
        return DesignArrays.from_systems([config.system for config in configs])
    except ValueError as error:
        raise DesignError('CONFIG', str(error)) from None


@dataclass(frozen=True)
class SweepResult:
    """
    The analyses of a sweep's designs (batch axis N = number of designs).

    Attributes
    ----------
    labels : tuple of str
    matrices : SystemMatrices
    undamped : UndampedModes
    damped : ComplexModes
    tra : TraStatus
    nonproportionality : NonProportionality
    frequency_hz : numpy.ndarray, shape (F,)
    response : numpy.ndarray, shape (N, F, 6), complex
        Response to a unit torque about the torque axis (m, rad per N m).

    """

    labels: tuple[str, ...]
    matrices: SystemMatrices
    undamped: UndampedModes
    damped: ComplexModes
    tra: TraStatus
    nonproportionality: NonProportionality
    frequency_hz: np.ndarray
    response: np.ndarray

    @property
    def sigma_relative(self) -> np.ndarray:
        """Return sigma of Eq. (31) over the largest sigma of the sweep (0 when all are 0)."""
        sigma = self.nonproportionality.sigma
        largest = float(sigma.max())
        return sigma / largest if largest > 0.0 else np.zeros_like(sigma)

    def impulse_responses(self, duration: float, dt: float) -> list[TimeResponse]:
        """Return every design's response to a 1 N m s torque impulse (exact ZOH)."""
        m = self.matrices
        return [impulse_response(SystemMatrices(m.M[k], m.K[k], m.C[k], m.T[k]), duration, dt)
                for k in range(len(self.labels))]


def run_sweep(labels: Sequence[str], designs: DesignArrays, tolerance: float,
              band_omega: np.ndarray, frequency_hz: np.ndarray) -> SweepResult:
    """
    Analyse every design of a sweep at once (batched modes, TRA status, sigma and FRF).

    Parameters
    ----------
    labels : sequence of str
        One per design.
    designs : DesignArrays
        The batch.
    tolerance : float
        TRA residual tolerance.
    band_omega : numpy.ndarray
        Angular frequencies of the TRA's FRF coupling ratio (rad/s).
    frequency_hz : numpy.ndarray
        Frequencies of the FRF (Hz).

    Returns
    -------
    SweepResult

    """
    matrices = designs.matrices()
    undamped = undamped_modes(matrices.M, matrices.K)
    omega = 2.0 * np.pi * np.asarray(frequency_hz, dtype=float)
    return SweepResult(
        labels=tuple(labels), matrices=matrices, undamped=undamped,
        damped=complex_modes(matrices.M, matrices.K, matrices.C),
        tra=tra_status(matrices, designs.damping_model, tolerance, band_omega, modes=undamped),
        nonproportionality=nonproportionality(matrices.M, matrices.K, matrices.C),
        frequency_hz=np.asarray(frequency_hz, dtype=float),
        response=frequency_response(matrices.M, matrices.K, matrices.C, matrices.T, omega))


def sweep_document(result: SweepResult) -> dict[str, Any]:
    """Return ``mount_analysis/sweep/1``: per design its modes, TRA status and sigma."""
    designs = []
    for k, label in enumerate(result.labels):
        designs.append({
            'label': label,
            'undamped_frequency_hz': result.undamped.frequency_hz[k].tolist(),
            'natural_frequency_hz': result.damped.natural_frequency_hz[k].tolist(),
            'damped_frequency_hz': result.damped.damped_frequency_hz[k].tolist(),
            'damping_ratio': result.damped.damping_ratio[k].tolist(),
            'stiffness_residual': float(result.tra.stiffness_residual[k]),
            'damping_residual': float(result.tra.damping_residual[k]),
            'frf_coupling_ratio': float(result.tra.coupling_ratio[k]),
            'tra_etra_angle_deg': float(result.tra.elastic.angle_deg[k]),
            'decoupled': bool(result.tra.decoupled[k]),
            'nonproportionality_index': float(result.nonproportionality.sigma[k]),
            'nonproportionality_index_relative': float(result.sigma_relative[k]),
            'nonproportionality_index_normalised':
                float(result.nonproportionality.normalised[k]),
        })
    return {'schema': SCHEMA, 'version': __version__, 'dof_names': list(DOF_NAMES),
            'designs': designs}
