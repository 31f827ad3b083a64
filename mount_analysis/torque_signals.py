"""
Sampled crank-torque signals (N m) for the torque source and for tests; no ROS.

Every generator takes the sample times ``t`` (s, from :func:`sample_times`) or the sample
count, and returns one torque value per sample. The torque source holds each sample until the
next one (zero-order hold), which is exactly what the node's simulation assumes.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

MODES = ('harmonic', 'sweep', 'impulse', 'engine_order')


def sample_times(count: int, rate_hz: float) -> np.ndarray:
    """Return the times ``k / rate_hz`` (s) of samples ``k = 0 .. count - 1``."""
    if rate_hz <= 0.0 or not math.isfinite(rate_hz):
        raise ValueError(f'rate_hz must be positive, got {rate_hz!r}')
    return np.arange(count) / rate_hz


def harmonic(t: np.ndarray, amplitude: float, frequency_hz: float,
             phase_rad: float = 0.0) -> np.ndarray:
    """Return ``amplitude sin(2 pi frequency_hz t + phase_rad)`` (N m)."""
    return amplitude * np.sin(2.0 * np.pi * frequency_hz * np.asarray(t) + phase_rad)


def sweep(t: np.ndarray, amplitude: float, f0_hz: float, f1_hz: float,
          duration_s: float) -> np.ndarray:
    """
    Return a linear chirp from ``f0_hz`` at t = 0 to ``f1_hz`` at ``duration_s`` (N m).

    The phase is ``2 pi (f0 t + (f1 - f0) t^2 / (2 duration))``, so the instantaneous
    frequency rises linearly.
    """
    if duration_s <= 0.0:
        raise ValueError(f'duration_s must be positive, got {duration_s!r}')
    t = np.asarray(t)
    phase = 2.0 * np.pi * (f0_hz * t + (f1_hz - f0_hz) * t * t / (2.0 * duration_s))
    return amplitude * np.sin(phase)


def impulse(count: int, rate_hz: float, impulse_n_m_s: float) -> np.ndarray:
    """
    Return an impulse ``impulse_n_m_s`` (N m s) as one sample of height ``impulse * rate``.

    Held for one sample interval ``1 / rate_hz`` the first sample carries the whole impulse;
    every other sample is zero.
    """
    if rate_hz <= 0.0:
        raise ValueError(f'rate_hz must be positive, got {rate_hz!r}')
    samples = np.zeros(count)
    if count:
        samples[0] = impulse_n_m_s * rate_hz
    return samples


def firing_order(cylinders: int) -> float:
    """Return the firing order of a four-stroke engine: ``cylinders / 2`` per revolution."""
    if cylinders < 1:
        raise ValueError(f'cylinders must be at least 1, got {cylinders!r}')
    return cylinders / 2.0


def engine_order(t: np.ndarray, amplitude: float, rpm: float, cylinders: int,
                 order: float = 0.0, harmonics: int = 1) -> np.ndarray:
    """
    Return the fluctuating firing torque of a four-stroke engine (N m).

    A simple model of the gas torque about its mean: the sum over h = 1 .. ``harmonics`` of
    ``amplitude / h * sin(2 pi h order rpm / 60 t)``. The fundamental ``order`` defaults to the
    firing order ``cylinders / 2`` (a V6 fires 3 times per revolution: at 800 rpm, 40 Hz);
    higher harmonics of the firing order fall off as 1/h.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times (s).
    amplitude : float
        Amplitude of the fundamental (N m).
    rpm : float
        Crankshaft speed (rev/min).
    cylinders : int
        Number of cylinders.
    order : float
        Fundamental order (per revolution); 0 picks the firing order.
    harmonics : int
        Number of harmonics of the fundamental to add (1: a pure sine).

    Returns
    -------
    numpy.ndarray
        Torque per sample (N m).

    """
    if harmonics < 1:
        raise ValueError(f'harmonics must be at least 1, got {harmonics!r}')
    fundamental = order if order > 0.0 else firing_order(cylinders)
    frequency_hz = fundamental * rpm / 60.0
    t = np.asarray(t)
    torque = np.zeros(t.shape)
    for h in range(1, harmonics + 1):
        torque += harmonic(t, amplitude / h, h * frequency_hz)
    return torque


def signal(mode: str, count: int, rate_hz: float, settings: dict[str, Any]) -> np.ndarray:
    """
    Return ``count`` samples of signal ``mode`` at ``rate_hz``.

    ``settings`` holds the torque source's parameter values: ``amplitude``, ``frequency_hz``
    (harmonic); ``f0_hz``, ``f1_hz``, ``duration`` (sweep); ``impulse`` (impulse); ``rpm``,
    ``order``, ``cylinders``, ``harmonics`` (engine_order).
    """
    t = sample_times(count, rate_hz)
    if mode == 'harmonic':
        return harmonic(t, settings['amplitude'], settings['frequency_hz'])
    if mode == 'sweep':
        return sweep(t, settings['amplitude'], settings['f0_hz'], settings['f1_hz'],
                     settings['duration'])
    if mode == 'impulse':
        return impulse(count, rate_hz, settings['impulse'])
    if mode == 'engine_order':
        return engine_order(t, settings['amplitude'], settings['rpm'], settings['cylinders'],
                            settings['order'], settings['harmonics'])
    raise ValueError(f'mode must be one of {", ".join(MODES)}, got {mode!r}')
