"""
The damping models: one entry each, and everything the package needs to know about one.

An entry says how each mount's C_i and the body's own part of C are built (so that C = sum
C_i + body part and the mount forces still sum to the total), whether C is proportional (then
the damping condition Eq. (30b) of Park & Singh, J. Sound Vib. 313(3-5):841-857, 2008
follows from Eq. (30a) and is not checked by ``tra_status``, ``decouple`` or the report),
whether it is built from the mounts' damping rates c (then a tolerance study may vary them),
and the texts of the parameter table and of the design report. The model (``damping.model``),
the TRA status, decouple, the band residuals, the tolerance study, the parameter table and the
report read this table and nothing else.

Adding a model is adding one entry to :data:`DAMPING_MODELS`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Protocol

import numpy as np


class DampedDesign(Protocol):
    """What a damping model builds C from: a batch of designs (``model.DesignArrays``)."""

    rayleigh: np.ndarray

    def mass_matrix(self) -> np.ndarray:
        """Return M, shape (N, 6, 6)."""

    def mount_stiffness_matrices(self) -> np.ndarray:
        """Return each mount's K_i, shape (N, n, 6, 6)."""

    def mount_damper_matrices(self) -> np.ndarray:
        """Return each mount damper's C_i of Eq. (10b), shape (N, n, 6, 6)."""


@dataclass(frozen=True)
class DampingModel:
    """
    One damping model: how it builds C, and how the analyses treat that C.

    Attributes
    ----------
    name : str
        The value of ``damping.model`` (public interface: keep it).
    proportional : bool
        Whether C is a combination of M and K for every design (then Eq. (30b) follows from
        Eq. (30a) and adds no condition of its own); False: Eq. (30b) must be checked.
    from_mount_dampers : bool
        Whether C is built from the mounts' damping rates c (a tolerance on c means something).
    mount_damping : callable
        ``mount_damping(design) -> (N, n, 6, 6)``: each mount's C_i (its part of C, so that
        C_i dq/dt is the wrench it puts into the chassis).
    body_damping : callable or None
        ``body_damping(design) -> (N, 6, 6)``: the part of C that acts on the body directly and
        goes through no mount (None: there is none).
    parameter_help : str
        The model in the description of ``damping.model``.
    describe : callable
        ``describe(rayleigh) -> str``: the model in the design report, given the Rayleigh
        coefficients (alpha, beta).

    """

    name: str
    proportional: bool
    from_mount_dampers: bool
    mount_damping: Callable[[DampedDesign], np.ndarray]
    body_damping: Callable[[DampedDesign], np.ndarray] | None
    parameter_help: str
    describe: Callable[[tuple[float, float]], str]

    @property
    def damping_condition_checked(self) -> bool:
        """Whether the damping condition Eq. (30b) is checked (C non-proportional)."""
        return not self.proportional


def _no_mount_damping(design: DampedDesign) -> np.ndarray:
    """Return C_i = 0 for every mount."""
    shape = design.mount_stiffness_matrices().shape
    return np.zeros(shape)


def _rayleigh_mount_damping(design: DampedDesign) -> np.ndarray:
    """Return beta K_i: the mounts carry the beta K part of Rayleigh damping."""
    return design.rayleigh[:, 1, None, None, None] * design.mount_stiffness_matrices()


def _rayleigh_body_damping(design: DampedDesign) -> np.ndarray:
    """Return alpha M: it acts on the body directly."""
    return design.rayleigh[:, 0, None, None] * design.mass_matrix()


def _describe_rayleigh(rayleigh: tuple[float, float]) -> str:
    return ('Rayleigh, C = alpha M + beta K with alpha = {:g} 1/s, '
            'beta = {:g} s'.format(*rayleigh))


DAMPING_MODELS: dict[str, DampingModel] = {model.name: model for model in (
    DampingModel('mount', proportional=False, from_mount_dampers=True,
                 mount_damping=lambda design: design.mount_damper_matrices(),
                 body_damping=None,
                 parameter_help="mount (from the mounts' c values)",
                 describe=lambda rayleigh: "from the mounts' dampers "
                                           '(non-proportional in general)'),
    DampingModel('rayleigh', proportional=True, from_mount_dampers=False,
                 mount_damping=_rayleigh_mount_damping, body_damping=_rayleigh_body_damping,
                 parameter_help='rayleigh (alpha M + beta K)', describe=_describe_rayleigh),
    DampingModel('none', proportional=True, from_mount_dampers=False,
                 mount_damping=_no_mount_damping, body_damping=None,
                 parameter_help='none', describe=lambda rayleigh: 'none (C = 0)'),
)}
DEFAULT_DAMPING_MODEL = 'mount'


def lookup_damping_model(name: str) -> DampingModel:
    """
    Return the damping model called ``name``.

    Raises
    ------
    ValueError
        For a name that is not in :data:`DAMPING_MODELS`.

    """
    try:
        return DAMPING_MODELS[name]
    except KeyError:
        raise ValueError(f'unknown damping model {name!r}; '
                         f'expected one of {", ".join(DAMPING_MODELS)}') from None


def damping_model_help() -> str:
    """Return the description of the ``damping.model`` parameter, from the models."""
    texts = [model.parameter_help for model in DAMPING_MODELS.values()]
    listed = ', '.join(texts[:-1]) + ' or ' + texts[-1] if len(texts) > 1 else texts[0]
    return f'Damping model: {listed}.'


def damping_condition_checked(name: str) -> bool:
    """Return whether Eq. (30b) is checked for the model called ``name`` (non-proportional)."""
    return lookup_damping_model(name).damping_condition_checked


def mount_damper_models() -> tuple[str, ...]:
    """Return the names of the models built from the mounts' damping rates c."""
    return tuple(name for name, model in DAMPING_MODELS.items() if model.from_mount_dampers)
