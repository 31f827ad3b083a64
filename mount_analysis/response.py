"""
Frequency response, transmitted mount forces and exact (zero-order-hold) time response.

Frequency-domain functions take batches (M, K, C of shape (N, 6, 6)); the time-domain ones
take one design (6, 6) matrices. The state is x = [q, dq/dt] (12,).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mount_analysis.model import SystemMatrices
from mount_analysis.zoh import TransitionCache


def dynamic_stiffness(mass: np.ndarray, stiffness: np.ndarray, damping: np.ndarray,
                      omega: np.ndarray) -> np.ndarray:
    """Return K - w^2 M + j w C for every design and frequency, shape (N, F, 6, 6)."""
    w = np.asarray(omega, dtype=float)[None, :, None, None]
    return (stiffness[:, None] - w * w * mass[:, None]) + 1j * w * damping[:, None]


MODAL_ROUTE_MIN_FREQUENCIES = 256
MODAL_ROUTE_MAX_CONDITION = 1e8


def frequency_response(mass: np.ndarray, stiffness: np.ndarray, damping: np.ndarray,
                       force: np.ndarray, omega: np.ndarray, method: str = 'auto') -> np.ndarray:
    """
    Return Q(w) = (K - w^2 M + j w C)^-1 f for every design and frequency.

    Parameters
    ----------
    mass, stiffness, damping : numpy.ndarray, shape (N, 6, 6)
        M, K and the viscous C of each design.
    force : numpy.ndarray, shape (N, 6) or (N, F, 6)
        Generalised force amplitude (e.g. the unit torque vector T), the same at every
        frequency or one per frequency (complex allowed).
    omega : numpy.ndarray, shape (F,)
        Angular frequencies (rad/s).
    method : {'auto', 'solve', 'modal'}
        'solve': one batched LU solve per frequency. 'modal': one eigen-decomposition of the
        12x12 state matrix per design, then the modal sum at every frequency (see
        :func:`modal_frequency_response`); its error grows with the condition number of the
        eigenvector matrix. 'auto' takes 'modal' for at least 256 frequencies when every
        design's eigenvector matrix has a condition number below 1e8, else 'solve'.

    Returns
    -------
    numpy.ndarray, shape (N, F, 6), complex

    """
    omega = np.asarray(omega, dtype=float)
    if method not in ('auto', 'solve', 'modal'):
        raise ValueError(f'unknown method {method!r}: expected auto, solve or modal')
    per_frequency = force[:, None, :] if force.ndim == 2 else force  # (N, 1 or F, 6)
    if method != 'modal' and omega.size and not np.any(omega):
        # Only w = 0: the static response K^-1 f, one solve (the damping plays no part).
        static = np.linalg.solve(stiffness[:, None], per_frequency[..., None])[..., 0]
        return np.broadcast_to(static, static.shape[:1] + (omega.size, 6)).astype(complex)
    if method == 'modal' or (method == 'auto' and omega.size >= MODAL_ROUTE_MIN_FREQUENCIES):
        decomposition = _modal_decomposition(mass, stiffness, damping, per_frequency)
        if method == 'modal' or np.all(decomposition[2] < MODAL_ROUTE_MAX_CONDITION):
            return _modal_sum(decomposition, omega)
    matrix = dynamic_stiffness(mass, stiffness, damping, omega)
    rhs = np.broadcast_to(per_frequency[..., None], matrix.shape[:-1] + (1,)).astype(complex)
    return np.linalg.solve(matrix, rhs)[..., 0]


def _modal_decomposition(mass: np.ndarray, stiffness: np.ndarray, damping: np.ndarray,
                         force: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                     np.ndarray]:
    """
    Return the poles, displacement rows of V, the condition of V and V^-1 B f (batched).

    ``force`` has shape (N, 1 or F, 6); the participations V^-1 B f come out (N, 1 or F, 12).
    """
    system, inputs = state_space(mass, stiffness, damping)
    poles, vectors = np.linalg.eig(system)
    if force.shape[1] == 1:
        participation = np.linalg.solve(vectors, (inputs @ force[:, 0, :, None]).astype(
            complex))[:, None, :, 0]
    else:
        projection = np.linalg.solve(vectors, inputs.astype(complex))  # V^-1 B, (N, 12, 6)
        # One 2-D product per design: a stacked matmul does not reach BLAS.
        participation = np.stack([f @ p.T for f, p in zip(force, projection)])
    return poles, vectors[:, :6, :], np.linalg.cond(vectors), participation


def _modal_sum(decomposition: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
               omega: np.ndarray) -> np.ndarray:
    """Return sum_r V[:6, r] p_r / (j w - s_r) for every frequency, shape (N, F, 6)."""
    poles, displacement, _, participation = decomposition
    weights = participation / (1j * omega[None, :, None] - poles[:, None, :])
    return weights @ np.swapaxes(displacement, -1, -2)


def mount_wrench_response(mount_stiffness: np.ndarray, mount_damping: np.ndarray,
                          response: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """
    Return the complex wrench each mount puts into the chassis, (K_i + j w C_i) Q(w).

    Parameters
    ----------
    mount_stiffness, mount_damping : numpy.ndarray, shape (N, n, 6, 6)
        Per-mount K_i and C_i (see DesignArrays.mount_stiffness_matrices).
    response : numpy.ndarray, shape (N, F, 6)
        Complex response Q(w) from :func:`frequency_response`.
    omega : numpy.ndarray, shape (F,)
        Angular frequencies of ``response`` (rad/s).

    Returns
    -------
    numpy.ndarray, shape (N, F, n, 6)
        Force (rows 0-2, N) and moment about the CG (rows 3-5, N m) in the body frame.

    """
    spring = np.einsum('nmij,nfj->nfmi', mount_stiffness, response)
    damper = np.einsum('nmij,nfj->nfmi', mount_damping, response)
    return spring + 1j * np.asarray(omega)[None, :, None, None] * damper


def modal_frequency_response(matrices: SystemMatrices, omega: np.ndarray) -> np.ndarray:
    """
    Return Q(w) as the sum over the 12 poles of the state-space modal expansion.

    With A = V diag(s) V^-1 the first-order system matrix, Q(w) = sum_r V[:6, r]
    (V^-1 B f)[r] / (j w - s_r). It equals :func:`frequency_response` with method 'modal';
    for a few frequencies it is an independent check of the direct solve.

    Parameters
    ----------
    matrices : SystemMatrices
        Batched (N, 6, 6) matrices and torque vector (N, 6).
    omega : numpy.ndarray, shape (F,)
        Angular frequencies (rad/s).

    Returns
    -------
    numpy.ndarray, shape (N, F, 6), complex

    """
    return frequency_response(matrices.M, matrices.K, matrices.C, matrices.T, omega,
                              method='modal')


def state_space(mass: np.ndarray, stiffness: np.ndarray,
                damping: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (A, B) of dx/dt = A x + B f, x = [q, dq/dt], for (..., 6, 6) matrices."""
    shape = mass.shape[:-2]
    inverse_mass = np.linalg.inv(mass)
    system = np.zeros(shape + (12, 12))
    system[..., :6, 6:] = np.eye(6)
    system[..., 6:, :6] = -inverse_mass @ stiffness
    system[..., 6:, 6:] = -inverse_mass @ damping
    inputs = np.zeros(shape + (12, 6))
    inputs[..., 6:, :] = inverse_mass
    return system, inputs


