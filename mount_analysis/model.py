"""
Mounting-system model: body, mounts and the assembly of M, K and C (the paper's Eqs. 2-10).

Array layout
------------
Every assembly function works on a batch of designs: arrays carry a leading design axis of
length N (one design is N = 1), then, for per-mount data, a mount axis of length n. The
generalised coordinates are q = [x, y, z, theta_x, theta_y, theta_z] of the centre of gravity
in the body frame (SI units: m, rad). Matrices come out with shape (N, 6, 6).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from typing import Sequence

import numpy as np

from mount_analysis.branch_arrays import branch_arrays, branch_structure
from mount_analysis.damping_models import DEFAULT_DAMPING_MODEL, lookup_damping_model

DOF_NAMES = ('x', 'y', 'z', 'theta_x', 'theta_y', 'theta_z')


def rotation_matrix(angles_deg: np.ndarray) -> np.ndarray:
    """
    Return the mount rotation matrix Theta of the paper's Eq. (4).

    Parameters
    ----------
    angles_deg : array_like, shape (..., 3)
        Euler angles (theta, phi, psi) in degrees about the body X, Y and Z axes.

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        Theta, whose columns are the mount's local axes (p, q, r) in the body frame;
        r (the third column) is the compression axis.

    """
    theta, phi, psi = np.moveaxis(np.radians(np.asarray(angles_deg, dtype=float)), -1, 0)
    ct, st = np.cos(theta), np.sin(theta)
    cf, sf = np.cos(phi), np.sin(phi)
    cp, sp = np.cos(psi), np.sin(psi)
    rows = (
        (cf * cp, ct * sp + st * sf * cp, st * sp - ct * sf * cp),
        (-cf * sp, ct * cp - st * sf * sp, st * cp + ct * sf * sp),
        (sf, -st * cf, ct * cf),
    )
    return _matrix_from_rows(rows, np.shape(theta))


def _matrix_from_rows(rows, shape: tuple[int, ...]) -> np.ndarray:
    """Return the (..., 3, 3) array whose entry [..., i, j] is rows[i][j] (arrays or 0)."""
    matrix = np.empty(shape + (3, 3))
    for i, row in enumerate(rows):
        for j, value in enumerate(row):
            matrix[..., i, j] = value
    return matrix


def lever_matrix(position: np.ndarray) -> np.ndarray:
    """
    Return the lever matrix L of Eq. (7), so that L @ q_theta = q_theta x r.

    Parameters
    ----------
    position : array_like, shape (..., 3)
        Point r in the body frame (m).

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)

    """
    r = np.asarray(position, dtype=float)
    rx, ry, rz = np.moveaxis(r, -1, 0)
    rows = ((0.0, rz, -ry), (-rz, 0.0, rx), (ry, -rx, 0.0))
    return _matrix_from_rows(rows, np.shape(rx))


def point_transfer_matrix(position: np.ndarray) -> np.ndarray:
    """Return [I L] of Eq. (6), shape (..., 3, 6): how body point r (m, ..., 3) moves with q."""
    lever = lever_matrix(position)
    transfer = np.zeros(lever.shape[:-1] + (6,))
    transfer[..., :, :3] = np.eye(3)
    transfer[..., :, 3:] = lever
    return transfer


def element_basis(angles_deg: np.ndarray, position: np.ndarray) -> np.ndarray:
    """
    Return the rank-one matrices g g^T of an element's three axes, g = T^T (axis of Theta).

    An element with principal rates (a, b, c) contributes a g_r g_r^T + b g_p g_p^T +
    c g_q g_q^T (Eq. 10), so its matrix is linear in the rates.

    Parameters
    ----------
    angles_deg : array_like, shape (..., 3)
        Euler angles (deg).
    position : array_like, shape (..., 3)
        Element position (m).

    Returns
    -------
    numpy.ndarray, shape (..., 3, 6, 6)
        The matrices of the p, q and r axes, in that order.

    """
    axes = np.swapaxes(rotation_matrix(angles_deg), -1, -2) @ point_transfer_matrix(position)
    return axes[..., :, None] * axes[..., None, :]


def _weighted(rates: np.ndarray, basis: np.ndarray) -> np.ndarray:
    """Return sum over the axes of rate * basis; the (p, q, r) axes carry the rates (b, c, a)."""
    return np.einsum('...a,...aij->...ij', np.asarray(rates, dtype=float)[..., [1, 2, 0]],
                     basis)


def element_matrix(rates: np.ndarray, angles_deg: np.ndarray,
                   position: np.ndarray) -> np.ndarray:
    """
    Return the 6x6 contribution of tri-axial elements, Eq. (10): T^T K_g T with T = [I L].

    Parameters
    ----------
    rates : array_like, shape (..., 3)
        Principal rates (a, b, c): along the compression axis r, then along p and q.
    angles_deg : array_like, shape (..., 3)
        Euler angles (deg).
    position : array_like, shape (..., 3)
        Elastic-centre position (m).

    Returns
    -------
    numpy.ndarray, shape (..., 6, 6)

    """
    return _weighted(rates, element_basis(angles_deg, position))


def batch_element_matrices(rates: np.ndarray, angles_deg: np.ndarray,
                           position: np.ndarray) -> np.ndarray:
    """
    Return :func:`element_matrix` for a batch (N, n, 3), with the geometry done once if shared.

    When every design has the same angles and positions (a stiffness or damping study), the
    basis of :func:`element_basis` is the same for all designs: only the weighting by the
    rates is done per design; when the rates are shared too, the matrices are computed once
    (a read-only broadcast view). The result is the same, to the bit, as design by design.

    Parameters
    ----------
    rates : numpy.ndarray, shape (N, n, 3)
        Principal rates (a, b, c) of each element of each design.
    angles_deg : numpy.ndarray, shape (N, n, 3)
        Euler angles (deg).
    position : numpy.ndarray, shape (N, n, 3)
        Element positions (m).

    Returns
    -------
    numpy.ndarray, shape (N, n, 6, 6)

    """
    if not (rates.shape[0] > 1 and _same_for_all(angles_deg) and _same_for_all(position)):
        return element_matrix(rates, angles_deg, position)
    basis = element_basis(angles_deg[0], position[0])[None]
    if _same_for_all(rates):  # e.g. the dampers of a stiffness study: one design's matrices
        return np.broadcast_to(_weighted(rates[:1], basis), rates.shape[:2] + (6, 6))
    return _weighted(rates, basis)


def _same_for_all(array: np.ndarray) -> bool:
    return bool(np.array_equal(array, np.broadcast_to(array[:1], array.shape)))


def _symmetric(matrix: np.ndarray) -> np.ndarray:
    """Return (X + X^T) / 2: removes the round-off asymmetry of a product X = A^T B A."""
    return 0.5 * (matrix + np.swapaxes(matrix, -1, -2))


@dataclass(frozen=True)
class Body:
    """
    Rigid powertrain body.

    Parameters
    ----------
    mass : float
        Mass (kg).
    inertia : array_like, shape (3, 3)
        Inertia tensor J about the centre of gravity in the body frame (kg m^2).

    """

    mass: float
    inertia: np.ndarray

    @staticmethod
    def tensor_from_components(components: Sequence[float]) -> np.ndarray:
        """Build J from [Ixx, Iyy, Izz, Ixy, Ixz, Iyz], the entries J[0,1] = Ixy etc."""
        ixx, iyy, izz, ixy, ixz, iyz = (float(v) for v in components)
        return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])

    def components(self) -> list[float]:
        """Return [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] of the inertia tensor."""
        j = np.asarray(self.inertia, dtype=float)
        return [j[0, 0], j[1, 1], j[2, 2], j[0, 1], j[0, 2], j[1, 2]]


@dataclass(frozen=True)
class Mount:
    """
    One engine mount: a tri-axial spring and a tri-axial viscous damper.

    Parameters
    ----------
    name : str
        Mount name, unique within a system.
    position : array_like, shape (3,)
        Elastic centre of the spring in the body frame (m).
    orientation_deg : array_like, shape (3,)
        Euler angles (theta, phi, psi) of the spring, Eq. (4) (deg).
    stiffness : array_like, shape (3,)
        (k_a, k_b, k_c) in N/m: k_a along the compression axis r, k_b along p, k_c along q.
    damping : array_like, shape (3,)
        (c_a, c_b, c_c) in N s/m, along the damper's r, p and q axes.
    damper_position, damper_orientation_deg : array_like, shape (3,), optional
        Where the damping element sits and how it is oriented; default: as the spring.
    maxwell_stiffness, maxwell_damping, track : array_like, optional
        Maxwell branches k_j, c_j (B,) and inertia track [k_t, c_t, m_t] along the compression
        axis (:mod:`mount_analysis.mount_dynamics`); empty: none.
    decoupler_gap_m : float, optional
        Half-gap of a free decoupler in front of the track (m); 0: none.
    payne : array_like, shape (3,) or (0,), optional
        Payne softening [ratio_inf, x_c (m), exponent] of k_a; empty: none. Both amplitude
        models act at a torque amplitude only (:mod:`mount_analysis.amplitude_models`).

    """

    name: str
    position: np.ndarray
    orientation_deg: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray = field(default_factory=lambda: np.zeros(3))
    damper_position: np.ndarray | None = None
    damper_orientation_deg: np.ndarray | None = None
    maxwell_stiffness: np.ndarray = field(default_factory=lambda: np.zeros(0))
    maxwell_damping: np.ndarray = field(default_factory=lambda: np.zeros(0))
    track: np.ndarray = field(default_factory=lambda: np.zeros(0))
    decoupler_gap_m: float = 0.0
    payne: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def effective_damper_position(self) -> np.ndarray:
        """Position of the damping element (the spring's unless given)."""
        return self.position if self.damper_position is None else self.damper_position

    @property
    def effective_damper_orientation_deg(self) -> np.ndarray:
        """Orientation of the damping element (the spring's unless given)."""
        if self.damper_orientation_deg is None:
            return self.orientation_deg
        return self.damper_orientation_deg


@dataclass(frozen=True)
class MountingSystem:
    """
    A rigid body on mounts, with its damping model and torque axis.

    Parameters
    ----------
    body : Body
    mounts : tuple of Mount
    torque_axis : array_like, shape (3,)
        Unit vector of the crank-torque axis in the body frame.
    damping_model : str
        A name of :data:`mount_analysis.damping_models.DAMPING_MODELS`: 'mount', C from the
        mounts' dampers (in general non-proportional); 'rayleigh', C = alpha M + beta K;
        'none', C = 0.
    rayleigh : tuple of float
        (alpha, beta) for the Rayleigh model (1/s, s).

    """

    body: Body
    mounts: tuple[Mount, ...]
    torque_axis: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    damping_model: str = DEFAULT_DAMPING_MODEL
    rayleigh: tuple[float, float] = (0.0, 0.0)

    @property
    def mount_names(self) -> list[str]:
        """Names of the mounts, in order."""
        return [mount.name for mount in self.mounts]

    def design(self) -> 'DesignArrays':
        """Return this system as a batch of one design."""
        return DesignArrays.from_systems([self])

    def matrices(self) -> 'SystemMatrices':
        """Return M, K, C and the unit torque vector T of this system (unbatched)."""
        return self.design().matrices().single()


@dataclass(frozen=True)
class SystemMatrices:
    """
    Mass, stiffness and damping matrices and the unit torque vector.

    Attributes
    ----------
    M, K, C : numpy.ndarray, shape (N, 6, 6) (or (6, 6) after :meth:`single`)
    T : numpy.ndarray, shape (N, 6) (or (6,))
        Generalised force of a unit torque about the torque axis, [0, 0, 0, t].

    """

    M: np.ndarray
    K: np.ndarray
    C: np.ndarray
    T: np.ndarray

    def single(self, index: int = 0) -> 'SystemMatrices':
        """Return the matrices of one design of the batch, without the design axis."""
        return SystemMatrices(self.M[index], self.K[index], self.C[index], self.T[index])

    def batch(self) -> 'SystemMatrices':
        """Return the matrices with a design axis (adds one if they have none)."""
        if self.M.ndim == 3:
            return self
        return SystemMatrices(self.M[None], self.K[None], self.C[None], self.T[None])


@dataclass(frozen=True)
class DesignArrays:
    """
    A batch of N designs with the same mount set, as arrays.

    Attributes
    ----------
    mass : numpy.ndarray, shape (N,)
    inertia : numpy.ndarray, shape (N, 3, 3)
    torque_axis : numpy.ndarray, shape (N, 3), unit vectors
    position, orientation_deg, stiffness, damping : numpy.ndarray, shape (N, n, 3)
    damper_position, damper_orientation_deg : numpy.ndarray, shape (N, n, 3)
    rayleigh : numpy.ndarray, shape (N, 2)
    damping_model : str
        Shared by the whole batch.
    mount_names : tuple of str
    maxwell_stiffness, maxwell_damping, track : numpy.ndarray, shape (N, n, B), (N, n, 3)
        Branches of each mount, zero-padded (see :mod:`mount_analysis.branch_arrays`).
    branch_counts, track_mounts : tuple of int, tuple of bool
        Maxwell branches per mount, and which mounts have a track (shared by the batch).

    """

    mass: np.ndarray
    inertia: np.ndarray
    torque_axis: np.ndarray
    position: np.ndarray
    orientation_deg: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    damper_position: np.ndarray
    damper_orientation_deg: np.ndarray
    rayleigh: np.ndarray
    damping_model: str
    mount_names: tuple[str, ...]
    maxwell_stiffness: np.ndarray | None = None
    maxwell_damping: np.ndarray | None = None
    track: np.ndarray | None = None
    branch_counts: tuple[int, ...] = ()
    track_mounts: tuple[bool, ...] = ()

    @property
    def has_internal_states(self) -> bool:
        """Return whether any mount has a Maxwell or an inertia-track branch."""
        return any(self.branch_counts) or any(self.track_mounts)

    @property
    def size(self) -> int:
        """Return the number of designs N in the batch."""
        return int(self.mass.shape[0])

    @classmethod
    def from_systems(cls, systems: Sequence[MountingSystem]) -> 'DesignArrays':
        """Stack systems with the same mount names and damping model into one batch."""
        first = systems[0]
        for system in systems[1:]:
            if system.mount_names != first.mount_names:
                raise ValueError('all designs of a batch need the same mount names')
            if system.damping_model != first.damping_model:
                raise ValueError('all designs of a batch need the same damping model')
            if branch_structure(system) != branch_structure(first):
                raise ValueError('all designs of a batch need the same mount branches')

        def per_mount(getter) -> np.ndarray:
            return np.array([[np.asarray(getter(m), dtype=float) for m in s.mounts]
                             for s in systems]).reshape(len(systems), len(first.mounts), 3)

        return cls(
            mass=np.array([s.body.mass for s in systems], dtype=float),
            inertia=np.array([s.body.inertia for s in systems], dtype=float),
            torque_axis=np.array([s.torque_axis for s in systems], dtype=float),
            position=per_mount(lambda m: m.position),
            orientation_deg=per_mount(lambda m: m.orientation_deg),
            stiffness=per_mount(lambda m: m.stiffness),
            damping=per_mount(lambda m: m.damping),
            damper_position=per_mount(lambda m: m.effective_damper_position),
            damper_orientation_deg=per_mount(lambda m: m.effective_damper_orientation_deg),
            rayleigh=np.array([s.rayleigh for s in systems], dtype=float).reshape(-1, 2),
            damping_model=first.damping_model,
            mount_names=tuple(first.mount_names),
            **branch_arrays(systems),
        )

    def repeat(self, count: int) -> 'DesignArrays':
        """Return a batch of ``count`` copies of design 0 (the start of a study)."""
        arrays = {item.name: getattr(self, item.name) for item in fields(self)}
        return replace(self, **{name: np.repeat(array[:1], count, axis=0)
                                for name, array in arrays.items()
                                if isinstance(array, np.ndarray)})

    def mass_matrix(self) -> np.ndarray:
        """Return M = blockdiag(m I3, J), shape (N, 6, 6)."""
        mass = np.zeros((self.size, 6, 6))
        mass[:, 0, 0] = mass[:, 1, 1] = mass[:, 2, 2] = self.mass
        mass[:, 3:, 3:] = self.inertia
        return mass

    def mount_stiffness_matrices(self) -> np.ndarray:
        """
        Return each mount's K_i of Eq. (10a), shape (N, n, 6, 6).

        K_i q is also the wrench (force; moment about the CG) that spring i puts into the
        chassis, in the body frame.
        """
        return batch_element_matrices(self.stiffness, self.orientation_deg, self.position)

    def mount_damper_matrices(self) -> np.ndarray:
        """Return each mount damper's C_i of Eq. (10b) (at its own position and orientation)."""
        return batch_element_matrices(self.damping, self.damper_orientation_deg,
                                      self.damper_position)

    def mount_damping_matrices(self) -> np.ndarray:
        """
        Return each mount's C_i, shape (N, n, 6, 6), so that C_i dq/dt is its damper's wrench.

        The damping model builds them (:mod:`mount_analysis.damping_models`): for 'mount' the
        mount's damper (Eq. 10b); for 'rayleigh' the beta K part (beta K_i), while its alpha M
        part acts on the body directly and goes through no mount.
        """
        return lookup_damping_model(self.damping_model).mount_damping(self)

    def stiffness_matrix(self) -> np.ndarray:
        """Return K of Eq. (10a), shape (N, 6, 6)."""
        return self.mount_stiffness_matrices().sum(axis=1)

    def torque_vector(self) -> np.ndarray:
        """Return T = [0, 0, 0, t] for a unit torque about the torque axis, shape (N, 6)."""
        torque = np.zeros((self.size, 6))
        torque[:, 3:] = self.torque_axis
        return torque

    def matrices(self) -> SystemMatrices:
        """Assemble M, K, C and T for every design of the batch."""
        mass = self.mass_matrix()
        stiffness = self.stiffness_matrix()
        model = lookup_damping_model(self.damping_model)
        damping = model.mount_damping(self).sum(axis=1)
        if model.body_damping is not None:
            damping = damping + model.body_damping(self)
        return SystemMatrices(mass, stiffness, damping, self.torque_vector())
