"""
Frequency-dependent mounts: Maxwell branches and the inertia track along the compression axis.

A mount may carry, in parallel with its k_a and c_a along its compression axis r,

- Maxwell branches: a spring k_j in series with a damper c_j (rubber's stiffening and loss);
- an inertia track [k_t, c_t, m_t]: a spring k_t (the upper chamber's bulge stiffness) in
  series with the fluid column of effective mass m_t and flow resistance c_t, on its own
  displacement x_f: k_t (x_a - x_f) = m_t x_f'' + c_t x_f'.

Each branch transmits k (x_a - z) with z its internal displacement, and in the frequency domain
k Z / (k + Z) x_a with Z = i w c (Maxwell) or Z = i w c_t - w^2 m_t (track), so that along the
axis

    K*(w) = k_a + i w c_a + sum_j i w c_j k_j / (k_j + i w c_j)
            + 1 / (1/k_t + 1/(i w c_t - w^2 m_t)).

With every parameter >= 0 each branch is passive: Im K*(w) >= 0 for w >= 0. In the time
domain the branches add internal states to x = [q, dq/dt]: one per Maxwell branch (the damper
displacement y_j, c_j y_j' = k_j (x_a - y_j)) and two per track (x_f and its velocity).
A branch that transmits nothing (k = 0, a Maxwell c = 0, or a track with c_t = m_t = 0) adds no
state; a track with m_t = 0 adds one state (it is then a Maxwell branch).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mount_analysis.model import DesignArrays, point_transfer_matrix, rotation_matrix
from mount_analysis.model import SystemMatrices
from mount_analysis.response import dynamic_stiffness, mount_wrench_response, state_space
from mount_analysis.zoh import zoh_discretise


def branch_stiffness(stiffness: np.ndarray, impedance: np.ndarray) -> np.ndarray:
    """Return k Z / (k + Z), the force per axial displacement of a spring k in series with Z."""
    stiffness = np.asarray(stiffness, dtype=float)
    denominator = stiffness + impedance
    safe = np.where(denominator == 0.0, 1.0, denominator)
    return np.where(denominator == 0.0, 0.0, stiffness * impedance / safe)


def branch_equivalent_damping(stiffness: np.ndarray, impedance: np.ndarray,
                              damping: np.ndarray) -> np.ndarray:
    """Return Im(k Z / (k + Z)) / w = k^2 c / |k + Z|^2 (exact at w = 0 too: c there)."""
    stiffness = np.asarray(stiffness, dtype=float)
    magnitude2 = np.abs(stiffness + impedance) ** 2
    safe = np.where(magnitude2 == 0.0, 1.0, magnitude2)
    return np.where(magnitude2 == 0.0, 0.0, stiffness ** 2 * damping / safe)


def _impedances(maxwell_damping: np.ndarray, track: np.ndarray,
                omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return Z of the Maxwell dampers (..., F, B) and of the tracks (..., F) for (F,) w."""
    w = np.asarray(omega, dtype=float)
    maxwell = 1j * w[:, None] * maxwell_damping[..., None, :]
    fluid = 1j * w * track[..., None, 1] - w * w * track[..., None, 2]
    return maxwell, fluid


def axial_dynamic_stiffness(stiffness: float, damping: float, maxwell_stiffness, maxwell_damping,
                            track, omega: np.ndarray) -> np.ndarray:
    """
    Return a mount's K*(w) along its compression axis.

    Parameters
    ----------
    stiffness, damping : float
        k_a (N/m) and c_a (N s/m).
    maxwell_stiffness, maxwell_damping : array_like, shape (B,)
        Maxwell branches k_j (N/m) and c_j (N s/m).
    track : array_like, shape (3,) or (0,)
        [k_t, c_t, m_t] (N/m, N s/m, kg) or empty.
    omega : array_like, shape (F,)
        Angular frequencies (rad/s).

    Returns
    -------
    numpy.ndarray, shape (F,), complex

    """
    omega = np.asarray(omega, dtype=float)
    track = np.asarray(track, dtype=float)
    extra = branch_dynamic_stiffness(np.asarray(maxwell_stiffness, dtype=float),
                                     np.asarray(maxwell_damping, dtype=float),
                                     track if track.size else np.zeros(3), omega)
    return stiffness + 1j * omega * damping + extra


