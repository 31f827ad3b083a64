"""
Event-driven exact zero-order-hold simulation of the powertrain; no ROS.

:class:`Simulation` is what the node runs for every incoming torque message. A message at
stamp t_k carrying generalised force f_k (``[force; torque]`` about the CG, body frame):

1. advances the state from the previous stamp t_(k-1) to t_k holding the previous force
   f_(k-1), exactly for a piecewise-constant input whatever the step (see
   :mod:`mount_analysis.zoh`): in modal coordinates z = V^-1 x, z+ = e^(lambda h) z +
   (e^(lambda h) - 1) / lambda V^-1 B f, which costs n complex exponentials for a new step
   length, so stamps from a real clock (every step a little different) cost about what a
   regular grid does.
   When the model's eigenvector matrix V is ill-conditioned (decided once per model,
   :attr:`Simulation.stepping` says which), and for steps too long for the modal form, the
   step is the matrix exponential of the augmented matrix instead, cached per step size in
   whole nanoseconds;
2. yields the state at t_k, stamped t_k, with the wrench each mount puts into the chassis;
3. holds f_k from t_k on.

It also keeps the range of each mount's compression g_i^T q over the accepted steps since
:meth:`Simulation.take_compression_amplitude` was last called: half of it is the compression
amplitude the node compares with the band of its operating amplitude
(:mod:`mount_analysis.operating_point`).

The first message (and the first after :meth:`Simulation.reset`) starts from rest: it yields
the rest state at its own stamp and only sets the held force.

A message is dropped, counted per :class:`DropReason` and leaves the state untouched when

- ``wrong_frame``: its frame_id is neither the configured body frame nor empty;
- ``non_finite``: a component is NaN or infinite;
- ``out_of_range``: a component's magnitude exceeds :attr:`Simulation.force_limit`, a bound
  derived from the model (:func:`force_limit`: :data:`MAX_STATIC_DEFLECTION` times the largest
  eigenvalue of K, the force or torque that would deflect even the stiffest direction by 1 km
  or 1000 rad, at most :data:`FORCE_LIMIT_CAP`), so that no response can overflow; also a
  step whose result would not be finite (the simulation then restarts from rest);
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

from enum import Enum
import math
from typing import Any, NamedTuple, Sequence

import numpy as np

from mount_analysis.model import DesignArrays
from mount_analysis.mount_dynamics import compression_axes, state_space_model
from mount_analysis.zoh import modal_zoh, ModalZoh, TransitionCache

NANOSECONDS = 1_000_000_000
# Modal components that decayed 150 decades below the largest (or below 1e-250) are set to
# zero, at least every 50 decades of decay of the fastest mode: a mode left to decay alone
# would otherwise become subnormal, and arithmetic on subnormals is many times slower.
FLUSH_RELATIVE = 1e-150
FLUSH_ABSOLUTE = 1e-250
FLUSH_DECADES = 50.0
# The largest generalised force component accepted: MAX_STATIC_DEFLECTION (m or rad) times the
# largest eigenvalue of K (N/m or N m/rad), and never more than FORCE_LIMIT_CAP (N or N m).
MAX_STATIC_DEFLECTION = 1e3
FORCE_LIMIT_CAP = 1e12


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
    OUT_OF_RANGE = 'out_of_range'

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


def force_limit(stiffness: np.ndarray) -> float:
    """
    Return the largest generalised force component (N or N m) a model accepts.

    Parameters
    ----------
    stiffness : numpy.ndarray, shape (6, 6)
        The model's stiffness matrix K.

    Returns
    -------
    float
        :data:`MAX_STATIC_DEFLECTION` times the largest eigenvalue magnitude of K, capped at
        :data:`FORCE_LIMIT_CAP` (the cap also when K is zero or not finite).

    """
    try:
        largest = float(np.max(np.abs(np.linalg.eigvalsh(stiffness))))
    except np.linalg.LinAlgError:
        return FORCE_LIMIT_CAP
    if not math.isfinite(largest) or largest <= 0.0:
        return FORCE_LIMIT_CAP
    return min(FORCE_LIMIT_CAP, MAX_STATIC_DEFLECTION * largest)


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
    stepping : {'auto', 'expm'}
        'auto': modal stepping when the model allows it (see :attr:`stepping`); 'expm':
        always the cached augmented-matrix exponential.
    time_jump_reset_ns : int, optional
        A stamp earlier than the previous one by more than this restarts from rest; None
        (default): every earlier stamp is a ``not_later`` drop.

    """

    def __init__(self, design: DesignArrays, frame_id: str, cache_size: int = 64,
                 stepping: str = 'auto', time_jump_reset_ns: int | None = None) -> None:
        if stepping not in ('auto', 'expm'):
            raise ValueError(f'stepping must be auto or expm, got {stepping!r}')
        self._cache_size = cache_size
        self._allow_modal = stepping == 'auto'
        self._state_and_force = np.zeros(0)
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
        system, inputs = model.system, model.inputs
        self._mount_count = len(design.mount_names)
        self.force_limit = force_limit(design.matrices().single().K)
        # The outputs of a state: the mount wrenches, then [g_i^T q; -g_i^T q], so that one
        # maximum keeps both ends of every mount's compression range.
        axes = compression_axes(design)[0]
        signed = np.zeros((2 * self._mount_count, system.shape[0]))
        signed[:, :6] = np.concatenate([axes, -axes])
        self._output_map = np.ascontiguousarray(np.concatenate([model.mount_map, signed]))
        self._wrench_end = system.shape[0] + 6 * self._mount_count
        self._compression_extremes = np.full(2 * self._mount_count, -np.inf)
        self._states = system.shape[0]
        previous = self._state_and_force
        self._state_and_force = np.zeros(system.shape[0] + inputs.shape[1])
        if previous.size == self._state_and_force.size:
            self._state_and_force[:] = previous
        elif previous.size:  # the mounts' internal states changed: they start at rest
            self._state_and_force[:12] = previous[:12]
            self._state_and_force[-6:] = previous[-6:]
        self._transitions = TransitionCache(system, inputs, self._cache_size)
        self._modal = modal_zoh(system, inputs) if self._allow_modal else None
        self._modal_limit_ns = 0
        self._growth_ns = 0
        self._unflushed_ns = 0
        if self._modal is not None:
            self._modal_limit_ns = int(min(self._modal.max_step, 1e3) * NANOSECONDS)
            fastest_decay = float(np.max(-self._modal.poles.real, initial=0.0))
            self._flush_ns = int(min(FLUSH_DECADES * math.log(10.0) / fastest_decay, 1e3)
                                 * NANOSECONDS) if fastest_decay > 0.0 else 10**15
            self._modal_outputs = np.concatenate(
                [self._modal.vectors, self._output_map @ self._modal.vectors])
        self._sync_modal_state()
        self.frame_id = frame_id
        self.mount_names = tuple(design.mount_names)

    def _sync_modal_state(self) -> None:
        """Set the modal state V^-1 x and the held force's modal terms from the physical ones."""
        if self._modal is not None:
            self._modal_state = self._modal.inverse @ self._state_and_force[:self._states]
            self._hold_modal_force()

    def _hold_modal_force(self) -> None:
        """Set the modal terms of the held force f: V^-1 B f / lambda (and V^-1 B f at 0)."""
        force = self._state_and_force[self._states:]
        self._modal_offset = self._modal.modal_offsets @ force
        rigid = self._modal.rigid_inputs
        self._rigid_force = None if rigid is None else rigid @ force

    @property
    def stepping(self) -> str:
        """Return how steps are computed for this model: 'modal' or 'expm' (V ill-conditioned)."""
        return 'modal' if self._modal is not None else 'expm'

    @property
    def modal_form(self) -> ModalZoh | None:
        """Return the model's modal form (None when V is too ill-conditioned for it)."""
        return self._modal

    def reset(self) -> None:
        """Return to rest with no held force and forget the previous stamp."""
        self._state_and_force[:] = 0.0
        self._previous_ns = None
        self._sync_modal_state()

    def restore(self, state: Sequence[float], held_force: Sequence[float],
                previous_stamp_ns: int) -> None:
        """
        Continue from a known point: state (as :attr:`state`), held force (6,) and its stamp.

        Used to re-simulate a log whose recording started mid-run.
        """
        self._state_and_force[:self._states] = state
        self._state_and_force[self._states:] = held_force
        self._previous_ns = int(previous_stamp_ns)
        self._sync_modal_state()

    @property
    def state(self) -> np.ndarray:
        """Return a copy of the state [q, dq/dt] (12,), then any internal states."""
        return self._state_and_force[:self._states].copy()

    @property
    def held_force(self) -> np.ndarray:
        """Return a copy of the generalised force being held (6,)."""
        return self._state_and_force[self._states:].copy()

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
        return self._transitions.matrix(dt_ns, dt_ns / NANOSECONDS)

    def drop(self, reason: DropReason) -> DropReason:
        """Count a message dropped for ``reason`` (one of :data:`DROP_REASONS`); return it."""
        self.dropped[reason] += 1
        return reason

    def drop_description(self, reason: DropReason, frame_id: str) -> str:
        """
        Return what a log says of a message dropped for ``reason``.

        For ``wrong_frame`` it names the expected and the received frame.
        """
        if reason is DropReason.WRONG_FRAME:
            return (f'{reason}: expected frame_id {self.frame_id!r} or empty, '
                    f'received {frame_id!r}')
        return str(reason)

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
        if max(map(abs, wrench)) > self.force_limit:
            return DropReason.OUT_OF_RANGE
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
        buffer, states = self._state_and_force, self._states
        if self._previous_ns is None:
            outputs = self._physical_outputs(buffer[:states].copy())
        elif stamp_ns - self._previous_ns <= self._modal_limit_ns:
            outputs = self._modal_step(stamp_ns - self._previous_ns)
            buffer[:states] = outputs[:states]
        else:
            state = self.transition(stamp_ns - self._previous_ns) @ buffer
            buffer[:states] = state
            outputs = self._physical_outputs(state)
        if not np.isfinite(outputs).all():  # out of range after all: restart from rest
            self.reset()
            return self.drop(DropReason.OUT_OF_RANGE)
        extremes = self._compression_extremes
        np.maximum(extremes, outputs[self._wrench_end:], out=extremes)
        buffer[states:] = wrench
        if self._modal is not None:
            self._hold_modal_force()
        self._previous_ns = stamp_ns
        self.simulated += 1
        return StepResult(stamp_ns, outputs[:6], outputs[6:12], buffer[states:].copy(),
                          outputs[states:self._wrench_end].reshape(self._mount_count, 6))

    def take_compression_amplitude(self) -> np.ndarray | None:
        """
        Return half the range of each mount's compression over the steps since the last call.

        Returns
        -------
        numpy.ndarray, shape (n,), or None
            (max - min) / 2 of g_i^T q (m) per mount over the accepted steps since the previous
            call (or the model's build), None when there was none. The window starts anew.

        """
        extremes = self._compression_extremes
        if not self._mount_count or extremes[0] == -np.inf:
            return None
        count = self._mount_count
        amplitude = 0.5 * (extremes[:count] + extremes[count:])  # (max - min) / 2
        extremes.fill(-np.inf)
        return amplitude

    def _modal_step(self, dt_ns: int) -> np.ndarray:
        """
        Step the modal state by ``dt_ns``; return [x; mount wrenches; g^T q; -g^T q] after it.

        z+ = e^(lambda h) z + (e^(lambda h) - 1) / lambda V^-1 B f is computed as
        z + (e^(lambda h) - 1) (z + V^-1 B f / lambda), plus h V^-1 B f for lambda = 0.
        """
        if dt_ns != self._growth_ns:  # a regular stream reuses the last step's
            self._growth = self._modal.growth(dt_ns / NANOSECONDS)
            self._growth_ns = dt_ns
        modal_state = self._modal_state
        deviation = modal_state + self._modal_offset
        deviation *= self._growth
        modal_state += deviation
        if self._rigid_force is not None:
            modal_state += (dt_ns / NANOSECONDS) * self._rigid_force
        self._unflushed_ns += dt_ns
        if self._unflushed_ns >= self._flush_ns:
            self._unflushed_ns = 0
            magnitude = np.abs(modal_state)
            modal_state[magnitude < max(FLUSH_RELATIVE * magnitude.max(), FLUSH_ABSOLUTE)] = 0.0
        return (self._modal_outputs @ modal_state).real

    def _physical_outputs(self, state: np.ndarray) -> np.ndarray:
        """Return the outputs (see :meth:`_modal_step`) of a state; set the modal state from it."""
        if self._modal is not None:
            self._modal_state = self._modal.inverse @ state
        return np.concatenate([state, self._output_map @ state])
