"""
The main entry point of the analyses: every modal and TRA result of one configuration.

:func:`analyse` runs the undamped and complex modal analyses, the TRA decoupling status and the
non-proportionality index of a :class:`~mount_analysis.params.Configuration`; the JSON documents
of :mod:`mount_analysis.documents` are built from its :class:`Analysis`.
"""

from __future__ import annotations

from dataclasses import dataclass

from mount_analysis.modal import complex_modes, ComplexModes, undamped_modes, UndampedModes
from mount_analysis.model import SystemMatrices
from mount_analysis.params import Configuration
from mount_analysis.tra import nonproportionality, NonProportionality, tra_status, TraStatus


@dataclass(frozen=True)
class Analysis:
    """Every modal and TRA result of one configuration (batch of one design)."""

    config: Configuration
    matrices: SystemMatrices
    undamped: UndampedModes
    damped: ComplexModes
    tra: TraStatus
    nonproportionality: NonProportionality


def analyse(config: Configuration) -> Analysis:
    """Run the modal and TRA analyses of a configuration."""
    matrices = config.system.design().matrices()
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
