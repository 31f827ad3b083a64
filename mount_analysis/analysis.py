"""
The main entry point of the analyses: every modal and TRA result of one configuration.

:func:`analyse` runs the undamped and complex modal analyses, the TRA decoupling status and the
non-proportionality index of a :class:`~mount_analysis.params.Configuration`; the JSON documents
of :mod:`mount_analysis.documents` are built from its :class:`Analysis`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from mount_analysis.dynamic_analysis import augmented_modes, InternalMode
from mount_analysis.modal import complex_modes, ComplexModes, undamped_modes, UndampedModes
from mount_analysis.model import SystemMatrices
from mount_analysis.mount_dynamics import dynamic_frequency_response, effective_matrices
from mount_analysis.operating_point import operating_system
from mount_analysis.params import Configuration
from mount_analysis.tra import nonproportionality, NonProportionality, tra_status, TraStatus
from mount_analysis.verdict_scope import verdict_scope, VerdictScope


@dataclass(frozen=True)
class Analysis:
    """Every modal and TRA result of one configuration (batch of one design)."""

    config: Configuration
    matrices: SystemMatrices
    undamped: UndampedModes
    damped: ComplexModes
    tra: TraStatus
    nonproportionality: NonProportionality
    internal_modes: tuple[InternalMode, ...] | None = None
    stable: bool | None = None

    @cached_property
    def scope(self) -> VerdictScope | None:
        """Return where the TRA verdict holds (None for constant linear mounts), once."""
        return verdict_scope(self.config)


def analyse(config: Configuration) -> Analysis:
    """
    Run the modal and TRA analyses of a configuration.

    The model is the one linearised at ``simulation.operating_amplitude_m``
    (:func:`mount_analysis.operating_point.operating_system`; the system itself at 0).
    """
    design = operating_system(config).design()
    if design.has_internal_states:
        return _analyse_dynamic(config)
    matrices = design.matrices()
    undamped = undamped_modes(matrices.M, matrices.K)
    settings = config.settings
    return Analysis(
        config=config,
        matrices=matrices,
        undamped=undamped,
        damped=complex_modes(matrices.M, matrices.K, matrices.C),
        tra=tra_status(matrices, config.system.damping_model, settings.tolerance,
                       settings.band_omega(), modes=undamped),
        nonproportionality=nonproportionality(matrices.M, matrices.K, matrices.C),
    )


def _analyse_dynamic(config: Configuration) -> Analysis:
    """
    Analyse a system with frequency-dependent mounts.

    M, K and C are K(w) = Re K*(w) and C_eq(w) = Im K*(w) / w at ``analysis.evaluation_hz``
    (undamped modes, TRA residuals, non-proportionality); the damped modes are the rigid-body
    modes of the augmented system, its internal modes come separately; the FRF coupling
    ratio uses the exact K*(w).
    """
    design = operating_system(config).design()
    settings = config.settings
    matrices = effective_matrices(design, 2.0 * np.pi * settings.evaluation_hz)
    undamped = undamped_modes(matrices.M, matrices.K)
    damped, internal, stable = augmented_modes(design)
    response = dynamic_frequency_response(design, settings.band_omega())
    return Analysis(
        config=config,
        matrices=matrices,
        undamped=undamped,
        damped=damped,
        tra=tra_status(matrices, 'mount', settings.tolerance, settings.band_omega(),
                       modes=undamped, response=response),
        nonproportionality=nonproportionality(matrices.M, matrices.K, matrices.C),
        internal_modes=internal,
        stable=stable,
    )
