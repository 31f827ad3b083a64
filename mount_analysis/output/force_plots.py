"""
Figures of run-ups and forces: the Campbell diagram, forces per mount, a log's spectrogram.

Drawn on :class:`matplotlib.figure.Figure` with the Agg canvas only, like
:mod:`mount_analysis.output.plots` (whose :func:`save_figure` writes them). Forces are drawn
in dB re 1 N: 20 log10(|F| / 1 N).
"""

from __future__ import annotations

from typing import Any, Sequence, TYPE_CHECKING

from matplotlib.figure import Figure
import numpy as np

from mount_analysis.output.plots import DPI, MORE_COLOURS

if TYPE_CHECKING:
    from mount_analysis.logs.spectrogram import Spectrogram

LINE_STYLES = ('-', '--', ':', '-.')
LOCAL_AXES = ('p', 'q', 'r')
# Forces below 1 uN are drawn at this level (dB re 1 N) instead of -inf.
DB_FLOOR = -120.0


def decibels(force: np.ndarray) -> np.ndarray:
    """Return 20 log10(|F| / 1 N), floored at :data:`DB_FLOOR`."""
    magnitude = np.abs(np.asarray(force, dtype=float))
    return np.maximum(20.0 * np.log10(np.maximum(magnitude, 1e-300)), DB_FLOOR)


def _colour(index: int) -> str:
    return MORE_COLOURS[index % len(MORE_COLOURS)]


def _campbell(axis, document: dict[str, Any]) -> None:
    rpm = np.asarray(document['rpm'])
    campbell = document['campbell']
    frequencies = campbell['damped_frequencies_hz']
    for mode, frequency in enumerate(frequencies, start=1):
        axis.axhline(frequency, color='0.6', lw=0.8)
        axis.annotate(f'mode {mode}', (rpm[-1], frequency), fontsize=7, color='0.4',
                      ha='right', va='bottom')
    for index, (key, line) in enumerate(document['order_frequencies_hz'].items()):
        axis.plot(rpm, line, color=_colour(index), lw=1.2, label=f'order {key}')
    for crossing in campbell['crossings']:
        index = document['orders'].index(crossing['order'])
        axis.plot(crossing['rpm'], frequencies[crossing['mode'] - 1], 'o', ms=5,
                  mfc='none', color=_colour(index))
    axis.set_ylim(0.0, 1.15 * max(max(frequencies), 1e-9))
    axis.set_ylabel('frequency (Hz)')
    axis.set_title('Campbell diagram: damped natural frequencies and order lines '
                   '(o: crossings)', fontsize=9)
    axis.legend(fontsize=7, loc='upper left')


def _response(axis, document: dict[str, Any]) -> None:
    rpm = np.asarray(document['rpm'])
    for index, (key, values) in enumerate(document['response'].items()):
        response = np.asarray(values)
        axis.semilogy(rpm, 1e3 * np.linalg.norm(response[:, :3], axis=1), color=_colour(index),
                      label=f'order {key}: |u| (mm)')
        axis.semilogy(rpm, 1e3 * np.linalg.norm(response[:, 3:], axis=1), color=_colour(index),
                      ls='--', label=f'order {key}: |theta| (mrad)')
    axis.set_ylabel('CG response')
    axis.legend(fontsize=7, ncol=2)


def _forces(axis, document: dict[str, Any]) -> None:
    rpm = np.asarray(document['rpm'])
    for o, (key, mounts) in enumerate(document['mount_forces_local'].items()):
        for m, (name, values) in enumerate(mounts.items()):
            total = np.linalg.norm(np.asarray(values), axis=1)
            axis.plot(rpm, decibels(total), color=_colour(m),
                      ls=LINE_STYLES[o % len(LINE_STYLES)], label=f'{name}, order {key}')
    axis.set_ylabel('|F| of each mount (dB re 1 N)')
    axis.set_xlabel('engine speed (rpm)')
    axis.legend(fontsize=7, ncol=2)


