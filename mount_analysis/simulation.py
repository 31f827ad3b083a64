"""
Event-driven exact zero-order-hold simulation of the powertrain; no ROS.

:class:`Simulation` is what the node runs for every incoming torque message. A message at
stamp t_k carrying generalised force f_k (``[force; torque]`` about the CG, body frame):

1. advances the state from the previous stamp t_(k-1) to t_k holding the previous force
   f_(k-1) (exact for a piecewise-constant input: matrix exponential of the augmented matrix,
   cached per step size in whole nanoseconds);
2. yields the state at t_k, stamped t_k, with the wrench each mount puts into the chassis;
3. holds f_k from t_k on.

The first message (and the first after :meth:`Simulation.reset`) starts from rest: it yields
the rest state at its own stamp and only sets the held force.

A message is dropped, counted per :class:`DropReason` and leaves the state untouched when

- ``wrong_frame``: its frame_id is neither the configured body frame nor empty;
- ``non_finite``: a component is NaN or infinite;
- ``zero_stamp``: its stamp is exactly zero (an unstamped message cannot be placed in time);
- ``not_later``: its stamp is not later than the previous accepted one (by at most the
  time-jump threshold, see below);
- ``negative_stamp``: its stamp is before 1970 (``sec < 0``);
- ``invalid_nanosec``: its ``nanosec`` is not below 10^9 (an unnormalised stamp);
- ``failed``: processing it raised an error (counted by the node, see :meth:`Simulation.drop`).

Time jumps are handled the ROS way (tf2 clears its buffer on a jump back): with
``time_jump_reset_ns`` set, a stamp earlier than the previous accepted one by more than that
restarts the simulation from rest at the new stamp (counted in :attr:`Simulation.time_jumps`),
so one rogue future stamp costs one reset, not the rest of the stream.
"""

from __future__ import annotations

from collections import OrderedDict
from enum import Enum
import math
from typing import Any, NamedTuple, Sequence

import numpy as np

from mount_analysis.model import DesignArrays
from mount_analysis.mount_dynamics import state_space_model
from mount_analysis.response import zoh_discretise

NANOSECONDS = 1_000_000_000


class DropReason(str, Enum):
    """
    Why a message was dropped.

    A member is also its value, the name in documents and diagnostics: it compares, hashes,
    prints and serialises to JSON as that string.
    """

    WRONG_FRAME = 'wrong_frame'
    NON_FINITE = 'non_finite'
    ZERO_STAMP = 'zero_stamp'
    NOT_LATER = 'not_later'
    NEGATIVE_STAMP = 'negative_stamp'
    INVALID_NANOSEC = 'invalid_nanosec'
    FAILED = 'failed'

    def __str__(self) -> str:
        """Return the value, as the documents write it."""
        return self.value

    __format__ = str.__format__


DROP_REASONS = tuple(DropReason)


def header_stamp_ns(message: Any) -> int:
    """
    Return the header stamp of a stamped message in integer nanoseconds.

    Parameters
    ----------
    message : object
        Anything with ``header.stamp.sec`` and ``header.stamp.nanosec`` (a ROS message, a
        decoded log record).

    Returns
    -------
    int

    """
    stamp = message.header.stamp
    return int(stamp.sec) * NANOSECONDS + int(stamp.nanosec)


def stamp_drop_reason(sec: int, nanosec: int) -> DropReason | None:
    """
    Return the drop reason of a header stamp's fields, None for a well-formed stamp.

    Parameters
    ----------
    sec, nanosec : int
        ``builtin_interfaces/Time`` fields as received.

    Returns
    -------
    DropReason or None
        ``negative_stamp`` for ``sec < 0``, ``invalid_nanosec`` for ``nanosec >= 10**9``.

    """
    if sec < 0:
        return DropReason.NEGATIVE_STAMP
    if not 0 <= nanosec < NANOSECONDS:
        return DropReason.INVALID_NANOSEC
    return None


class StepResult(NamedTuple):
    """
    The state after one accepted message.

    Attributes
    ----------
    stamp_ns : int
        The message's stamp t_k (ns).
    position, velocity : numpy.ndarray, shape (6,)
        q(t_k) (m, rad) and dq/dt(t_k) (m/s, rad/s).
    effort : numpy.ndarray, shape (6,)
        The generalised force f_k held from t_k on (N, N m).
    mount_wrenches : numpy.ndarray, shape (n, 6)
        Per mount, K_i q + C_i dq/dt: the force (N) and moment about the CG (N m) it puts into
        the chassis, body frame. Their sum is K q + C dq/dt (minus any alpha M Rayleigh part,
        which acts on the body directly).

    """

    stamp_ns: int
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    mount_wrenches: np.ndarray


