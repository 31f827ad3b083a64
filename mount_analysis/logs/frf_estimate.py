"""
The torque-to-response FRF estimated from a recorded log (no ROS).

:func:`estimate_frf` estimates the FRF (H1, with coherence) from the recorded torque and response
and compares it with :func:`mount_analysis.response.frequency_response` of the recorded model.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any, Optional

import numpy as np

from mount_analysis.logs.reader import Log, LogError
from mount_analysis.model import DOF_NAMES
from mount_analysis.response import frequency_response
from mount_analysis.simulation import header_stamp_ns, NANOSECONDS
from mount_analysis.logs.format import decoded_messages, MODEL_RECORD, recorded_models, ReplayError
from mount_analysis.logs.format import ModelRecord, RESET_RECORD, topic_roles


# Coherence above which an FRF estimate counts, and the fraction of a dof's peak magnitude in
# the band below which the pointwise relative error is not counted (antiresonances, zeros).
COHERENCE_THRESHOLD = 0.9
SIGNIFICANT_FRACTION = 0.1
# A dof whose model FRF peak is below this fraction of the largest of its unit group
# (translations, rotations) is numerically zero: no relative error is computed for it.
ZERO_FRACTION = 1e-6
MIN_SEGMENTS = 4
# Fewest response samples an estimate is made from, and the smallest Welch segment.
MIN_SAMPLES = 64
MIN_SEGMENT = 16
# The compared band ends at this fraction of the sample rate: short of the Nyquist frequency
# (0.5), where the zero-order-hold correction and aliasing make the estimate unreliable.
NYQUIST_MARGIN = 0.45


@dataclass(frozen=True)
class FrfEstimate:
    """
    The torque-to-response FRF estimated from a log, and the model's FRF.

    Attributes
    ----------
    frequency_hz : numpy.ndarray, shape (F,)
        The estimate's frequencies inside the band.
    estimate : numpy.ndarray, shape (F, 6), complex
        H1 = S_uy / S_uu per dof (m or rad per N m), corrected for the zero-order hold.
    coherence : numpy.ndarray, shape (F, 6)
        Ordinary coherence of torque and each dof.
    model : numpy.ndarray, shape (F, 6), complex
        The recorded model's FRF Q(w) = (K - w^2 M + j w C)^-1 T.
    sample_rate_hz : float
        1 / median sample interval.
    segment : int
        Samples per Welch segment.
    samples : int
        Samples used.
    band_hz : tuple of float
        The band compared.
    problems : list of str
        Warnings (irregular sampling, input not along the torque axis, model changes).

    """

    frequency_hz: np.ndarray
    estimate: np.ndarray
    coherence: np.ndarray
    model: np.ndarray
    sample_rate_hz: float
    segment: int
    samples: int
    band_hz: tuple[float, float]
    problems: list[str]

    def errors(self) -> dict[str, Any]:
        """
        Return the error figures of the estimate against the model, per dof and overall.

        Per dof: ``max_relative_error``, the largest |H_est - H| / |H| over the frequencies
        where the coherence exceeds :data:`COHERENCE_THRESHOLD` and |H| is at least
        :data:`SIGNIFICANT_FRACTION` of the dof's peak in the band;
        ``max_error_of_peak``, the largest |H_est - H| there over the dof's peak |H|;
        ``min_coherence`` over the band; ``counted`` frequencies.  Dofs whose model FRF is
        numerically zero (below :data:`ZERO_FRACTION` of the largest of the translations or
        of the rotations) are reported as ``zero``.

        Returns
        -------
        dict
            ``dofs`` (name to figures), ``max_relative_error`` and ``max_error_of_peak``
            (largest over the non-zero dofs), ``min_coherence`` (smallest over them).

        """
        magnitude = np.abs(self.model)
        peaks = magnitude.max(axis=0)
        group_peak = [peaks[:3].max(), peaks[3:].max()]
        dofs, relative, of_peak, coherence = {}, [], [], []
        for j, name in enumerate(DOF_NAMES):
            if peaks[j] <= ZERO_FRACTION * group_peak[j // 3]:
                dofs[name] = {'zero': True}
                continue
            good = self.coherence[:, j] > COHERENCE_THRESHOLD
            counted = good & (magnitude[:, j] >= SIGNIFICANT_FRACTION * peaks[j])
            error = np.abs(self.estimate[:, j] - self.model[:, j])
            figures = {
                'zero': False,
                'counted': int(counted.sum()),
                'max_relative_error': float((error[counted] / magnitude[counted, j]).max())
                if counted.any() else math.nan,
                'max_error_of_peak': float(error[good].max() / peaks[j])
                if good.any() else math.nan,
                'min_coherence': float(self.coherence[:, j].min()),
            }
            dofs[name] = figures
            relative.append(figures['max_relative_error'])
            of_peak.append(figures['max_error_of_peak'])
            coherence.append(figures['min_coherence'])
        return {'dofs': dofs,
                'max_relative_error': max(relative, default=math.nan),
                'max_error_of_peak': max(of_peak, default=math.nan),
                'min_coherence': min(coherence, default=math.nan)}

    def document(self) -> dict[str, Any]:
        """Return the estimate's settings and error figures (JSON-ready)."""
        return {'band_hz': list(self.band_hz), 'sample_rate_hz': self.sample_rate_hz,
                'segment': self.segment, 'samples': self.samples,
                'frequencies': int(self.frequency_hz.size),
                'coherence_threshold': COHERENCE_THRESHOLD,
                'significant_fraction': SIGNIFICANT_FRACTION,
                **self.errors(), 'problems': list(self.problems)}


