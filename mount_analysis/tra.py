"""
Torque roll axis (TRA): direction, decoupling residuals and non-proportionality.

The decoupling conditions are the paper's Eqs. (30a,b); the non-proportionality index is its
Eq. (31).

All functions take batches (leading design axis N).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mount_analysis.damping_models import damping_condition_checked
from mount_analysis.modal import (inverse_mass_cholesky, mass_inverse, mass_normalised,
                                  mode_alignment, RIGID_FRACTION, undamped_modes,
                                  UndampedModes, vector_forms)
from mount_analysis.model import SystemMatrices
from mount_analysis.response import frequency_response


def tra_direction(mass: np.ndarray, torque: np.ndarray) -> np.ndarray:
    """
    Return q_TRA = M^-1 T (Eq. 14a / 23), normalised so that q^T M q = 1.

    Parameters
    ----------
    mass : numpy.ndarray, shape (N, 6, 6)
        Mass matrices.
    torque : numpy.ndarray, shape (N, 6)
        Generalised torque vectors T = [0, 0, 0, t].

    Returns
    -------
    numpy.ndarray, shape (N, 6)

    """
    direction = (mass_inverse(mass) @ torque[..., None])[..., 0]
    norm = np.sqrt(vector_forms(direction, mass, direction))
    return direction / norm[:, None]


def rayleigh_quotient(mass: np.ndarray, matrix: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Return q^T X q / q^T M q: the best-fit lambda of X q = lambda M q, shape (N,)."""
    return vector_forms(direction, matrix, direction) / vector_forms(direction, mass, direction)