class Simulation:
    """
    Exact ZOH simulation of one design, driven by stamped generalised forces.

    Parameters
    ----------
    design : DesignArrays
        A batch of one design (N = 1).
    frame_id : str
        The body frame; incoming messages must name it or no frame.
    cache_size : int
        How many distinct step sizes keep their transition matrix.
    time_jump_reset_ns : int, optional
        A stamp earlier than the previous one by more than this restarts from rest; None
        (default): every earlier stamp is a ``not_later`` drop.

    """

    def __init__(self, design: DesignArrays, frame_id: str, cache_size: int = 64,
                 time_jump_reset_ns: int | None = None) -> None:
        self._cache_size = cache_size
        self._state_and_force = np.zeros(18)
        self._previous_ns: int | None = None
        self.time_jump_reset_ns = time_jump_reset_ns
        self.time_jumps = 0
        self.last_time_jump_ns = 0
        self.simulated = 0
        self.dropped = dict.fromkeys(DROP_REASONS, 0)
        self.rebuild(design, frame_id)

    def rebuild(self, design: DesignArrays, frame_id: str) -> None:
        """
        Switch to a new model and frame, keeping the state, the held force and the stamp.

        The next accepted message steps with the new model.
        """
        if design.size != 1:
            raise ValueError(f'the simulation runs one design, got a batch of {design.size}')
        model = state_space_model(design)  # [q, dq/dt] plus the mounts' internal states
        self._system, self._inputs = model.system, model.inputs
        self._mount_count = len(design.mount_names)
        self._mount_map = model.mount_map
        if self._state_and_force.size != model.size + 6:  # internal states start at rest
            resized = np.zeros(model.size + 6)
            resized[:12], resized[-6:] = self._state_and_force[:12], self._state_and_force[-6:]
            self._state_and_force = resized
        self._transitions: OrderedDict[int, np.ndarray] = OrderedDict()
        self.frame_id = frame_id
        self.mount_names = tuple(design.mount_names)

    def reset(self) -> None:
        """Return to rest with no held force and forget the previous stamp."""
        self._state_and_force[:] = 0.0
        self._previous_ns = None

    def restore(self, state: Sequence[float], held_force: Sequence[float],
                previous_stamp_ns: int) -> None:
        """
        Continue from a known point: state (as :attr:`state`), held force (6,) and its stamp.

        Used to re-simulate a log whose recording started mid-run.
        """
        self._state_and_force[:-6] = state
        self._state_and_force[-6:] = held_force
        self._previous_ns = int(previous_stamp_ns)

    @property
    def state(self) -> np.ndarray:
        """Return a copy of the state [q, dq/dt] (12,), then any internal states."""
        return self._state_and_force[:-6].copy()

    @property
    def held_force(self) -> np.ndarray:
        """Return a copy of the generalised force being held (6,)."""
        return self._state_and_force[-6:].copy()

    @property
    def previous_stamp_ns(self) -> int | None:
        """Return the stamp of the last accepted message (ns), None at rest after a reset."""
        return self._previous_ns

    @property
    def dropped_total(self) -> int:
        """Return the number of dropped messages over every reason."""
        return sum(self.dropped.values())

    def transition(self, dt_ns: int) -> np.ndarray:
        """Return [Phi, Gamma] (12, 18) of a step of ``dt_ns`` nanoseconds, cached."""
        matrix = self._transitions.get(dt_ns)
        if matrix is None:
            phi, gamma = zoh_discretise(self._system, self._inputs, dt_ns / NANOSECONDS)
            matrix = np.ascontiguousarray(np.concatenate([phi, gamma], axis=1))
            self._transitions[dt_ns] = matrix
            if len(self._transitions) > self._cache_size:
                self._transitions.popitem(last=False)
        return matrix

    def drop(self, reason: DropReason) -> DropReason:
        """Count a message dropped for ``reason`` (one of :data:`DROP_REASONS`); return it."""
        self.dropped[reason] += 1
        return reason

    def _jumps_back(self, stamp_ns: int) -> bool:
        """Whether ``stamp_ns`` is a jump back in time beyond the reset threshold."""
        return (self.time_jump_reset_ns is not None and self._previous_ns is not None
                and self._previous_ns - stamp_ns > self.time_jump_reset_ns)

    def check(self, stamp_ns: int, frame_id: str,
              wrench: Sequence[float]) -> DropReason | None:
        """Return the drop reason of a message, or None when it would be accepted."""
        if frame_id and frame_id != self.frame_id:
            return DropReason.WRONG_FRAME
        if not all(map(math.isfinite, wrench)):
            return DropReason.NON_FINITE
        if stamp_ns == 0:
            return DropReason.ZERO_STAMP
        if stamp_ns < 0:
            return DropReason.NEGATIVE_STAMP
        if self._previous_ns is not None and stamp_ns <= self._previous_ns \
                and not self._jumps_back(stamp_ns):
            return DropReason.NOT_LATER
        return None

    def accept(self, stamp_ns: int, frame_id: str,
               wrench: Sequence[float]) -> StepResult | DropReason:
        """
        Take one message: step and return the new state, or return the drop reason.

        Parameters
        ----------
        stamp_ns : int
            Header stamp (ns).
        frame_id : str
            Header frame_id.
        wrench : sequence of 6 float
            [force x, y, z (N); torque x, y, z (N m)] about the CG, body frame.

        Returns
        -------
        StepResult or DropReason
            The state at ``stamp_ns``, or one of :data:`DROP_REASONS`. After a jump back in
            time (see the module docstring) the state is the rest state at ``stamp_ns``.

        """
        reason = self.check(stamp_ns, frame_id, wrench)
        if reason is not None:
            return self.drop(reason)
        if self._jumps_back(stamp_ns):
            self.last_time_jump_ns = self._previous_ns - stamp_ns
            self.time_jumps += 1
            self.reset()
        buffer = self._state_and_force
        if self._previous_ns is None:
            state = buffer[:-6].copy()
        else:
            state = self.transition(stamp_ns - self._previous_ns) @ buffer
            buffer[:-6] = state
        buffer[-6:] = wrench
        self._previous_ns = stamp_ns
        self.simulated += 1
        return StepResult(stamp_ns, state[:6], state[6:12], buffer[-6:].copy(),
                          (self._mount_map @ state).reshape(self._mount_count, 6))