def _uniform(stamps: np.ndarray, values: np.ndarray,
             problems: list[str]) -> tuple[np.ndarray, float]:
    """Return the samples on a uniform grid (linear interpolation if the stamps jitter)."""
    intervals = np.diff(stamps)
    step = float(np.median(intervals))
    if step <= 0:
        raise ReplayError('the response stamps do not increase')
    if np.abs(intervals - step).max() <= 1e-6 * step:
        return values, step
    problems.append(f'the samples are not evenly spaced (intervals {intervals.min() * 1e3:.4g}'
                    f' to {intervals.max() * 1e3:.4g} ms): interpolated onto a uniform grid')
    grid = np.arange(stamps[0], stamps[-1], step)
    return np.column_stack([np.interp(grid, stamps, column) for column in values.T]), step


def _default_segment(samples: int) -> int:
    """Return the largest power of two giving at least MIN_SEGMENTS (50 % overlap) segments."""
    return 1 << max(int(math.floor(math.log2(max(samples, 2) * 2 / (MIN_SEGMENTS + 1)))), 1)


Samples = list[tuple[int, int, Any]]  # (log time, publish time, decoded message)


def _recorded_samples(log: Log) -> tuple[list[ModelRecord], Samples, list[str]]:
    """Return the model records, the responses before any change or reset, and problems."""
    records, problems = recorded_models(log)
    if not records:
        raise ReplayError(f'needs the recorded model, but the log has no usable '
                          f'{MODEL_RECORD} metadata')
    roles = topic_roles(log)
    try:
        response = decoded_messages(log, roles.response)
    except LogError as error:
        raise ReplayError(f'cannot decode the responses: {error}') from None
    end = min([r.time_ns for r in records[1:]]
              + [int(d.get('time_ns', 0)) for d in log.metadata_records(RESET_RECORD)],
              default=None)
    if end is not None:
        problems.append('the model changed or the simulation was reset during the log: only '
                        'the samples before that are used')
        response = [item for item in response if item[0] < end]
    if len(response) < MIN_SAMPLES:
        raise ReplayError(f'needs at least {MIN_SAMPLES} response samples, the log has '
                          f'{len(response)} on {roles.response or "no response topic"}')
    return records, response, problems


