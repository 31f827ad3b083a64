"""
Exact zero-order-hold (ZOH) transitions of x' = A x + B f for any step length; no ROS.

A step of length h holding f gives x+ = Phi(h) x + Gamma(h) f with Phi = e^(A h) and
Gamma = integral_0^h e^(A s) ds B: the top rows of the matrix exponential of the augmented
matrix [[A, B], [0, 0]] h (:func:`zoh_discretise`).

With A = V diag(lambda) V^-1 (:class:`ModalZoh`), Phi(h) = V diag(e^(lambda h)) V^-1 and
Gamma(h) = V diag((e^(lambda h) - 1) / lambda) V^-1 B (h where lambda = 0): a new h costs n
complex exponentials instead of an expm. That form loses about cond(V) * eps, and its
relative error grows with h (an eigenvalue error delta gives h delta), so it is used only when
V is well conditioned (:data:`MODAL_MAX_CONDITION`) and for steps up to a trusted length:
checked against the augmented expm once per model (:func:`modal_zoh`), at most
:data:`MODAL_MAX_PHASE` / max |lambda|. Other steps take the augmented expm, cached per step
length (:class:`TransitionCache`, the one cache of ZOH matrices). Near-defective A (a critically
damped mode, a rigid-body dof without damping) has an ill-conditioned V and takes the expm.

Everything here is generic in the state dimension n (A is n x n, B is n x m).
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Hashable

import numpy as np
from scipy.linalg import expm

MODAL_MAX_CONDITION = 1e4
MODAL_MAX_PHASE = 300.0
MODAL_CHECK_RTOL = 1e-13
MODAL_MIN_STEP_S = 1e-3
SHORT_CHECK_STEP_S = 1e-6


def zoh_discretise(system: np.ndarray, inputs: np.ndarray,
                   dt: float) -> tuple[np.ndarray, np.ndarray]:
    """
    Return (Phi, Gamma) of the exact zero-order-hold step x+ = Phi x + Gamma f.

    Uses the matrix exponential of the augmented matrix [[A, B], [0, 0]] dt.
    """
    states, input_count = inputs.shape
    augmented = np.zeros((states + input_count, states + input_count))
    augmented[:states, :states] = system
    augmented[:states, states:] = inputs
    exponential = expm(augmented * dt)
    return exponential[:states, :states], exponential[:states, states:]


class ModalZoh:
    """
    The eigen-decomposition A = V diag(lambda) V^-1 of one model, for ZOH steps of any length.

    Parameters
    ----------
    system : numpy.ndarray, shape (n, n)
        State matrix A.
    inputs : numpy.ndarray, shape (n, m)
        Input matrix B.

    Attributes
    ----------
    poles : numpy.ndarray, shape (n,), complex
        The eigenvalues lambda.
    vectors, inverse : numpy.ndarray, shape (n, n), complex
        V (unit columns) and V^-1.
    modal_inputs : numpy.ndarray, shape (n, m), complex
        V^-1 B.
    modal_offsets : numpy.ndarray, shape (n, m), complex
        diag(1 / lambda) V^-1 B (rows of lambda = 0 are zero): for a held f, z + offsets f is
        the modal state's distance from its equilibrium, which a step scales by e^(lambda h).
    rigid_inputs : numpy.ndarray, shape (n, m), complex, or None
        The rows of V^-1 B where lambda = 0 (others zero); None without such a pole.
    condition : float
        The 2-norm condition number of V.
    max_step : float
        Longest step (s) the modal form is trusted for (see :func:`modal_zoh`); before that
        check, MODAL_MAX_PHASE / max |lambda|.

    """

    def __init__(self, system: np.ndarray, inputs: np.ndarray) -> None:
        self.poles, self.vectors = np.linalg.eig(system)
        self.condition = float(np.linalg.cond(self.vectors))
        if np.isfinite(self.condition):
            self.inverse = np.linalg.inv(self.vectors)
        else:
            self.inverse = np.full_like(self.vectors, np.nan)
        self.modal_inputs = self.inverse @ inputs
        zero = self.poles == 0.0
        self._rigid = zero.astype(float) if zero.any() else None
        self._inverse_poles = np.divide(1.0, self.poles, out=np.zeros_like(self.poles),
                                        where=~zero)
        self.modal_offsets = self._inverse_poles[:, None] * self.modal_inputs
        self.rigid_inputs = None if self._rigid is None else \
            self._rigid[:, None] * self.modal_inputs
        largest = float(np.max(np.abs(self.poles), initial=0.0))
        self.max_step = MODAL_MAX_PHASE / largest if largest > 0.0 else np.inf

    @property
    def usable(self) -> bool:
        """Return whether V is conditioned well enough for the modal form."""
        return self.condition <= MODAL_MAX_CONDITION

    def coefficients(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """
        Return (e^(lambda dt), (e^(lambda dt) - 1) / lambda) per mode, each (n,) complex.

        The second is dt where lambda = 0; expm1 keeps it exact for tiny lambda dt.
        """
        exponent = self.poles * np.complex128(dt)
        held = np.expm1(exponent)
        decay = held + 1.0
        held *= self._inverse_poles
        if self._rigid is not None:
            held += self._rigid * dt
        return decay, held

    def growth(self, dt: float) -> np.ndarray:
        """Return e^(lambda dt) - 1 per mode, (n,) complex (expm1: exact for tiny lambda dt)."""
        return np.expm1(self.poles * np.complex128(dt))

    def transition(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Return the real (Phi, Gamma) of a step of ``dt`` seconds from the modal form."""
        decay, held = self.coefficients(dt)
        phi = ((self.vectors * decay) @ self.inverse).real
        gamma = ((self.vectors * held) @ self.modal_inputs).real
        return phi, gamma


