"""
Harmonic balance: the frequency response at a torque amplitude, with amplitude-dependent mounts.

At a torque amplitude T0 (N m) and a frequency w, mount i's compression amplitude is
X_i = |g_i^T Q| T0 with Q the response to the unit torque and g_i its compression axis
(X_i = |e_r,i . (Q_xyz + Q_theta x r_i)| T0), and its axial stiffness is K*_i(w, X_i) of
:mod:`mount_analysis.amplitude_models`. The first-harmonic balance

    (K - w^2 M + i w C + sum_i K*_i(w, X_i) g_i g_i^T) Q = T,   X_i = T0 |g_i^T Q|

is solved at every frequency by a fixed-point iteration on the X_i, starting from the linear
solution. The amplitude models change the linear dynamic stiffness D(w) by a diagonal
Delta(X) along the compression axes G (n x 6), so with H = D^-1 G^T and c0 = T0 G D^-1 T the
compressions satisfy the n x n system (I + G H Delta(X)) c = c0: each iteration costs an n x n
solve per frequency, the two 6 x 6 solves (D itself, then the final matrix) are done once.
The response Q then describes the first harmonic: Q T0 is the motion at that amplitude. Any
generalised force per frequency can take the unit torque's place (an engine order's at each
speed, :mod:`mount_analysis.runup`).
"""

from __future__ import annotations

from dataclasses import dataclass
import numpy as np

from mount_analysis.amplitude_models import AmplitudeModels
from mount_analysis.model import MountingSystem
from mount_analysis.mount_dynamics import branch_dynamic_stiffness, compression_axes
from mount_analysis.mount_dynamics import dynamic_mount_wrenches
from mount_analysis.response import dynamic_stiffness

RELATIVE_TOLERANCE = 1e-10
MAX_ITERATIONS = 25
MIN_STEP_FRACTION = 1.0 / 1024.0


class HarmonicBalanceError(ValueError):
    """The fixed point was not reached at some frequencies (listed in ``frequencies_hz``)."""

    def __init__(self, frequencies_hz: np.ndarray, residual: float) -> None:
        self.frequencies_hz = np.asarray(frequencies_hz, dtype=float)
        shown = ', '.join(f'{f:.6g}' for f in self.frequencies_hz[:10])
        more = f' and {self.frequencies_hz.size - 10} more' if self.frequencies_hz.size > 10 \
            else ''
        super().__init__(f'the harmonic balance does not converge at {shown}{more} Hz '
                         f'(largest relative residual {residual:.3g} after {MAX_ITERATIONS} '
                         'iterations)')


@dataclass(frozen=True)
class HarmonicBalance:
    """
    The describing-function response of one design at a torque amplitude.

    Attributes
    ----------
    torque_nm : float
        Torque amplitude T0 (N m).
    response : numpy.ndarray, shape (F, 6), complex
        Q per unit torque (m, rad per N m): the first harmonic is T0 Q.
    wrenches : numpy.ndarray, shape (F, n, 6), complex
        Each mount's wrench into the chassis per unit torque, amplitude models included.
    mount_amplitude_m : numpy.ndarray, shape (F, n)
        Compression amplitude X_i of each mount at T0 (m).
    iterations : numpy.ndarray of int, shape (F,)
        Fixed-point iterations at each frequency (0: the linear solution is the fixed point).
    residual : numpy.ndarray, shape (F,)
        max_i | T0 |g_i^T Q| - X_i | / max_i X_i at the returned solution.

    """

    torque_nm: float
    response: np.ndarray
    wrenches: np.ndarray
    mount_amplitude_m: np.ndarray
    iterations: np.ndarray
    residual: np.ndarray