def runup_figure(document: dict[str, Any], title: str) -> Figure:
    """
    Return the figure of a ``mount_analysis/runup/1`` document.

    Three panels against rpm: the Campbell diagram with the crossings marked, the CG's
    translation and rotation amplitude per order, and each mount's force amplitude (all
    three local axes together, |F|) per order in dB re 1 N.
    """
    figure = Figure(figsize=(9.0, 10.0), dpi=DPI)
    axes = figure.subplots(3, 1, sharex=True)
    _campbell(axes[0], document)
    _response(axes[1], document)
    _forces(axes[2], document)
    for axis in axes:
        axis.grid(True, which='both', lw=0.3)
    figure.suptitle(title)
    figure.tight_layout()
    return figure


def local_force_figure(x: Sequence[float], forces: dict[str, Any], title: str,
                       xlabel: str, log_x: bool = False,
                       labels: Sequence[str] = LOCAL_AXES) -> Figure:
    """
    Return one panel per mount of its force along p, q, r in dB re 1 N.

    Parameters
    ----------
    x : array_like, shape (P,)
        Frequency (Hz) or time (s) of each point.
    forces : dict of str to array_like, shape (P, 3)
        Per mount, the force magnitude along its p, q, r axes (N).
    title : str
        Figure title.
    xlabel : str
        Label of the x axis.
    log_x : bool
        Logarithmic x axis (a frequency response).
    labels : sequence of str
        Legend of the three components.

    """
    x = np.asarray(x, dtype=float)
    names = list(forces)
    figure = Figure(figsize=(9.0, 2.2 * len(names) + 1.0), dpi=DPI)
    axes = np.atleast_1d(figure.subplots(len(names), 1, sharex=True))
    for axis, name in zip(axes, names):
        values = np.asarray(forces[name])
        for component, label in enumerate(labels):
            axis.plot(x, decibels(values[:, component]), color=_colour(component),
                      label=f'F_{label}')
        if log_x:
            axis.set_xscale('log')
        axis.set_ylabel(f'{name} (dB re 1 N)')
        axis.grid(True, which='both', lw=0.3)
        axis.legend(fontsize=7, loc='upper right')
    axes[-1].set_xlabel(xlabel)
    figure.suptitle(title)
    figure.tight_layout()
    return figure


def spectrogram_figure(spectrogram: 'Spectrogram', title: str) -> Figure:
    """
    Return the time-frequency maps of a recorded run, in dB, one panel per signal.

    Panels: the CG's translation (dB re 1 m^2/Hz), its rotation (dB re 1 rad^2/Hz) and each
    mount's force (dB re 1 N^2/Hz); dashed lines mark the recorded model's damped natural
    frequencies.
    """
    panels = [('translation (dB re 1 m^2/Hz)', spectrogram.translation),
              ('rotation (dB re 1 rad^2/Hz)', spectrogram.rotation)]
    panels += [(f'{name} force (dB re 1 N^2/Hz)', power)
               for name, power in spectrogram.mount_forces.items()]
    figure = Figure(figsize=(9.0, 2.0 * len(panels) + 1.0), dpi=DPI)
    axes = np.atleast_1d(figure.subplots(len(panels), 1, sharex=True))
    for axis, (label, power) in zip(axes, panels):
        level = 10.0 * np.log10(np.maximum(power, np.finfo(float).tiny))
        top = float(level.max())
        mesh = axis.pcolormesh(spectrogram.time_s, spectrogram.frequency_hz, level,
                               shading='nearest', vmin=top - 80.0, vmax=top, cmap='viridis')
        for frequency in spectrogram.damped_frequency_hz:
            axis.axhline(frequency, color='white', ls='--', lw=0.7)
        axis.set_ylabel('Hz')
        axis.set_title(label, fontsize=9)
        figure.colorbar(mesh, ax=axis, pad=0.01)
    axes[-1].set_xlabel('time from the first sample (s)')
    figure.suptitle(title)
    figure.tight_layout()
    return figure