def _agrees(modal: ModalZoh, system: np.ndarray, inputs: np.ndarray, dt: float) -> bool:
    """Return whether the modal (Phi, Gamma) of a step equal the augmented expm's."""
    expected = zoh_discretise(system, inputs, dt)
    return all(np.linalg.norm(actual - wanted) <= MODAL_CHECK_RTOL * np.linalg.norm(wanted)
               for actual, wanted in zip(modal.transition(dt), expected))


def modal_zoh(system: np.ndarray, inputs: np.ndarray) -> ModalZoh | None:
    """
    Return the modal form of (A, B), with its trusted step range, or None when not usable.

    It is usable when V is well conditioned and the modal step agrees with the augmented
    expm to MODAL_CHECK_RTOL for a short step (1 us) and for steps of at least
    MODAL_MIN_STEP_S. ``max_step`` becomes the longest of MODAL_MAX_PHASE / max |lambda|
    (at most 10 s) divided by 1, 4, 16, ... that agrees.
    """
    try:
        modal = ModalZoh(system, inputs)
    except np.linalg.LinAlgError:
        return None
    if not modal.usable or not _agrees(modal, system, inputs, SHORT_CHECK_STEP_S):
        return None
    step = min(modal.max_step, 10.0)
    while step >= MODAL_MIN_STEP_S:
        if _agrees(modal, system, inputs, step):
            modal.max_step = step
            return modal
        step /= 4.0
    return None


class TransitionCache:
    """
    [Phi | Gamma] (n, n + m) per step length, least recently used first out.

    The one cache of ZOH matrices, each from the augmented expm (:func:`zoh_discretise`).

    Parameters
    ----------
    system, inputs : numpy.ndarray
        A (n, n) and B (n, m).
    cache_size : int
        How many step lengths keep their matrix.

    """

    def __init__(self, system: np.ndarray, inputs: np.ndarray, cache_size: int) -> None:
        self.system, self.inputs = system, inputs
        self._size = cache_size
        self._matrices: OrderedDict[Hashable, np.ndarray] = OrderedDict()

    def __len__(self) -> int:
        """Return the number of cached step lengths."""
        return len(self._matrices)

    def matrix(self, key: Hashable, dt: float) -> np.ndarray:
        """Return [Phi | Gamma] of a step of ``dt`` seconds, cached under ``key``."""
        matrix = self._matrices.get(key)
        if matrix is None:
            phi, gamma = zoh_discretise(self.system, self.inputs, dt)
            matrix = np.ascontiguousarray(np.concatenate([phi, gamma], axis=1))
            self._matrices[key] = matrix
            if len(self._matrices) > self._size:
                self._matrices.popitem(last=False)
        else:
            self._matrices.move_to_end(key)
        return matrix