def eigen_residual(mass: np.ndarray, matrix: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """
    Return the residual of X q = lambda M q.

    The residual is the sine of the angle between M^-1/2 X q and M^1/2 q. The value is
    dimensionless, independent of units and of the square root used, and 0 when the
    condition holds exactly; it is 0 when X q = 0.

    Parameters
    ----------
    mass : numpy.ndarray, shape (N, 6, 6)
        Mass matrices.
    matrix : numpy.ndarray, shape (N, 6, 6)
        X: the stiffness or the damping matrix.
    direction : numpy.ndarray, shape (N, 6)
        The direction q tested, e.g. q_TRA.

    Returns
    -------
    numpy.ndarray, shape (N,), in [0, 1]

    """
    return _residual_and_fit(mass, mass_inverse(mass), matrix, direction)[0]


def _residual_and_fit(mass: np.ndarray, inverse_mass: np.ndarray, matrix: np.ndarray,
                      direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return :func:`eigen_residual` and :func:`rayleigh_quotient`, given M^-1 (batched)."""
    image = (matrix @ direction[..., None])[..., 0]
    weighted_image = (inverse_mass @ image[..., None])[..., 0]
    image_norm2 = np.einsum('ni,ni->n', image, weighted_image)
    fit = rayleigh_quotient(mass, matrix, direction)
    # The part of X q that lambda M q leaves, in the M^-1 norm: the sine is formed from it
    # directly (sqrt(1 - cos^2) would lose everything below ~1e-8 to round-off).
    rest = image - fit[:, None] * (mass @ direction[..., None])[..., 0]
    rest_norm2 = np.einsum('ni,ni->n', rest, weighted_image - fit[:, None] * direction)
    safe = np.where(image_norm2 > 0.0, image_norm2, 1.0)
    sine2 = np.where(image_norm2 > 0.0, rest_norm2 / safe, 0.0)
    return np.sqrt(np.clip(sine2, 0.0, 1.0)), fit


@dataclass(frozen=True)
class ElasticAxis:
    """
    The elastic torque roll axis (eTRA) beside the TRA.

    Attributes
    ----------
    deflection : numpy.ndarray, shape (N, 6)
        K^-1 T: the static deflection under the torque T (m, rad per N m); NaN when K is
        singular.
    axis : numpy.ndarray, shape (N, 3)
        Its rotation part as a unit vector: the axis the body turns about under a static
        crank torque (the eTRA direction).
    tra_axis : numpy.ndarray, shape (N, 3)
        The rotation part of q_TRA = M^-1 T as a unit vector (the TRA direction).
    angle_deg : numpy.ndarray, shape (N,)
        Angle between the TRA and the eTRA (deg, 0-180): 0 when the static twist is about
        the TRA, which it is when Eq. (30a) holds.

    """

    deflection: np.ndarray
    axis: np.ndarray
    tra_axis: np.ndarray
    angle_deg: np.ndarray


def _unit_rows(vectors: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(vectors, axis=-1, keepdims=True)
    return vectors / np.where(norm > 0.0, norm, np.nan)


def _static_deflection(stiffness: np.ndarray, torque: np.ndarray) -> np.ndarray:
    """Return K^-1 T per design, NaN for a singular K (rigid-body modes allowed)."""
    try:
        return np.linalg.solve(stiffness, torque[..., None])[..., 0]
    except np.linalg.LinAlgError:
        rows = []
        for k, t in zip(stiffness, torque):
            try:
                rows.append(np.linalg.solve(k, t))
            except np.linalg.LinAlgError:
                rows.append(np.full(6, np.nan))
        return np.array(rows)


def elastic_axis(matrices: SystemMatrices, direction: np.ndarray | None = None,
                 deflection: np.ndarray | None = None) -> ElasticAxis:
    """
    Return the eTRA (rotation part of K^-1 T) and its angle with the TRA (batched).

    Parameters
    ----------
    matrices : SystemMatrices
        Batched M, K (N, 6, 6) and T (N, 6).
    direction : numpy.ndarray, shape (N, 6), optional
        q_TRA of :func:`tra_direction`, when already computed.
    deflection : numpy.ndarray, shape (N, 6), optional
        K^-1 T, when already computed.

    Returns
    -------
    ElasticAxis

    """
    if deflection is None:
        deflection = _static_deflection(matrices.K, matrices.T)
    if direction is None:
        direction = tra_direction(matrices.M, matrices.T)
    axis = _unit_rows(deflection[:, 3:])
    tra_axis = _unit_rows(direction[:, 3:])
    cosine = np.clip(np.einsum('ni,ni->n', axis, tra_axis), -1.0, 1.0)
    sine = np.linalg.norm(np.cross(axis, tra_axis), axis=-1)
    return ElasticAxis(deflection, axis, tra_axis, np.degrees(np.arctan2(sine, cosine)))


@dataclass(frozen=True)
class NonProportionality:
    """
    Non-proportionality of the damping.

    Attributes
    ----------
    sigma : numpy.ndarray, shape (N,)
        Eq. (31): sum |E_ij| with E = C M^-1 K - K M^-1 C, in SI units (its entries mix
        units, so its value depends on the unit system).
    normalised : numpy.ndarray, shape (N,)
        ||C~ K~ - K~ C~||_F / (sqrt(2) ||C~||_F ||K~||_F) with X~ = L^-1 X L^-T (M = L L^T):
        dimensionless, invariant to units and to the body frame, 0 for proportional damping
        and at most 1 (the Boettcher-Wenzel bound); 0 when C = 0.

    """

    sigma: np.ndarray
    normalised: np.ndarray


def nonproportionality(mass: np.ndarray, stiffness: np.ndarray,
                       damping: np.ndarray) -> NonProportionality:
    """Return the non-proportionality index of Eq. (31) and its dimensionless form (batched)."""
    inverse = mass_inverse(mass)
    commutator = damping @ inverse @ stiffness - stiffness @ inverse @ damping
    sigma = np.abs(commutator).sum(axis=(-2, -1))
    inverse_chol = inverse_mass_cholesky(mass)
    stiffness_n = mass_normalised(stiffness, inverse_chol)
    damping_n = mass_normalised(damping, inverse_chol)
    normalised_commutator = damping_n @ stiffness_n - stiffness_n @ damping_n
    scale = np.sqrt(2.0) * np.linalg.norm(damping_n, axis=(-2, -1)) * np.linalg.norm(
        stiffness_n, axis=(-2, -1))
    safe = np.where(scale > 0.0, scale, 1.0)
    normalised = np.where(scale > 0.0,
                          np.linalg.norm(normalised_commutator, axis=(-2, -1)) / safe, 0.0)
    return NonProportionality(sigma, normalised)


def coupling_ratio(mass: np.ndarray, direction: np.ndarray, response: np.ndarray) -> np.ndarray:
    """
    Return, per design, the largest |Q_perp|_M / |Q_par|_M over the given frequencies.

    Q_par is the M-orthogonal projection of the response on q_TRA, Q_perp the rest.

    Parameters
    ----------
    mass : numpy.ndarray, shape (N, 6, 6)
        Mass matrices.
    direction : numpy.ndarray, shape (N, 6)
        q_TRA with q^T M q = 1.
    response : numpy.ndarray, shape (N, F, 6)
        Complex torque response Q(w) at F frequencies.

    Returns
    -------
    numpy.ndarray, shape (N,)

    """
    weighted = (mass @ direction[..., None])[..., 0]
    along = (response @ weighted[..., None])[..., 0]
    orthogonal = response - along[..., None] * direction[:, None, :]
    # Q^H M Q as matmuls (M is symmetric): for a real (static) response all of it is real.
    orthogonal_norm2 = (orthogonal.conj() * (orthogonal @ mass)).sum(axis=-1).real
    ratio = np.sqrt(np.clip(orthogonal_norm2, 0.0, None)) / np.abs(along)
    return ratio.max(axis=-1)


def static_response(modes: UndampedModes, force: np.ndarray) -> np.ndarray:
    """
    Return the static deflection K^-1 f from the undamped modes: sum_r u_r (u_r^T f) / w_r^2.

    The mass-normalised shapes diagonalise K (U^T K U = diag(w^2)), so K^-1 = U diag(1/w^2)
    U^T: two batched products instead of a solve. K must be positive definite.

    Parameters
    ----------
    modes : UndampedModes
        Of the batch (N designs).
    force : numpy.ndarray, shape (N, 6)
        Generalised force.

    Returns
    -------
    numpy.ndarray, shape (N, 6)

    """
    shapes = modes.shapes
    participation = (np.swapaxes(shapes, -1, -2) @ force[..., None])[..., 0] / modes.eigenvalues
    return (shapes @ participation[..., None])[..., 0]


@dataclass(frozen=True)
class TraStatus:
    """
    TRA decoupling status of a batch of designs.

    Attributes
    ----------
    direction : numpy.ndarray, shape (N, 6)
        q_TRA with q^T M q = 1.
    stiffness_residual, damping_residual : numpy.ndarray, shape (N,)
        Residuals of Eqs. (30a) and (30b) (see :func:`eigen_residual`). For a proportional
        damping model ('rayleigh', 'none'), Eq. (30b) follows from (30a) (lambda_c = alpha +
        beta lambda_k) and adds no coupling of its own, so the damping residual is 0.
    lambda_k, lambda_c : numpy.ndarray, shape (N,)
        Best-fit eigenvalues q^T K q and q^T C q (1/s^2 and 1/s).
    mode_index, mode_alignment : numpy.ndarray, shape (N,)
        The undamped mode best aligned with q_TRA (M-weighted cosine) and that cosine.
    coupling_ratio : numpy.ndarray, shape (N,)
        Largest |Q_perp|_M / |Q_par|_M of the torque FRF over the analysis band.
    decoupled : numpy.ndarray of bool, shape (N,)
    elastic : ElasticAxis or None
        The eTRA and its angle with the TRA (None only when built without it).

    """

    direction: np.ndarray
    stiffness_residual: np.ndarray
    damping_residual: np.ndarray
    lambda_k: np.ndarray
    lambda_c: np.ndarray
    mode_index: np.ndarray
    mode_alignment: np.ndarray
    coupling_ratio: np.ndarray
    decoupled: np.ndarray
    elastic: ElasticAxis | None = None


def _static_deflection_by_modes(matrices: SystemMatrices, modes: UndampedModes) -> np.ndarray:
    """Return K^-1 T from the modes when K is positive definite, else by a guarded solve."""
    eigenvalues = modes.eigenvalues
    if np.all(eigenvalues.min(axis=-1) > RIGID_FRACTION * eigenvalues.max(axis=-1)):
        return static_response(modes, matrices.T)
    return _static_deflection(matrices.K, matrices.T)


def _torque_response(matrices: SystemMatrices, deflection: np.ndarray,
                     omega: np.ndarray) -> np.ndarray:
    """Return the torque FRF at ``omega``; at omega = 0 alone, the static ``deflection``."""
    if np.size(omega) and not np.any(omega):
        return np.repeat(deflection[:, None, :], np.size(omega), axis=1)
    return frequency_response(matrices.M, matrices.K, matrices.C, matrices.T, omega)


def tra_status(matrices: SystemMatrices, damping_model: str, tolerance: float,
               omega: np.ndarray, modes: UndampedModes | None = None,
               response: np.ndarray | None = None) -> TraStatus:
    """
    Evaluate the TRA decoupling conditions for a batch of designs.

    Parameters
    ----------
    matrices : SystemMatrices
        Batched M, K, C (N, 6, 6) and T (N, 6).
    damping_model : str
        A name of :data:`~mount_analysis.damping_models.DAMPING_MODELS`; the damping residual
        is computed for a non-proportional one and 0 for a proportional one.
    tolerance : float
        Largest residual counted as satisfied.
    omega : numpy.ndarray, shape (F,)
        Angular frequencies of the FRF coupling ratio (rad/s).
    modes : UndampedModes, optional
        Already computed undamped modes of the batch.
    response : numpy.ndarray, shape (N, F, 6), optional
        The torque FRF at ``omega`` (e.g. with frequency-dependent mounts); default: from
        M, K and C.

    Returns
    -------
    TraStatus

    """
    mass, stiffness, damping = matrices.M, matrices.K, matrices.C
    direction = tra_direction(mass, matrices.T)
    inverse_mass = mass_inverse(mass)
    stiffness_residual, lambda_k = _residual_and_fit(mass, inverse_mass, stiffness, direction)
    if damping_condition_checked(damping_model):
        damping_residual, lambda_c = _residual_and_fit(mass, inverse_mass, damping, direction)
    else:
        damping_residual = np.zeros_like(stiffness_residual)
        lambda_c = rayleigh_quotient(mass, damping, direction)
    if modes is None:
        modes = undamped_modes(mass, stiffness)
    alignment = mode_alignment(mass, modes.shapes, direction)
    best = np.argmax(alignment, axis=-1)
    deflection = _static_deflection_by_modes(matrices, modes)
    if response is None:
        response = _torque_response(matrices, deflection, omega)
    return TraStatus(
        direction=direction,
        stiffness_residual=stiffness_residual,
        damping_residual=damping_residual,
        lambda_k=lambda_k,
        lambda_c=lambda_c,
        mode_index=best,
        mode_alignment=np.take_along_axis(alignment, best[:, None], axis=-1)[:, 0],
        coupling_ratio=coupling_ratio(mass, direction, response),
        decoupled=(stiffness_residual < tolerance) & (damping_residual < tolerance),
        elastic=elastic_axis(matrices, direction, deflection),
    )
