"""
Undamped modes with kinetic-energy distribution, and complex (damped) modes.

All functions take batches: M, K, C of shape (N, 6, 6). Mode shapes are columns:
``shapes[n, :, r]`` is mode r of design n.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mount_analysis.response import state_space

TWO_PI = 2.0 * np.pi
# An undamped eigenvalue w^2 below this fraction of the largest is a rigid-body (zero) mode.
RIGID_FRACTION = 1e-9


@dataclass(frozen=True)
class UndampedModes:
    """
    Solution of K u = w^2 M u.

    Attributes
    ----------
    eigenvalues : numpy.ndarray, shape (N, 6)
        w^2 (rad^2/s^2), ascending.
    frequency_hz : numpy.ndarray, shape (N, 6)
        w / 2 pi; a negative eigenvalue (an unstable, non-positive-definite K) gives a
        negative frequency -sqrt(|w^2|) / 2 pi so that it cannot be mistaken for a mode.
    shapes : numpy.ndarray, shape (N, 6, 6)
        Mass-normalised mode shapes (u^T M u = 1) as columns, sign fixed so that the largest
        kinetic-energy entry is positive.
    ked_percent : numpy.ndarray, shape (N, 6, 6)
        Kinetic-energy distribution E[n, j, r] in percent: dof j of mode r. Columns sum to 100.

    """

    eigenvalues: np.ndarray
    frequency_hz: np.ndarray
    shapes: np.ndarray
    ked_percent: np.ndarray

    @property
    def dominant_dof(self) -> np.ndarray:
        """Index of the dof holding most kinetic energy, per mode, shape (N, 6)."""
        return np.argmax(self.ked_percent, axis=1)


def _once_if_shared(matrices: np.ndarray, function) -> np.ndarray:
    """
    Apply a per-matrix ``function`` to a batch, once when every matrix equals the first.

    Tolerance studies vary the mounts and keep the body, so the mass matrix is usually the
    same for the whole batch: factorising it once saves a LAPACK call per design.
    """
    if matrices.shape[0] > 1 and np.array_equal(
            matrices, np.broadcast_to(matrices[:1], matrices.shape)):
        return np.broadcast_to(function(matrices[:1]), matrices.shape)
    return function(matrices)


def column_forms(left: np.ndarray, matrix: np.ndarray, right: np.ndarray) -> np.ndarray:
    """Return left[:, r]^T X right[:, r] for every column r (batched), shape (N, m)."""
    return (left * (matrix @ right)).sum(axis=-2)


def vector_forms(left: np.ndarray, matrix: np.ndarray, right: np.ndarray) -> np.ndarray:
    """Return left^T X right for vectors of shape (N, 6) (batched), shape (N,)."""
    return (left * (matrix @ right[..., None])[..., 0]).sum(axis=-1)


def inverse_mass_cholesky(mass: np.ndarray) -> np.ndarray:
    """Return L^-1 for the lower Cholesky factor L of M = L L^T (batched)."""
    return _once_if_shared(mass, lambda m: np.linalg.inv(np.linalg.cholesky(m)))


def mass_inverse(mass: np.ndarray) -> np.ndarray:
    """Return M^-1 (batched)."""
    return _once_if_shared(mass, np.linalg.inv)


def mass_normalised(matrix: np.ndarray, inverse_chol: np.ndarray) -> np.ndarray:
    """Return L^-1 X L^-T, the mass-normalised form of a symmetric matrix X (batched)."""
    return inverse_chol @ matrix @ np.swapaxes(inverse_chol, -1, -2)


def kinetic_energy_distribution(mass: np.ndarray, shapes: np.ndarray) -> np.ndarray:
    """Return E[j, r] = u[j, r] (M u_r)[j] / (u_r^T M u_r) * 100 for real shapes (batched)."""
    momentum = mass @ shapes
    energy = shapes * momentum
    return 100.0 * energy / energy.sum(axis=-2, keepdims=True)


def undamped_modes(mass: np.ndarray, stiffness: np.ndarray) -> UndampedModes:
    """
    Solve the generalised symmetric eigenproblem K u = w^2 M u for a batch.

    Parameters
    ----------
    mass : numpy.ndarray, shape (N, 6, 6)
        Mass matrices (symmetric positive definite).
    stiffness : numpy.ndarray, shape (N, 6, 6)
        Stiffness matrices (symmetric).

    Returns
    -------
    UndampedModes

    """
    inverse_chol = inverse_mass_cholesky(mass)
    eigenvalues, vectors = np.linalg.eigh(mass_normalised(stiffness, inverse_chol))
    shapes = np.swapaxes(inverse_chol, -1, -2) @ vectors
    ked = kinetic_energy_distribution(mass, shapes)
    dominant = np.argmax(ked, axis=-2)
    sign = np.sign(np.take_along_axis(shapes, dominant[:, None, :], axis=-2))
    shapes = shapes * np.where(sign == 0, 1.0, sign)
    frequency = np.sign(eigenvalues) * np.sqrt(np.abs(eigenvalues)) / TWO_PI
    return UndampedModes(eigenvalues, frequency, shapes, ked)


@dataclass(frozen=True)
class ComplexModes:
    """
    Eigen-solution of the damped system (the state-space form of Eqs. 18-19).

    One pole is kept per mode: the one with Im(lambda) >= 0. An overdamped mode has two real
    poles; the slower one (smaller |lambda|) is kept and its damping ratio is 1 or more.

    Attributes
    ----------
    poles : numpy.ndarray, shape (N, 6), complex
        Sorted by natural frequency |lambda|.
    shapes : numpy.ndarray, shape (N, 6, 6), complex
        Displacement part of each eigenvector as a column, normalised so that
        u^H M u = 1 and its largest kinetic-energy entry is real and positive.
    natural_frequency_hz, damped_frequency_hz, damping_ratio : numpy.ndarray, shape (N, 6)
        |lambda| / 2 pi, Im(lambda) / 2 pi and -Re(lambda) / |lambda|.
    complexity : numpy.ndarray, shape (N, 6)
        1 - |u^T M u| / (u^H M u): 0 for a real (proportionally damped) mode, up to 1.

    """

    poles: np.ndarray
    shapes: np.ndarray
    natural_frequency_hz: np.ndarray
    damped_frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    complexity: np.ndarray

    @property
    def stable(self) -> np.ndarray:
        """
        Return, per design, whether no pole has a positive real part, shape (N,).

        Real parts up to 1e-9 |lambda|_max count as zero (the round-off of an undamped system).
        """
        scale = np.max(np.abs(self.poles), axis=-1, keepdims=True)
        return np.all(self.poles.real <= 1e-9 * scale, axis=-1)


def complex_modes(mass: np.ndarray, stiffness: np.ndarray, damping: np.ndarray) -> ComplexModes:
    """
    Solve the quadratic eigenproblem (lambda^2 M + lambda C + K) u = 0 for a batch.

    Parameters
    ----------
    mass, stiffness, damping : numpy.ndarray, shape (N, 6, 6)
        M, K and the viscous C (proportional or not) of each design.

    Returns
    -------
    ComplexModes

    """
    system, _ = state_space(mass, stiffness, damping)
    eigenvalues, vectors = np.linalg.eig(system)
    magnitude = np.abs(eigenvalues)
    scale = np.max(magnitude, axis=-1, keepdims=True)
    # One pole per mode: largest imaginary parts first (the upper half plane), then the
    # slower of two real poles.
    imaginary = np.round(eigenvalues.imag / scale, 12)
    rank = np.lexsort((magnitude, -imaginary), axis=-1)[:, :6]
    real = imaginary == 0.0
    for n in np.flatnonzero(real.sum(axis=-1) > 2):
        # Two or more overdamped modes: the slowest real poles may belong to one mode.
        rank[n] = _one_pole_per_mode(eigenvalues[n], vectors[n, :6], real[n])
    poles = np.take_along_axis(eigenvalues, rank, axis=-1)
    shapes = np.take_along_axis(vectors[:, :6, :], rank[:, None, :], axis=-1)
    order = np.argsort(np.abs(poles), axis=-1)
    poles = np.take_along_axis(poles, order, axis=-1)
    shapes = np.take_along_axis(shapes, order[:, None, :], axis=-1)
    shapes = _normalise_complex(mass, shapes)
    natural = np.abs(poles)
    bilinear = np.abs(column_forms(shapes, mass, shapes))
    return ComplexModes(
        poles=poles,
        shapes=shapes,
        natural_frequency_hz=natural / TWO_PI,
        damped_frequency_hz=poles.imag / TWO_PI,
        damping_ratio=-poles.real / np.where(natural == 0.0, 1.0, natural),
        complexity=np.clip(1.0 - bilinear, 0.0, 1.0),
    )


def _one_pole_per_mode(eigenvalues: np.ndarray, shapes: np.ndarray,
                       real: np.ndarray) -> np.ndarray:
    """
    Return the indices of one pole per mode of one design with several real pole pairs.

    The upper-half-plane poles are kept; the real poles are paired, slowest first, each with
    the remaining real pole of the most similar displacement shape (the two poles of an
    overdamped mode share their shape exactly under proportional damping), and the slower
    pole of each pair is kept.

    Parameters
    ----------
    eigenvalues : numpy.ndarray, shape (12,)
        Poles of the state-space matrix.
    shapes : numpy.ndarray, shape (6, 12)
        Displacement parts of the eigenvectors.
    real : numpy.ndarray of bool, shape (12,)
        Which poles count as real.

    Returns
    -------
    numpy.ndarray of int, shape (6,)

    """
    kept = list(np.flatnonzero(~real & (eigenvalues.imag > 0.0)))
    remaining = list(np.flatnonzero(real)[np.argsort(np.abs(eigenvalues[real]))])
    unit = shapes / np.linalg.norm(shapes, axis=0)
    while remaining:
        slow = remaining.pop(0)
        kept.append(slow)
        similarity = np.abs(unit[:, remaining].conj().T @ unit[:, slow])
        remaining.pop(int(np.argmax(similarity)))
    return np.array(kept)


def _normalise_complex(mass: np.ndarray, shapes: np.ndarray) -> np.ndarray:
    """Scale complex shapes to u^H M u = 1 with the largest kinetic-energy entry real positive."""
    norm = np.sqrt(column_forms(shapes.conj(), mass, shapes).real)
    shapes = shapes / norm[:, None, :]
    energy = np.abs(shapes.conj() * (mass @ shapes))
    dominant = np.argmax(energy, axis=-2)
    pivot = np.take_along_axis(shapes, dominant[:, None, :], axis=-2)
    return shapes * (np.abs(pivot) / pivot)


def mode_alignment(mass: np.ndarray, shapes: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """
    Return the M-weighted cosine |u^H M d| / (|u|_M |d|_M) of each mode with a direction.

    Parameters
    ----------
    mass : numpy.ndarray, shape (N, 6, 6)
        Mass matrices (the weighting).
    shapes : numpy.ndarray, shape (N, 6, m)
        Mode shapes as columns, real or complex.
    direction : numpy.ndarray, shape (N, 6)
        A real direction in q space, e.g. q_TRA.

    Returns
    -------
    numpy.ndarray, shape (N, m), in [0, 1]

    """
    weighted = mass @ direction[..., None]
    projection = np.abs(np.einsum('nir,ni->nr', shapes.conj(), weighted[..., 0]))
    shape_norm = np.sqrt(column_forms(shapes.conj(), mass, shapes).real)
    direction_norm = np.sqrt(np.einsum('ni,ni->n', direction, weighted[..., 0]))
    return np.clip(projection / (shape_norm * direction_norm[:, None]), 0.0, 1.0)
