"""
Modes and TRA residuals of a system whose mounts have internal states (Maxwell, track).

The augmented state x = [q, dq/dt, z] of :func:`mount_analysis.mount_dynamics.state_space_model`
has the six rigid-body modes plus one mode per internal degree of freedom. Each pole is sorted
into one or the other by where its eigenvector keeps its energy: the body's kinetic and
potential energy |s|^2 q^H M q + q^H K q against each branch's k |g^T q - z|^2 (plus |s|^2 m_t
|x_f|^2 of a track). The six poles (one per conjugate pair) with the largest body share are
the rigid-body modes; the others are labelled with the branch holding most of their energy.

The TRA residuals of Eqs. (30a,b) of Park & Singh (J. Sound Vib. 313(3-5):841-857, 2008)
need constant K and C: at a frequency w they are taken with K(w) = Re K*(w) and C_eq(w) =
Im K*(w) / w (:func:`mount_analysis.mount_dynamics.effective_matrices`), and
:func:`residuals_over_band` traces them against frequency.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mount_analysis.damping_models import damping_condition_checked
from mount_analysis.modal import column_forms, ComplexModes, TWO_PI
from mount_analysis.modal import _normalise_complex
from mount_analysis.model import DesignArrays
from mount_analysis.mount_dynamics import branch_damping, branch_dynamic_stiffness
from mount_analysis.mount_dynamics import compression_axes, state_space_model
from mount_analysis.tra import eigen_residual, tra_direction

BODY_MODES = 6
LABEL_SHARE = 0.25


@dataclass(frozen=True)
class InternalMode:
    """
    A mode of the augmented system that lives mainly in a mount's branch.

    Attributes
    ----------
    label : str
        The branch holding most of its energy, e.g. ``m1.track`` or ``m2.maxwell[0]``; several
        joined by ``+`` when they share it (each at least a quarter of the largest).
    pole : complex
        Its pole (Im >= 0).
    body_energy_fraction : float
        Share of the mode's energy in the rigid body (0 to 1).

    """

    label: str
    pole: complex
    body_energy_fraction: float

    @property
    def natural_frequency_hz(self) -> float:
        """Return |s| / 2 pi (Hz)."""
        return float(abs(self.pole) / TWO_PI)

    @property
    def damping_ratio(self) -> float:
        """Return -Re(s) / |s| (1 for a real pole)."""
        return float(-self.pole.real / abs(self.pole)) if self.pole != 0 else 0.0


def _energies(design: DesignArrays, poles: np.ndarray, vectors: np.ndarray,
              labels: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Return the body energy (P,), the branch energies (G, P) and the branch labels."""
    matrices = design.matrices().single()
    q = vectors[:6]
    speed2 = np.abs(poles) ** 2
    body = speed2 * column_forms(q.conj()[None], matrices.M[None], q[None])[0].real
    body += column_forms(q.conj()[None], matrices.K[None], q[None])[0].real
    axes = compression_axes(design)[0]
    groups: list[str] = []
    energies: list[np.ndarray] = []
    row = 12
    while row < 12 + len(labels):
        label = labels[row - 12]
        name = label.rsplit('.', 1)[0] if label.endswith('.x_f') else label
        mount = design.mount_names.index(name.split('.')[0])
        compression = axes[mount] @ q
        stiffness, mass = _branch_constants(design, name, mount)
        energy = stiffness * np.abs(compression - vectors[row]) ** 2
        if label.endswith('.x_f'):
            energy = energy + mass * speed2 * np.abs(vectors[row]) ** 2
            row += 1
        row += 1
        groups.append(name)
        energies.append(energy)
    return body, np.array(energies), groups


def _branch_constants(design: DesignArrays, name: str, mount: int) -> tuple[float, float]:
    """Return (k, m) of a branch named ``m1.maxwell[0]`` or ``m1.track``."""
    if name.endswith('.track'):
        return float(design.track[0, mount, 0]), float(design.track[0, mount, 2])
    index = int(name.rsplit('[', 1)[1].rstrip(']'))
    return float(design.maxwell_stiffness[0, mount, index]), 0.0


