"""
Amplitude-dependent mounts: the describing functions of a free decoupler and of Payne softening.

Both act along a mount's compression axis on the amplitude X of its compression, and both are
first-harmonic (describing-function) models: at a frequency w and an amplitude X a mount has
the axial dynamic stiffness

    K*(w, X) = k_a P(X) + i w c_a + sum_j (Maxwell branch j)(w) + N(X / delta) K_t*(w),

with K_t*(w) the inertia track's branch of :mod:`mount_analysis.mount_dynamics`.

- Free decoupler of half-gap delta (``decoupler_gap_m``): the decoupler plate takes the
  compression up to delta, so the track is driven by the compression through a dead zone of
  half-width delta. The track being linear, the first harmonic of its force is
  N(a) K_t*(w) X with the dead-zone describing function (Gelb & Vander Velde, Multiple-Input
  Describing Functions and Nonlinear System Design, McGraw-Hill, 1968)

      N(a) = 0 for a <= 1,  N(a) = 1 - (2 / pi) (asin(1 / a) + sqrt(1 - 1 / a^2) / a), a > 1,

  a = X / delta. Below the gap the track carries nothing, far above it N -> 1 and the linear
  K*(w) returns: the decoupler model of Colgate, J. E., Chang, C.-T., Chiou, Y.-C., Liu, W. K.
  and Keer, L. M., J. Sound Vib. 184(3):503-528, 1995, and Kim, G. and Singh, R., J. Sound
  Vib. 179(3):427-453, 1995.
- Payne softening (``payne: [ratio_inf, x_c, exponent]``): Kraus's model of filled rubber
  (Kraus, G., J. Appl. Polym. Sci. Appl. Polym. Symp. 39:75-92, 1984; the Payne effect after
  Payne, A. R., J. Appl. Polym. Sci. 6:57-63, 1962) for the storage rate,

      P(X) = ratio_inf + (1 - ratio_inf) / (1 + (X / x_c)^(2 exponent)),

  k_a P(X): k_a at small amplitudes, ratio_inf k_a at large ones. Kraus's matching loss term
  (a peak of the loss modulus near x_c) is not modelled: c_a and the branches do not change
  with amplitude, so Im K*(w, X) = Im of the linear model without the track plus N Im K_t* >= 0:
  every amplitude keeps the mount passive.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def dead_zone_describing_function(ratio: np.ndarray) -> np.ndarray:
    """
    Return N(a) of a unit-slope dead zone of half-width 1 driven by a sine of amplitude a.

    Parameters
    ----------
    ratio : array_like
        a = X / delta >= 0.

    Returns
    -------
    numpy.ndarray
        0 for a <= 1, rising to 1 as a grows.

    """
    a = np.asarray(ratio, dtype=float)
    inverse = 1.0 / np.where(a > 1.0, a, 1.0)
    value = 1.0 - (2.0 / np.pi) * (np.arcsin(inverse) + np.sqrt(1.0 - inverse ** 2) * inverse)
    return np.where(a > 1.0, np.clip(value, 0.0, 1.0), 0.0)


def dead_zone_slope(ratio: np.ndarray) -> np.ndarray:
    """Return dN / da = (4 / (pi a^2)) sqrt(1 - 1 / a^2) (0 for a <= 1)."""
    a = np.asarray(ratio, dtype=float)
    safe = np.where(a > 1.0, a, 1.0)
    return np.where(a > 1.0, 4.0 / (np.pi * safe ** 2) * np.sqrt(1.0 - 1.0 / safe ** 2), 0.0)


def payne_factor(amplitude: np.ndarray, ratio_inf: float, corner_m: float,
                 exponent: float) -> np.ndarray:
    """Return P(X) = ratio_inf + (1 - ratio_inf) / (1 + (X / x_c)^(2 exponent)) of k_a."""
    scaled = (np.asarray(amplitude, dtype=float) / corner_m) ** (2.0 * exponent)
    return ratio_inf + (1.0 - ratio_inf) / (1.0 + scaled)


def payne_slope(amplitude: np.ndarray, ratio_inf: float, corner_m: float,
                exponent: float) -> np.ndarray:
    """Return dP / dX (1/m) of :func:`payne_factor`."""
    x = np.asarray(amplitude, dtype=float)
    scaled = (x / corner_m) ** (2.0 * exponent)
    safe = np.where(x > 0.0, x, 1.0)
    slope = -(1.0 - ratio_inf) * 2.0 * exponent * scaled / (safe * (1.0 + scaled) ** 2)
    return np.where(x > 0.0, slope, 0.0)


@dataclass(frozen=True)
class AmplitudeModels:
    """
    The amplitude models of a design's mounts, as arrays over the mounts.

    Attributes
    ----------
    decoupler_gap_m : numpy.ndarray, shape (n,)
        Half-gap of each mount's decoupler (m); 0: none.
    payne : numpy.ndarray, shape (n, 3)
        [ratio_inf, x_c, exponent] of each mount; ratio_inf = 1 where a mount has none.
    static_rate : numpy.ndarray, shape (n,)
        k_a of each mount (N/m), the rate the Payne factor scales.

    """

    decoupler_gap_m: np.ndarray
    payne: np.ndarray
    static_rate: np.ndarray

    @classmethod
    def of_mounts(cls, mounts) -> 'AmplitudeModels':
        """Return the models of a sequence of :class:`mount_analysis.model.Mount`."""
        payne = np.array([m.payne if len(m.payne) else (1.0, 1.0, 1.0) for m in mounts],
                         dtype=float).reshape(-1, 3)
        return cls(np.array([float(m.decoupler_gap_m) for m in mounts]), payne,
                   np.array([float(m.stiffness[0]) for m in mounts]))

    @property
    def mounts_with_models(self) -> np.ndarray:
        """Return the indices of the mounts that change with amplitude."""
        return np.flatnonzero((self.decoupler_gap_m > 0.0) | (self.payne[:, 0] != 1.0))

    @property
    def active(self) -> bool:
        """Return whether any mount changes with amplitude."""
        return bool(self.mounts_with_models.size)

    def subset(self, mounts: np.ndarray) -> 'AmplitudeModels':
        """Return the models of the mounts ``mounts`` (indices)."""
        return AmplitudeModels(self.decoupler_gap_m[mounts], self.payne[mounts],
                               self.static_rate[mounts])

    def track_factor(self, amplitude: np.ndarray) -> np.ndarray:
        """Return N(X / delta) per mount, (..., n); 1 (the linear track) without a decoupler."""
        gap = self.decoupler_gap_m
        ratio = np.asarray(amplitude, dtype=float) / np.where(gap > 0.0, gap, 1.0)
        return np.where(gap > 0.0, dead_zone_describing_function(ratio), 1.0)

    def rate_change(self, amplitude: np.ndarray) -> np.ndarray:
        """Return k_a (P(X) - 1) per mount (N/m), (..., n): the Payne change of the rate."""
        ratio_inf, corner, exponent = self.payne.T
        factor = payne_factor(amplitude, ratio_inf, corner, exponent)
        return self.static_rate * (factor - 1.0)

    def stiffness_change(self, amplitude: np.ndarray, track: np.ndarray) -> np.ndarray:
        """
        Return K*(w, X) - K*(w) per mount, (..., n), complex.

        Parameters
        ----------
        amplitude : numpy.ndarray, shape (..., n)
            Compression amplitudes X (m).
        track : numpy.ndarray, shape (..., n), complex
            Each mount's track branch K_t*(w) (0 without a track).

        """
        return self.rate_change(amplitude) + (self.track_factor(amplitude) - 1.0) * track

    def stiffness_slope(self, amplitude: np.ndarray, track: np.ndarray) -> np.ndarray:
        """Return d(K*(w, X)) / dX per mount (N/m^2), (..., n), complex."""
        gap = self.decoupler_gap_m
        safe_gap = np.where(gap > 0.0, gap, 1.0)
        amplitude = np.asarray(amplitude, dtype=float)
        track_slope = np.where(gap > 0.0, dead_zone_slope(amplitude / safe_gap) / safe_gap, 0.0)
        ratio_inf, corner, exponent = self.payne.T
        rate_slope = self.static_rate * payne_slope(amplitude, ratio_inf, corner, exponent)
        return rate_slope + track_slope * track