def _torque_and_position(response: Samples, torque_vector: np.ndarray,
                         problems: list[str]) -> tuple[np.ndarray, float]:
    """Return [torque, q] sampled uniformly (samples, 7) and the sample interval (s)."""
    stamps_ns = np.array([header_stamp_ns(m) for _, _, m in response], dtype=np.int64)
    stamps = (stamps_ns - stamps_ns[0]).astype(float) / NANOSECONDS
    effort = np.array([list(m.effort) for _, _, m in response])
    position = np.array([list(m.position) for _, _, m in response])
    u = effort @ torque_vector / float(torque_vector @ torque_vector)
    residual = effort - np.outer(u, torque_vector)
    if np.linalg.norm(residual) > 1e-6 * max(np.linalg.norm(effort), np.finfo(float).tiny):
        problems.append('the recorded input has components other than the torque about the '
                        'torque axis: the single-input estimate is biased by them')
    return _uniform(stamps, np.column_stack([u, position]), problems)


def estimate_frf(log: Log, band_hz: Optional[tuple[float, float]] = None,
                 segment: Optional[int] = None) -> FrfEstimate:
    """
    Estimate the torque-to-response FRF from the recorded ``~/response`` (H1, Welch).

    The input is the recorded effort (the generalised force held from each stamp) projected
    on the model's torque vector T, the output each dof of the position.  With
    ``scipy.signal.csd``/``welch`` (Hann window, 50 % overlap) H1 = S_uy / S_uu and the
    coherence |S_uy|^2 / (S_uu S_yy).  The node holds each input sample until the next (zero
    order hold) and samples the output at the stamps, so the sampled system is
    H(w) exp(-j w dt / 2) sinc(w dt / 2) up to aliasing; the estimate is divided by that
    factor before it is compared with the continuous model FRF.  Only the span before the
    first parameter change or reset is used.

    Parameters
    ----------
    log : Log
        A log read with the response topic kept.
    band_hz : tuple of float, optional
        The band compared; default the recorded model's ``analysis.band_hz``, clipped to
        :data:`NYQUIST_MARGIN` of the sample rate.
    segment : int, optional
        Samples per Welch segment; default the largest power of two that gives at least
        :data:`MIN_SEGMENTS` segments.

    Returns
    -------
    FrfEstimate

    Raises
    ------
    ReplayError
        Without model metadata, a response topic or enough samples.

    """
    from scipy import signal

    records, response, problems = _recorded_samples(log)
    matrices = records[0].config.system.design().matrices()
    values, step = _torque_and_position(response, matrices.T[0], problems)
    rate = 1.0 / step
    count = values.shape[0]
    size = _default_segment(count) if segment is None else int(segment)
    if not MIN_SEGMENT <= size <= count:
        raise ReplayError(f'the Welch segment must have {MIN_SEGMENT} to {count} samples, '
                          f'got {size}')
    low, high = records[0].config.settings.band_hz if band_hz is None else band_hz
    high = min(high, NYQUIST_MARGIN * rate)
    if not low < high:
        raise ReplayError(f'the band {low:g}-{high:g} Hz is empty at {rate:g} Hz sampling')
    frequency, s_uu = signal.welch(values[:, 0], rate, nperseg=size)
    _, s_yy = signal.welch(values[:, 1:], rate, nperseg=size, axis=0)
    _, s_uy = signal.csd(values[:, :1], values[:, 1:], rate, nperseg=size, axis=0)
    inside = (frequency >= low) & (frequency <= high)
    if inside.sum() < 2:
        raise ReplayError(f'the band {low:g}-{high:g} Hz holds fewer than two frequencies of '
                          f'the estimate (resolution {rate / size:.3g} Hz)')
    frequency, s_uu, s_yy, s_uy = (frequency[inside], s_uu[inside], s_yy[inside],
                                   s_uy[inside])
    omega = 2.0 * np.pi * frequency
    half = omega * step / 2.0
    hold = np.exp(-1j * half) * np.sinc(half / np.pi)
    tiny = np.finfo(float).tiny
    estimate = s_uy / np.maximum(s_uu, tiny)[:, None] / hold[:, None]
    coherence = np.abs(s_uy) ** 2 / np.maximum(s_uu[:, None] * s_yy, tiny)
    model = frequency_response(matrices.M, matrices.K, matrices.C, matrices.T, omega)[0]
    return FrfEstimate(frequency, estimate, np.clip(coherence, 0.0, 1.0), model, rate, size,
                       count, (float(low), float(high)), problems)