def branch_dynamic_stiffness(maxwell_stiffness: np.ndarray, maxwell_damping: np.ndarray,
                             track: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """
    Return the branches' part of K*(w) (beyond k_a + i w c_a), batched.

    Parameters
    ----------
    maxwell_stiffness : numpy.ndarray, shape (..., B)
        Maxwell spring rates k_j (N/m); zero pads a shorter list.
    maxwell_damping : numpy.ndarray, shape (..., B)
        Maxwell damper rates c_j (N s/m).
    track : numpy.ndarray, shape (..., 3)
        [k_t, c_t, m_t]; zeros for none.
    omega : numpy.ndarray, shape (F,)
        Angular frequencies (rad/s).

    Returns
    -------
    numpy.ndarray, shape (..., F), complex

    """
    maxwell, fluid = _impedances(maxwell_damping, track, omega)
    return (branch_stiffness(maxwell_stiffness[..., None, :], maxwell).sum(axis=-1)
            + branch_stiffness(track[..., None, 0], fluid))


def branch_damping(maxwell_stiffness: np.ndarray, maxwell_damping: np.ndarray,
                   track: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Return the branches' Im K*(w) / w (N s/m), shape (..., F); their sum of c at w = 0."""
    maxwell, fluid = _impedances(maxwell_damping, track, omega)
    return (branch_equivalent_damping(maxwell_stiffness[..., None, :], maxwell,
                                      maxwell_damping[..., None, :]).sum(axis=-1)
            + branch_equivalent_damping(track[..., None, 0], fluid, track[..., None, 1]))


def compression_axes(design: DesignArrays) -> np.ndarray:
    """
    Return g_i with g_i^T q the compression of mount i's spring, shape (N, n, 6).

    The spring's K_i holds k_a g_i g_i^T (see :func:`mount_analysis.model.element_basis`).
    """
    axis = np.swapaxes(rotation_matrix(design.orientation_deg), -1, -2)[..., 2, None, :]
    return (axis @ point_transfer_matrix(design.position))[..., 0, :]


def _branch_parts(design: DesignArrays, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the branches' K*(w) part (N, F, n) and the axes g (N, n, 6)."""
    extra = branch_dynamic_stiffness(design.maxwell_stiffness, design.maxwell_damping,
                                     design.track, omega)
    return np.swapaxes(extra, 1, 2), compression_axes(design)


def dynamic_frequency_response(design: DesignArrays, omega: np.ndarray,
                               force: np.ndarray | None = None) -> np.ndarray:
    """
    Return Q(w) with each mount's exact K*(w), shape (N, F, 6).

    Solves (K - w^2 M + i w C + sum_i K*_branches,i(w) g_i g_i^T) Q = f at every frequency,
    with f the unit torque T unless ``force`` ((N, 6) or (N, F, 6), complex allowed) is given.
    """
    omega = np.asarray(omega, dtype=float)
    matrices = design.matrices()
    extra, axes = _branch_parts(design, omega)
    matrix = dynamic_stiffness(matrices.M, matrices.K, matrices.C, omega)
    matrix = matrix + np.einsum('nfm,nmi,nmj->nfij', extra, axes, axes)
    load = matrices.T if force is None else np.asarray(force)
    load = load[:, None, :] if load.ndim == 2 else load
    rhs = np.broadcast_to(load[..., None], matrix.shape[:-1] + (1,))
    return np.linalg.solve(matrix, rhs.astype(complex))[..., 0]


def dynamic_mount_wrenches(design: DesignArrays, response: np.ndarray,
                           omega: np.ndarray) -> np.ndarray:
    """Return each mount's complex wrench into the chassis, branches included, (N, F, n, 6)."""
    wrenches = mount_wrench_response(design.mount_stiffness_matrices(),
                                     design.mount_damping_matrices(), response, omega)
    extra, axes = _branch_parts(design, omega)
    compression = np.einsum('nmi,nfi->nfm', axes, response)
    return wrenches + (extra * compression)[..., None] * axes[:, None]


def effective_matrices(design: DesignArrays, omega: float) -> SystemMatrices:
    """
    Return M, K(w) = Re, C_eq(w) = Im / w of the dynamic stiffness at ``omega``, and T.

    At ``omega`` = 0 the static limit: K(0) = K, C_eq(0) = C plus every branch's damper.
    """
    matrices = design.matrices()
    w = np.array([float(omega)])
    extra, axes = _branch_parts(design, w)
    damping = branch_damping(design.maxwell_stiffness, design.maxwell_damping, design.track, w)
    outer = axes[..., :, None] * axes[..., None, :]
    stiffness = matrices.K + np.einsum('nm,nmij->nij', extra[:, 0].real, outer)
    viscous = matrices.C + np.einsum('nm,nmij->nij', damping[..., 0], outer)
    return SystemMatrices(matrices.M, stiffness, viscous, matrices.T)


def evaluation_matrices(design: DesignArrays, evaluation_hz: float = 0.0) -> SystemMatrices:
    """
    Return the matrices the TRA conditions are evaluated with, batched.

    :meth:`DesignArrays.matrices` itself without branches; with them
    :func:`effective_matrices` at ``evaluation_hz``.
    """
    if not design.has_internal_states:
        return design.matrices()
    return effective_matrices(design, 2.0 * np.pi * evaluation_hz)


@dataclass(frozen=True)
class StateSpaceModel:
    """
    State space of one design: dx/dt = A x + B f, mount wrenches W x.

    Attributes
    ----------
    system : numpy.ndarray, shape (S, S)
        A; the state is [q (6), dq/dt (6), internal states (S - 12)].
    inputs : numpy.ndarray, shape (S, 6)
        B (the generalised force f drives dq/dt through M^-1).
    mount_map : numpy.ndarray, shape (6 n, S)
        Rows 6 i .. 6 i + 5: the wrench mount i puts into the chassis (force; moment about CG).
    internal_labels : tuple of str
        One label per internal state, e.g. ``m1.maxwell[0]``, ``m1.track.x_f``.

    """

    system: np.ndarray
    inputs: np.ndarray
    mount_map: np.ndarray
    internal_labels: tuple[str, ...] = ()

    @property
    def size(self) -> int:
        """Return the number of states S."""
        return int(self.system.shape[0])


def _branches(design: DesignArrays) -> list[tuple[int, str, float, float, float]]:
    """Return the branches that transmit force: (mount, label, k, c, m) of design 0."""
    branches = []
    for i, name in enumerate(design.mount_names):
        count = design.branch_counts[i] if design.branch_counts else 0
        for j in range(count):
            k, c = design.maxwell_stiffness[0, i, j], design.maxwell_damping[0, i, j]
            if k > 0.0 and c > 0.0:
                branches.append((i, f'{name}.maxwell[{j}]', float(k), float(c), 0.0))
        if design.track_mounts and design.track_mounts[i]:
            k, c, m = (float(v) for v in design.track[0, i])
            if k > 0.0 and (c > 0.0 or m > 0.0):
                branches.append((i, f'{name}.track', k, c, m))
    return branches


def state_space_model(design: DesignArrays) -> StateSpaceModel:
    """
    Return the (augmented) state space of design 0 of a batch.

    Without branches this is exactly :func:`mount_analysis.response.state_space` with the
    mounts' [K_i, C_i] as the wrench map.
    """
    matrices = design.matrices().single()
    system, inputs = state_space(matrices.M, matrices.K, matrices.C)
    mount_map = np.concatenate([design.mount_stiffness_matrices()[0],
                                design.mount_damping_matrices()[0]], axis=2).reshape(-1, 12)
    branches = _branches(design)
    if not branches:
        return StateSpaceModel(system, inputs, np.ascontiguousarray(mount_map))
    labels = []
    for _, label, _, _, mass in branches:
        labels.extend([f'{label}.x_f', f'{label}.v_f'] if mass > 0.0 else [label])
    size = 12 + len(labels)
    augmented = np.zeros((size, size))
    augmented[:12, :12] = system
    wrench = np.zeros((mount_map.shape[0], size))
    wrench[:, :12] = mount_map
    axes = compression_axes(design)[0]
    inverse_mass = np.linalg.inv(matrices.M)
    row = 12
    for mount, _, k, c, mass in branches:
        g = axes[mount]
        augmented[6:12, :6] -= k * inverse_mass @ np.outer(g, g)
        augmented[6:12, row] = k * inverse_mass @ g
        rows = slice(6 * mount, 6 * mount + 6)
        wrench[rows, :6] += k * np.outer(g, g)
        wrench[rows, row] -= k * g
        if mass > 0.0:
            augmented[row, row + 1] = 1.0
            augmented[row + 1, :6] = k * g / mass
            augmented[row + 1, row] = -k / mass
            augmented[row + 1, row + 1] = -c / mass
            row += 2
        else:
            augmented[row, :6] = k * g / c
            augmented[row, row] = -k / c
            row += 1
    full_inputs = np.zeros((size, 6))
    full_inputs[:12] = inputs
    return StateSpaceModel(augmented, full_inputs, wrench, tuple(labels))


def augmented_impulse_states(design: DesignArrays, duration: float, dt: float,
                             impulse: float = 1.0) -> tuple[np.ndarray, StateSpaceModel]:
    """
    Return every state of the response to a torque impulse, (S + 1, states), and the model.

    The impulse ``impulse`` * T (N m s) at t = 0 sets dq/dt(0+) = M^-1 T impulse with every
    internal state at rest; the free response is then exact at every sample, and
    ``model.mount_map`` of the returned model maps each state to the mounts' wrenches.
    """
    model = state_space_model(design)
    matrices = design.matrices().single()
    phi, _ = zoh_discretise(model.system, model.inputs, dt)
    steps = int(round(duration / dt))
    states = np.empty((steps + 1, model.size))
    states[0] = 0.0
    states[0, 6:12] = np.linalg.solve(matrices.M, matrices.T) * impulse
    for k in range(steps):
        states[k + 1] = phi @ states[k]
    return states, model