def _relative_gap(amplitude: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Return max_i |target_i - X_i| / max_i target_i per frequency (0 when all vanish)."""
    scale = np.max(np.abs(target), axis=-1)
    gap = np.max(np.abs(target - amplitude), axis=-1)
    return np.where(scale > 0.0, gap / np.where(scale > 0.0, scale, 1.0), 0.0)


@dataclass(frozen=True)
class _ReducedBalance:
    """
    The balance on the mounts with amplitude models: (I + A Delta(X)) c = c0 at F frequencies.

    Mounts without a model have Delta = 0, so the rows of the others close on themselves.
    """

    models: AmplitudeModels
    coupling: np.ndarray
    compression0: np.ndarray
    track: np.ndarray

    def _matrix(self, index: np.ndarray, amplitude: np.ndarray) -> np.ndarray:
        change = self.models.stiffness_change(amplitude, self.track[index])
        return np.eye(amplitude.shape[1]) + self.coupling[index] * change[:, None, :]

    def misfit(self, index: np.ndarray, amplitude: np.ndarray) -> np.ndarray:
        """Return |c(X)| - X at the frequencies ``index``, (I, m)."""
        compression = np.linalg.solve(self._matrix(index, amplitude),
                                      self.compression0[index, :, None])[..., 0]
        return np.abs(compression) - amplitude

    def jacobian(self, index: np.ndarray, amplitude: np.ndarray) -> np.ndarray:
        """
        Return d(|c(X)| - X) / dX, (I, m, m), analytically.

        dc / dX_k = -(I + A Delta)^-1 A e_k Delta'_k c_k and d|c_j| = Re(conj(c_j) dc_j) / |c_j|.
        """
        count = amplitude.shape[1]
        rhs = np.concatenate([self.compression0[index, :, None], self.coupling[index]], axis=2)
        solved = np.linalg.solve(self._matrix(index, amplitude), rhs)
        compression, spread = solved[..., 0], solved[..., 1:]
        slope = self.models.stiffness_slope(amplitude, self.track[index])
        derivative = -spread * (slope * compression)[:, None, :]
        magnitude = np.abs(compression)
        unit = np.where(magnitude > 0.0, compression.conj() / np.where(magnitude > 0.0,
                                                                       magnitude, 1.0), 0.0)
        return (unit[..., None] * derivative).real - np.eye(count)


def _fixed_point(balance: _ReducedBalance) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the amplitudes X (F, m) with X = |c(X)| and the Newton iterations per frequency.

    The root of |c(X)| - X is found by Newton's method (analytic Jacobian, step halving) from
    X = |c0| (the linear solution); where that start does not converge, again from the
    small-amplitude solution |c(0)| and from the neighbouring frequencies' solutions
    (iterations of every start counted).
    """
    everywhere = np.arange(balance.compression0.shape[0])
    amplitude, iterations, converged = _newton(balance, everywhere,
                                               np.abs(balance.compression0))
    starts = (lambda index: balance.misfit(index, np.zeros((index.size, amplitude.shape[1]))),
              lambda index: np.roll(amplitude, 1, axis=0)[index],
              lambda index: np.roll(amplitude, -1, axis=0)[index])
    for start in starts:
        index = np.flatnonzero(~converged)
        if not index.size:
            break
        retry, count, done = _newton(balance, index, start(index))
        amplitude[index[done]] = retry[done]
        iterations[index] += count
        converged[index[done]] = True
    return amplitude, iterations


def _newton(balance: _ReducedBalance, frequencies: np.ndarray,
            start: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return X, iterations and convergence of Newton's method from ``start``."""
    amplitude = np.array(start, dtype=float)
    scale = np.max(np.abs(balance.compression0[frequencies]), axis=1)
    scale = np.where(scale > 0.0, scale, 1.0)
    iterations = np.zeros(amplitude.shape[0], dtype=int)
    error = balance.misfit(frequencies, amplitude)

    def unconverged() -> np.ndarray:
        return np.max(np.abs(error), axis=1) > RELATIVE_TOLERANCE * scale

    for _ in range(MAX_ITERATIONS):
        index = np.flatnonzero(unconverged())
        if not index.size:
            break
        x, e = amplitude[index], error[index]
        jacobian = balance.jacobian(frequencies[index], x)
        determinant = np.linalg.det(jacobian)
        singular = ~np.isfinite(determinant) | (determinant == 0.0)
        jacobian[singular] = -np.eye(x.shape[1])
        step = -np.linalg.solve(jacobian, e[..., None])[..., 0]
        norm = np.max(np.abs(e), axis=1)
        accepted = np.zeros(index.size, dtype=bool)
        trial_x, trial_e = x.copy(), e.copy()
        fraction = 1.0
        while fraction >= MIN_STEP_FRACTION and not np.all(accepted):
            todo = np.flatnonzero(~accepted)
            candidate = np.maximum(x[todo] + fraction * step[todo], 0.0)
            candidate_error = balance.misfit(frequencies[index[todo]], candidate)
            better = np.max(np.abs(candidate_error), axis=1) < norm[todo]
            trial_x[todo[better]], trial_e[todo[better]] = candidate[better], \
                candidate_error[better]
            accepted[todo[better]] = True
            fraction *= 0.5
        stuck = ~accepted  # no descent along Newton's step: a damped fixed-point step
        trial_x[stuck] = x[stuck] + MIN_STEP_FRACTION * e[stuck]
        trial_e[stuck] = balance.misfit(frequencies[index[stuck]], trial_x[stuck])
        amplitude[index], error[index] = trial_x, trial_e
        iterations[index] += 1
    return amplitude, iterations, ~unconverged()


def harmonic_balance(system: MountingSystem, omega: np.ndarray, torque_nm: float,
                     force: np.ndarray | None = None) -> HarmonicBalance:
    """
    Solve the first-harmonic balance at torque amplitude ``torque_nm`` at every frequency.

    Parameters
    ----------
    system : MountingSystem
        The design; its mounts' ``decoupler_gap_m`` and ``payne`` are the amplitude models.
    omega : numpy.ndarray, shape (F,)
        Angular frequencies (rad/s).
    torque_nm : float
        Torque amplitude T0 > 0 (N m).
    force : numpy.ndarray, shape (F, 6), complex, optional
        The generalised force per unit T0 at each frequency (default: the unit torque T at
        every one); an engine order's force with ``torque_nm`` 1 gives its response itself.

    Returns
    -------
    HarmonicBalance

    Raises
    ------
    HarmonicBalanceError
        Naming the frequencies (Hz) where the fixed point is not reached.

    """
    omega = np.asarray(omega, dtype=float)
    design = system.design()
    models = AmplitudeModels.of_mounts(system.mounts)
    matrices = design.matrices()
    axes = compression_axes(design)[0]
    count = axes.shape[0]
    branches = branch_dynamic_stiffness(design.maxwell_stiffness[0], design.maxwell_damping[0],
                                        design.track[0], omega)
    track = branch_dynamic_stiffness(np.zeros((count, 0)), np.zeros((count, 0)),
                                     design.track[0], omega).T
    linear = dynamic_stiffness(matrices.M, matrices.K, matrices.C, omega)[0]
    linear = linear + np.einsum('mf,mi,mj->fij', branches, axes, axes)
    if force is None:
        force = np.broadcast_to(matrices.T[0], (omega.size, 6))
    force = np.asarray(force, dtype=complex)
    rhs = np.concatenate([force[:, :, None], np.broadcast_to(axes.T, (omega.size, 6, count))],
                         axis=2)
    solved = np.linalg.solve(linear, rhs)
    compression0 = torque_nm * (solved[:, :, 0] @ axes.T)
    coupling = np.einsum('mi,fik->fmk', axes, solved[:, :, 1:])
    modelled = models.mounts_with_models
    reduced = _ReducedBalance(models.subset(modelled), coupling[:, modelled][:, :, modelled],
                              compression0[:, modelled], track[:, modelled])
    amplitude = np.abs(compression0)
    amplitude[:, modelled], iterations = _fixed_point(reduced)
    change = models.stiffness_change(amplitude, track)
    matrix = linear + np.einsum('fm,mi,mj->fij', change, axes, axes)
    response = np.linalg.solve(matrix, force[:, :, None])[..., 0]
    balanced = torque_nm * np.abs(response @ axes.T)
    residual = _relative_gap(amplitude[:, modelled], balanced[:, modelled])
    amplitude = np.where(np.isin(np.arange(count), modelled), amplitude, balanced)
    failed = residual > np.sqrt(RELATIVE_TOLERANCE)
    if np.any(failed):
        raise HarmonicBalanceError(omega[failed] / (2.0 * np.pi), float(residual.max()))
    wrenches = dynamic_mount_wrenches(design, response[None], omega)[0]
    wrenches = wrenches + (change * (response @ axes.T))[..., None] * axes[None]
    return HarmonicBalance(float(torque_nm), response, wrenches, amplitude, iterations,
                           residual)