def augmented_modes(design: DesignArrays) -> tuple[ComplexModes, tuple[InternalMode, ...], bool]:
    """
    Return the rigid-body modes, the internal modes and stability of design 0.

    Returns
    -------
    body : ComplexModes
        The six rigid-body modes of the augmented system (batch of one), as
        :func:`mount_analysis.modal.complex_modes` would give them.
    internal : tuple of InternalMode
        The other modes, by ascending natural frequency.
    stable : bool
        No pole of the augmented system has a positive real part (beyond round-off).

    """
    model = state_space_model(design)
    eigenvalues, vectors = np.linalg.eig(model.system)
    scale = float(np.max(np.abs(eigenvalues)))
    stable = bool(np.all(eigenvalues.real <= 1e-9 * scale))
    keep = np.flatnonzero(np.round(eigenvalues.imag / scale, 12) >= 0.0)
    poles, vectors = eigenvalues[keep], vectors[:, keep]
    body, branch, groups = _energies(design, poles, vectors, model.internal_labels)
    total = body + branch.sum(axis=0)
    fraction = body / np.where(total > 0.0, total, 1.0)
    order = np.argsort(-fraction, kind='stable')
    chosen = order[:BODY_MODES]
    internal = tuple(sorted(
        (InternalMode(_label(groups, branch[:, r]), complex(poles[r]), float(fraction[r]))
         for r in order[BODY_MODES:]),
        key=lambda mode: abs(mode.pole)))
    return _body_modes(design, poles[chosen], vectors[:6, chosen]), internal, stable


def _label(groups: list[str], energies: np.ndarray) -> str:
    """Return the branches holding at least a quarter of the most energetic one's energy."""
    shared = [g for g, e in zip(groups, energies) if e >= LABEL_SHARE * energies.max()]
    return '+'.join(shared)


def _body_modes(design: DesignArrays, poles: np.ndarray, shapes: np.ndarray) -> ComplexModes:
    """Return the chosen rigid-body poles and shapes as ComplexModes (batch of one)."""
    order = np.argsort(np.abs(poles))
    poles, shapes = poles[order][None], shapes[:, order][None]
    mass = design.matrices().M[:1]
    shapes = _normalise_complex(mass, shapes)
    natural = np.abs(poles)
    bilinear = np.abs(column_forms(shapes, mass, shapes))
    return ComplexModes(poles=poles, shapes=shapes, natural_frequency_hz=natural / TWO_PI,
                        damped_frequency_hz=poles.imag / TWO_PI,
                        damping_ratio=-poles.real / np.where(natural == 0.0, 1.0, natural),
                        complexity=np.clip(1.0 - bilinear, 0.0, 1.0))


@dataclass(frozen=True)
class BandResiduals:
    """
    TRA residuals against frequency, from K(w) = Re K*(w) and C_eq(w) = Im K*(w) / w.

    Attributes
    ----------
    frequency_hz : numpy.ndarray, shape (F,)
    stiffness_residual, damping_residual : numpy.ndarray, shape (F,)
        Residuals of Eqs. (30a) and (30b) at each frequency.
    decoupled : numpy.ndarray of bool, shape (F,)
        Both residuals below the tolerance.

    """

    frequency_hz: np.ndarray
    stiffness_residual: np.ndarray
    damping_residual: np.ndarray
    decoupled: np.ndarray


def residuals_over_band(design: DesignArrays, frequency_hz: np.ndarray, tolerance: float,
                        axial_change: np.ndarray | None = None) -> BandResiduals:
    """
    Return the TRA residuals of design 0 at every frequency (Hz), one batch of F.

    ``axial_change`` (F, n), complex, is added to each mount's K*(w) along its compression
    axis (the amplitude models at a torque amplitude, :mod:`mount_analysis.amplitude_band`).
    """
    frequency_hz = np.asarray(frequency_hz, dtype=float)
    single = design if design.size == 1 else design.repeat(1)
    batch = single.repeat(frequency_hz.size)
    matrices = batch.matrices()
    omega = TWO_PI * frequency_hz
    axes = compression_axes(single)[0]
    outer = axes[:, :, None] * axes[:, None, :]
    extra = branch_dynamic_stiffness(single.maxwell_stiffness[0], single.maxwell_damping[0],
                                     single.track[0], omega)
    damping = branch_damping(single.maxwell_stiffness[0], single.maxwell_damping[0],
                             single.track[0], omega)
    if axial_change is not None:
        extra = extra + axial_change.T
        damping = damping + axial_change.T.imag / omega
    stiffness = matrices.K + np.einsum('mf,mij->fij', extra.real, outer)
    viscous = matrices.C + np.einsum('mf,mij->fij', damping, outer)
    direction = tra_direction(matrices.M, matrices.T)
    stiffness_residual = eigen_residual(matrices.M, stiffness, direction)
    damping_residual = eigen_residual(matrices.M, viscous, direction)
    if not damping_condition_checked(design.damping_model) and not design.has_internal_states:
        damping_residual = np.zeros_like(damping_residual)  # proportional: as tra_status
    return BandResiduals(frequency_hz, stiffness_residual, damping_residual,
                         (stiffness_residual < tolerance) & (damping_residual < tolerance))
