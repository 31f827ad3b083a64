"""
The linear model at an operating amplitude, and the band of amplitudes where it holds.

Mounts with amplitude models (:mod:`mount_analysis.amplitude_models`) have, at a compression
amplitude X, the describing-function stiffness

    K*(w, X) = k_a P(X) + i w c_a + sum_j (Maxwell branch j)(w) + N(X / delta) K_t*(w).

At one amplitude X_op this is a linear mount again (:func:`linearised_system`):

- the Payne factor scales the rate, k_a -> P(X_op) k_a;
- the track [k_t, c_t, m_t] becomes N [k_t, c_t, m_t] with N = N(X_op / delta). The branch
  transmits k_t Z / (k_t + Z) with Z = i w c_t - w^2 m_t; scaling k_t and Z by N scales that by
  N at every frequency, and its time constants (c_t / k_t, m_t / c_t, sqrt(m_t / k_t)) and the
  poles of its internal states stay: the state space of
  :func:`mount_analysis.mount_dynamics.state_space_model` keeps its exact ZOH. At N = 0 (X_op
  at most delta) the track transmits nothing and adds no state.

The linearised mounts carry no amplitude models (they are applied). With the ``rayleigh``
damping model the beta K part of C follows the softened rate; with ``mount`` (and ``none``) C
is unchanged, as the harmonic balance of :mod:`mount_analysis.amplitude_response` has it.

The node simulates and analyses the model at ``simulation.operating_amplitude_m``
(:func:`operating_system`; 0: the linear model, the system itself). The linearisation holds
for the amplitudes where every frequency's K*(w, X) of a mount stays within
:data:`LINEARISATION_TOLERANCE` of K*(w, X_op), relative to |K*(w, X_op)|, over the analysis
band (:func:`linearisation_band`): a band [low, high] per mount around X_op, searched over
:data:`SEARCH_DECADES` decades either side (beyond them low is 0, high infinite), and
[0, inf) for a mount without amplitude models.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Protocol

import numpy as np

from mount_analysis.amplitude_models import AmplitudeModels
from mount_analysis.model import Mount, MountingSystem
from mount_analysis.mount_dynamics import axial_dynamic_stiffness, branch_dynamic_stiffness

LINEARISATION_TOLERANCE = 0.1
SEARCH_DECADES = 6.0
SEARCH_POINTS_PER_DECADE = 20
BISECTIONS = 40


class OperatingConfiguration(Protocol):
    """What :func:`operating_system` reads of a configuration (``Configuration`` has it)."""

    system: MountingSystem
    node: Any


def linearised_mount(mount: Mount, amplitude_m: float) -> Mount:
    """
    Return ``mount`` linearised at compression amplitude ``amplitude_m`` (m).

    Its k_a is scaled by the Payne factor P(X), its track [k_t, c_t, m_t] by the dead-zone
    describing function N(X / delta), and its amplitude models are removed. A mount without
    amplitude models is returned as it is.
    """
    models = AmplitudeModels.of_mounts([mount])
    if not models.active:
        return mount
    amplitude = np.array([float(amplitude_m)])
    stiffness = np.array(mount.stiffness, dtype=float)
    stiffness[0] += float(models.rate_change(amplitude)[0])
    track = np.asarray(mount.track, dtype=float)
    if track.size:
        track = float(models.track_factor(amplitude)[0]) * track
    return replace(mount, stiffness=stiffness, track=track, decoupler_gap_m=0.0,
                   payne=np.zeros(0))


def linearised_system(system: MountingSystem, amplitude_m: float | np.ndarray) -> MountingSystem:
    """
    Return the linear model of ``system`` with its mounts at compression amplitudes X.

    Parameters
    ----------
    system : MountingSystem
        A design; its mounts' ``decoupler_gap_m`` and ``payne`` are the amplitude models.
    amplitude_m : float or array_like, shape (n,)
        X of every mount, or of each (m). X = 0 is the physical small-amplitude limit (no
        track behind a decoupler), not the linear model: see :func:`operating_system`.

    Returns
    -------
    MountingSystem
        The system itself when no mount has amplitude models; else one whose K*(w) of mount i
        is K*(w, X_i) of :mod:`mount_analysis.amplitude_models` at every frequency.

    """
    amplitude = np.broadcast_to(np.asarray(amplitude_m, dtype=float), (len(system.mounts),))
    if not AmplitudeModels.of_mounts(system.mounts).active:
        return system
    return replace(system, mounts=tuple(linearised_mount(mount, x)
                                        for mount, x in zip(system.mounts, amplitude)))


def operating_amplitude(config: OperatingConfiguration) -> float:
    """Return ``simulation.operating_amplitude_m`` of a configuration (m; 0: linear)."""
    return float(config.node.simulation.operating_amplitude_m)


def operating_system(config: OperatingConfiguration) -> MountingSystem:
    """
    Return the model the node simulates and analyses: linearised at the operating amplitude.

    ``config.system`` itself at ``simulation.operating_amplitude_m`` = 0 or without amplitude
    models (the same object: everything built from it is unchanged, bit for bit).
    """
    amplitude = operating_amplitude(config)
    return linearised_system(config.system, amplitude) if amplitude > 0.0 else config.system


@dataclass(frozen=True)
class LinearisationBand:
    """
    The compression amplitudes where each mount's linearisation holds.

    Attributes
    ----------
    amplitude_m : float
        The operating amplitude X_op (m); 0: the linear model (every band [0, inf)).
    mount_names : tuple of str
    low_m, high_m : numpy.ndarray, shape (n,)
        The band [low, high] of each mount (m); 0 and inf where unbounded.
    tolerance : float
        The largest relative change of K*(w, X) from K*(w, X_op) inside the band.

    """

    amplitude_m: float
    mount_names: tuple[str, ...]
    low_m: np.ndarray
    high_m: np.ndarray
    tolerance: float = LINEARISATION_TOLERANCE

    def outside(self, amplitude_m: np.ndarray) -> np.ndarray:
        """Return the indices of the mounts whose amplitude (n,) is outside their band."""
        amplitude = np.asarray(amplitude_m, dtype=float)
        return np.flatnonzero((amplitude < self.low_m) | (amplitude > self.high_m))


def _relative_change(models: AmplitudeModels, linear: np.ndarray, track: np.ndarray,
                     reference_m: float, amplitude_m: np.ndarray) -> np.ndarray:
    """Return max_w |K*(w, X) - K*(w, X_op)| / |K*(w, X_op)| of one mount at each X (G,)."""
    reference = models.stiffness_change(np.array([reference_m]), track[:, None])[:, 0]
    change = models.stiffness_change(np.asarray(amplitude_m, dtype=float)[:, None, None],
                                     track[None, :, None])[..., 0]
    scale = np.abs(linear + reference)
    scale = np.where(scale > 0.0, scale, np.inf)
    return np.max(np.abs(change - reference) / scale, axis=-1)


def _edge(deviation, reference_m: float, direction: float, tolerance: float) -> float:
    """Return where deviation(X) first exceeds ``tolerance`` going ``direction`` from X_op."""
    steps = int(SEARCH_DECADES * SEARCH_POINTS_PER_DECADE)
    grid = reference_m * 10.0 ** (direction * np.arange(1, steps + 1)
                                  / SEARCH_POINTS_PER_DECADE)
    beyond = np.flatnonzero(deviation(grid) > tolerance)
    if not beyond.size:
        return np.inf if direction > 0.0 else 0.0
    inside = reference_m if beyond[0] == 0 else grid[beyond[0] - 1]
    outside = grid[beyond[0]]
    for _ in range(BISECTIONS):
        middle = np.sqrt(inside * outside)
        if deviation(np.array([middle]))[0] > tolerance:
            outside = middle
        else:
            inside = middle
    return float(inside)


def linearisation_band(system: MountingSystem, amplitude_m: float, omega: np.ndarray,
                       tolerance: float = LINEARISATION_TOLERANCE) -> LinearisationBand:
    """
    Return each mount's band of compression amplitudes where the linearisation at X_op holds.

    Parameters
    ----------
    system : MountingSystem
        The design with its amplitude models (not the linearised one).
    amplitude_m : float
        X_op (m); 0: the linear model, which makes no amplitude claim (every band [0, inf)).
    omega : numpy.ndarray, shape (F,)
        Frequencies the stiffness is compared at (rad/s): the analysis band.
    tolerance : float
        Largest relative change of K*(w, X) from K*(w, X_op) in the band.

    Returns
    -------
    LinearisationBand
        [low, high] per mount: the amplitudes around X_op where max_w |K*(w, X) - K*(w, X_op)|
        / |K*(w, X_op)| <= ``tolerance`` (found on a grid of :data:`SEARCH_POINTS_PER_DECADE`
        points per decade, the edge then bisected).

    """
    count = len(system.mounts)
    low, high = np.zeros(count), np.full(count, np.inf)
    models = AmplitudeModels.of_mounts(system.mounts)
    omega = np.asarray(omega, dtype=float)
    for index in (models.mounts_with_models if amplitude_m > 0.0 else ()):
        mount = system.mounts[index]
        track = np.asarray(mount.track, dtype=float)
        track = track if track.size else np.zeros(3)
        linear = axial_dynamic_stiffness(mount.stiffness[0], mount.damping[0],
                                         mount.maxwell_stiffness, mount.maxwell_damping,
                                         mount.track, omega)
        track_stiffness = branch_dynamic_stiffness(np.zeros(0), np.zeros(0), track, omega)
        mount_models = models.subset(np.array([index]))

        def deviation(amplitude: np.ndarray) -> np.ndarray:
            return _relative_change(mount_models, linear, track_stiffness, amplitude_m,
                                    amplitude)

        low[index] = _edge(deviation, amplitude_m, -1.0, tolerance)
        high[index] = _edge(deviation, amplitude_m, 1.0, tolerance)
    return LinearisationBand(float(amplitude_m), tuple(system.mount_names), low, high,
                             tolerance)