class ZohStepper:
    """
    Exact zero-order-hold stepper for one design, with (Phi, Gamma) cached per step size.

    Parameters
    ----------
    matrices : SystemMatrices
        Unbatched (6, 6) M, K, C.
    cache_size : int
        How many distinct step sizes to keep.

    """

    def __init__(self, matrices: SystemMatrices, cache_size: int = 64) -> None:
        self.system, self.inputs = state_space(matrices.M, matrices.K, matrices.C)
        self._cache = TransitionCache(self.system, self.inputs, cache_size)

    def transition(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Return (Phi, Gamma) for step ``dt`` (s), from the cache when possible."""
        matrix = self._cache.matrix(dt, dt)
        states = self.system.shape[0]
        return matrix[:, :states], matrix[:, states:]


@dataclass(frozen=True)
class TimeResponse:
    """
    Sampled time response of one design.

    Attributes
    ----------
    t : numpy.ndarray, shape (S,)
        Sample times (s).
    q, velocity : numpy.ndarray, shape (S, 6)
        Generalised displacement and velocity at each sample.

    """

    t: np.ndarray
    q: np.ndarray
    velocity: np.ndarray


def sampled_response(matrices: SystemMatrices, forces: np.ndarray, dt: float,
                     initial_state: np.ndarray | None = None) -> TimeResponse:
    """
    Respond to sampled generalised forces held constant over each step (exact ZOH).

    Parameters
    ----------
    matrices : SystemMatrices
        Unbatched M, K, C.
    forces : numpy.ndarray, shape (S, 6)
        forces[k] acts from t_k = k dt to t_(k+1).
    dt : float
        Sample interval (s).
    initial_state : numpy.ndarray, shape (12,), optional
        [q, dq/dt] at t = 0; rest by default.

    Returns
    -------
    TimeResponse
        S + 1 samples, from t = 0 to S dt.

    """
    forces = np.asarray(forces, dtype=float)
    phi, gamma = ZohStepper(matrices, cache_size=1).transition(dt)
    states = np.empty((forces.shape[0] + 1, 12))
    states[0] = np.zeros(12) if initial_state is None else initial_state
    driven = forces @ gamma.T
    for k in range(forces.shape[0]):
        states[k + 1] = phi @ states[k] + driven[k]
    t = dt * np.arange(forces.shape[0] + 1)
    return TimeResponse(t, states[:, :6], states[:, 6:])


def impulse_response(matrices: SystemMatrices, duration: float, dt: float,
                     impulse: float = 1.0) -> TimeResponse:
    """
    Respond to an impulse ``impulse`` * T (N m s) about the torque axis at t = 0.

    The impulse sets dq/dt(0+) = M^-1 T impulse; the free response is then exact at every
    sample (x_(k+1) = expm(A dt) x_k).

    Parameters
    ----------
    matrices : SystemMatrices
        Unbatched M, K, C and T.
    duration, dt : float
        Length and sample interval (s).
    impulse : float
        Torque impulse (N m s).

    Returns
    -------
    TimeResponse

    """
    steps = int(round(duration / dt))
    initial = np.zeros(12)
    initial[6:] = np.linalg.solve(matrices.M, matrices.T) * impulse
    return sampled_response(matrices, np.zeros((steps, 6)), dt, initial_state=initial)
