"""
The time-frequency map of a recorded run: spectrograms of the response and the mount forces.

:func:`log_spectrogram` takes the recorded ``~/response`` (q) and every
``~/mounts/<name>/force``, puts them on a uniform time grid, and returns short-time power
spectral densities (``scipy.signal.spectrogram``, Hann windows, half overlap): the translation
(|x|^2 + |y|^2 + |z|^2, m^2/Hz), the rotation (rad^2/Hz) and each mount's force (the sum over
its three components, N^2/Hz: the same in any frame). A recorded sweep or run-up shows as a
ridge; the recorded model's damped natural frequencies are where it rings. No ROS.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any, Optional

import numpy as np
from scipy.signal import spectrogram

from mount_analysis.logs.format import decoded_messages, recorded_models, ReplayError
from mount_analysis.logs.format import topic_roles, wrench_values
from mount_analysis.logs.reader import Log, LogError
from mount_analysis.simulation import header_stamp_ns, NANOSECONDS

MIN_SAMPLES = 64
# Segments of about this many samples unless the log is short: 8 or more segments.
DEFAULT_SEGMENT = 256
MIN_SEGMENTS = 8


@dataclass(frozen=True)
class Spectrogram:
    """
    Short-time power spectral densities of a recorded run.

    Attributes
    ----------
    time_s : numpy.ndarray, shape (T,)
        Centre of each segment from the first sample (s).
    frequency_hz : numpy.ndarray, shape (F,)
    translation, rotation : numpy.ndarray, shape (F, T)
        PSD of the CG's translation (m^2/Hz) and rotation (rad^2/Hz).
    mount_forces : dict of str to numpy.ndarray, shape (F, T)
        PSD of each mount's force (N^2/Hz), for the mounts whose topics are in the log.
    damped_frequency_hz : tuple of float
        The recorded model's damped natural frequencies (empty without a model record).
    sample_rate_hz : float
    segment : int
        Samples per segment.

    """

    time_s: np.ndarray
    frequency_hz: np.ndarray
    translation: np.ndarray
    rotation: np.ndarray
    mount_forces: dict[str, np.ndarray]
    damped_frequency_hz: tuple[float, ...]
    sample_rate_hz: float
    segment: int


def _uniform(stamps_s: np.ndarray, values: np.ndarray, step: float) -> np.ndarray:
    """Return ``values`` (S, k) linearly interpolated onto a grid of ``step`` from the start."""
    grid = stamps_s[0] + step * np.arange(int(math.floor((stamps_s[-1] - stamps_s[0]) / step))
                                          + 1)
    return np.column_stack([np.interp(grid, stamps_s, column) for column in values.T])


def _samples(messages: list[tuple[int, int, Any]], values) -> tuple[np.ndarray, np.ndarray]:
    stamps = np.array([header_stamp_ns(m) for _, _, m in messages], dtype=np.int64)
    return stamps, np.array([values(m) for _, _, m in messages], dtype=float)


def _psd(values: np.ndarray, rate: float, segment: int) -> tuple[np.ndarray, ...]:
    """Return (frequencies, times, PSD summed over the columns of ``values``)."""
    frequency, time, power = spectrogram(values.T, fs=rate, window='hann', nperseg=segment,
                                         noverlap=segment // 2, detrend='constant',
                                         scaling='density', axis=-1)
    return frequency, time, power.sum(axis=0)


def log_spectrogram(log: Log, segment: Optional[int] = None) -> Spectrogram:
    """
    Return the spectrograms of a log's response and mount forces.

    Parameters
    ----------
    log : Log
        Read with its messages (``read_log`` with ``topics=None``).
    segment : int, optional
        Samples per segment (default: 256, fewer for a short log so that there are at least
        eight).

    Returns
    -------
    Spectrogram

    Raises
    ------
    ReplayError
        Without a response topic or with too few samples for a spectrogram.

    """
    roles = topic_roles(log)
    try:
        response = decoded_messages(log, roles.response)
    except LogError as error:
        raise ReplayError(f'cannot decode the responses: {error}') from None
    if len(response) < MIN_SAMPLES:
        raise ReplayError(f'needs at least {MIN_SAMPLES} response samples, the log has '
                          f'{len(response)} on {roles.response or "no response topic"}')
    stamps, position = _samples(response, lambda m: list(m.position)[:6])
    start = stamps[0]
    seconds = (stamps - start).astype(float) / NANOSECONDS
    step = float(np.median(np.diff(seconds)))
    if not step > 0.0:
        raise ReplayError('the response stamps do not increase')
    rate = 1.0 / step
    uniform = _uniform(seconds, position, step)
    if segment is None:
        segment = min(DEFAULT_SEGMENT, max(MIN_SAMPLES // 4, uniform.shape[0] // MIN_SEGMENTS))
    if not 4 <= segment <= uniform.shape[0]:
        raise ReplayError(f'--segment {segment}: must be from 4 to the {uniform.shape[0]} '
                          'samples of the log')
    frequency, time, translation = _psd(uniform[:, :3], rate, segment)
    rotation = _psd(uniform[:, 3:], rate, segment)[2]
    records, _ = recorded_models(log)
    names = records[0].config.system.mount_names if records else []
    forces = {}
    for name in names:
        messages = decoded_messages(log, roles.mount_topic(name))
        if len(messages) >= MIN_SAMPLES:
            force_stamps, values = _samples(messages, lambda m: wrench_values(m)[:3])
            force_seconds = (force_stamps - start).astype(float) / NANOSECONDS
            forces[name] = _psd(_uniform(force_seconds, values, step), rate, segment)[2]
    modes = records[0].documents.get('modes', {}) if records else {}
    damped = tuple(float(mode['damped_frequency_hz']) for mode in modes.get('damped', []))
    return Spectrogram(time, frequency, translation, rotation, forces, damped, rate, segment)
