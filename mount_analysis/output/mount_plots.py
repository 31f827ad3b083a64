"""
Figures of frequency-dependent mounts: TRA residuals over the band, dynamic stiffness curves.

Dynamic stiffness at several amplitudes too (:func:`amplitude_stiffness_figure`).

Drawn on :class:`matplotlib.figure.Figure` with the Agg canvas only, like
:mod:`mount_analysis.output.plots` (whose :func:`save_figure` writes them).
"""

from __future__ import annotations

from typing import Sequence

from matplotlib.figure import Figure
import numpy as np

from mount_analysis.output.plots import DPI


def residual_band_figure(frequency_hz: np.ndarray, stiffness_residual: np.ndarray,
                         damping_residual: np.ndarray, tolerance: float,
                         body_modes_hz: Sequence[float], internal_modes_hz: Sequence[float],
                         title: str) -> Figure:
    """
    Return the TRA residuals of Eqs. (30a,b) against frequency, with the modes marked.

    Parameters
    ----------
    frequency_hz : numpy.ndarray, shape (F,)
        Frequencies (Hz).
    stiffness_residual, damping_residual : numpy.ndarray, shape (F,)
        Residuals from K(w) = Re K*(w) and C_eq(w) = Im K*(w) / w.
    tolerance : float
        Largest residual counted as decoupled (drawn as a line; the band where both residuals
        are below it is shaded).
    body_modes_hz, internal_modes_hz : sequence of float
        Natural frequencies of the rigid-body modes (solid grey lines) and of the mounts'
        internal modes (dotted lines).
    title : str
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure

    """
    figure = Figure(figsize=(8.0, 4.5), dpi=DPI)
    axis = figure.add_subplot(1, 1, 1)
    floor = 1e-6
    axis.loglog(frequency_hz, np.maximum(stiffness_residual, floor), color='black',
                label='stiffness, Eq. (30a), K = Re K*')
    axis.loglog(frequency_hz, np.maximum(damping_residual, floor), color='tab:red', ls='--',
                label='damping, Eq. (30b), C = Im K* / w')
    axis.axhline(tolerance, color='tab:green', lw=0.8, label=f'tolerance {tolerance:g}')
    decoupled = (stiffness_residual < tolerance) & (damping_residual < tolerance)
    if np.any(decoupled):
        axis.fill_between(frequency_hz, 0, 1, where=decoupled, color='tab:green', alpha=0.15,
                          transform=axis.get_xaxis_transform(), label='decoupled')
    low, high = frequency_hz[0], frequency_hz[-1]
    for value in body_modes_hz:
        if low <= value <= high:
            axis.axvline(value, color='grey', lw=0.6)
    for value in internal_modes_hz:
        if low <= value <= high:
            axis.axvline(value, color='tab:blue', lw=0.8, ls=':')
    axis.plot([], [], color='grey', lw=0.6, label='rigid-body modes')
    if len(internal_modes_hz):
        axis.plot([], [], color='tab:blue', lw=0.8, ls=':', label='mount internal modes')
    axis.set_xlabel('frequency (Hz)')
    axis.set_ylabel('residual (sine of an angle)')
    axis.set_title(title)
    axis.grid(True, which='both', lw=0.3)
    axis.legend(fontsize='small', loc='best')
    figure.tight_layout()
    return figure


def dynamic_stiffness_figure(frequency_hz: np.ndarray, model: np.ndarray, title: str,
                             data: np.ndarray | None = None,
                             data_frequency_hz: np.ndarray | None = None) -> Figure:
    """
    Return |K*| and the loss angle of a mount against frequency, with measured points.

    Parameters
    ----------
    frequency_hz : numpy.ndarray, shape (F,)
        Frequencies of the model curve (Hz).
    model : numpy.ndarray, shape (F,), complex
        K*(w) of the model (N/m).
    title : str
        Figure title.
    data : numpy.ndarray, shape (D,), complex, optional
        Measured K* (N/m), drawn as markers.
    data_frequency_hz : numpy.ndarray, shape (D,), optional
        Their frequencies (Hz).

    Returns
    -------
    matplotlib.figure.Figure

    """
    figure = Figure(figsize=(8.0, 6.0), dpi=DPI)
    magnitude, angle = figure.subplots(2, 1, sharex=True)
    magnitude.plot(frequency_hz, np.abs(model) / 1e3, color='black', label='model')
    angle.plot(frequency_hz, np.degrees(np.angle(model)), color='black', label='model')
    if data is not None:
        magnitude.plot(data_frequency_hz, np.abs(data) / 1e3, 'o', color='tab:red', ms=3,
                       label='data')
        angle.plot(data_frequency_hz, np.degrees(np.angle(data)), 'o', color='tab:red', ms=3,
                   label='data')
    magnitude.set_ylabel('|K*| (kN/m)')
    angle.set_ylabel('loss angle (deg)')
    angle.set_xlabel('frequency (Hz)')
    magnitude.set_title(title)
    for axis in (magnitude, angle):
        axis.grid(True, lw=0.3)
        axis.legend(fontsize='small')
    figure.tight_layout()
    return figure


def amplitude_stiffness_figure(frequency_hz: np.ndarray,
                               models: Sequence[tuple[float, np.ndarray]],
                               data: Sequence[tuple[np.ndarray, np.ndarray]],
                               title: str) -> Figure:
    """
    Return |K*| and the loss angle against frequency at several amplitudes, data and model.

    Parameters
    ----------
    frequency_hz : numpy.ndarray, shape (F,)
        Frequencies of the model curves (Hz).
    models : sequence of (float, numpy.ndarray of shape (F,), complex)
        Each amplitude X (m) with the model's K*(w, X) (N/m), drawn as lines.
    data : sequence of (numpy.ndarray, numpy.ndarray), as many as ``models``
        The measured frequencies (Hz) and K* (N/m) at each amplitude, drawn as markers in the
        colour of their amplitude's line.
    title : str
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure

    """
    figure = Figure(figsize=(8.0, 6.5), dpi=DPI)
    magnitude, angle = figure.subplots(2, 1, sharex=True)
    for index, ((amplitude, model), (points_hz, points)) in enumerate(zip(models, data)):
        colour = f'C{index % 10}'
        label = f'X = {amplitude * 1e3:.3g} mm'
        magnitude.semilogx(frequency_hz, np.abs(model) / 1e3, color=colour, label=label)
        angle.semilogx(frequency_hz, np.degrees(np.angle(model)), color=colour)
        magnitude.plot(points_hz, np.abs(points) / 1e3, 'o', color=colour, ms=3)
        angle.plot(points_hz, np.degrees(np.angle(points)), 'o', color=colour, ms=3)
    magnitude.plot([], [], 'o', color='grey', ms=3, label='data')
    magnitude.plot([], [], color='grey', label='fit')
    magnitude.set_ylabel('|K*| (kN/m)')
    angle.set_ylabel('loss angle (deg)')
    angle.set_xlabel('frequency (Hz)')
    magnitude.set_title(title)
    for axis in (magnitude, angle):
        axis.grid(True, which='both', lw=0.3)
    magnitude.legend(fontsize='small', ncol=2)
    figure.tight_layout()
    return figure
