"""
Figures of the analyses: FRF (the paper's Figs. 2-3, 7-8), impulse response (Figs. 4-5), KED.

Matplotlib is used through :class:`matplotlib.figure.Figure` and its Agg canvas only (no pyplot,
no display, no global state), so the figures can be drawn from any process or thread.
"""

from __future__ import annotations

from dataclasses import dataclass
import os
from typing import Any, Sequence, TYPE_CHECKING

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
import numpy as np

from mount_analysis.model import DOF_NAMES
from mount_analysis.output.tables import fixed

if TYPE_CHECKING:
    from mount_analysis.logs.frf_estimate import FrfEstimate
    from mount_analysis.studies.results import DesignResults

# Per dof: panel label and (scale from SI, unit) of the FRF and of the time response.
DOF_LABELS = ('x', 'y', 'z', r'$\theta_x$', r'$\theta_y$', r'$\theta_z$')
FRF_UNITS = (1e3, 'mm/(N m)'), (1.0, 'rad/(N m)')
TIME_UNITS = (1e3, 'mm'), (1e3, 'mrad')
# Two series: the first (e.g. the original design) dashed, the second solid, as in the paper;
# more series (a sweep) take the next colours of the cycle, all solid.
STYLES = (('tab:red', '--'), ('black', '-'))
MORE_COLOURS = ('tab:blue', 'tab:green', 'tab:orange', 'tab:purple', 'tab:brown', 'tab:pink',
                'tab:olive', 'tab:cyan')
SINGLE_STYLE = ('black', '-')
# One magnitude floor per figure, as a fraction of the largest response drawn in it (all six
# panels, all designs, in SI units: m and rad, which are commensurate for a powertrain whose
# lengths are 0.1-1 m). A curve that stays below it is numerical dust (round-off coupling, the
# residue of a rounded focal height): it is drawn as nothing and noted as ~0; log axes start at
# the floor.
DEFAULT_FLOOR = 1e-4
DPI = 110
HISTOGRAM_BINS = 40


@dataclass(frozen=True)
class FrfSeries:
    """
    One design's frequency response to a unit torque.

    Attributes
    ----------
    label : str
        Legend text.
    frequency_hz : numpy.ndarray, shape (F,)
    response : numpy.ndarray, shape (F, 6), complex
        Q (m, rad per N m).
    natural_frequency_hz : numpy.ndarray, shape (6,)
        Undamped natural frequencies, drawn as thin vertical lines.

    """

    label: str
    frequency_hz: np.ndarray
    response: np.ndarray
    natural_frequency_hz: np.ndarray

    @classmethod
    def from_documents(cls, label: str, frf: dict[str, Any],
                       modes: dict[str, Any]) -> 'FrfSeries':
        """Build from ``mount_analysis/frf/1`` and ``mount_analysis/modes/1`` documents."""
        return cls(label, np.asarray(frf['frequency_hz'], dtype=float),
                   np.asarray(frf['real'], dtype=float) + 1j * np.asarray(frf['imag']),
                   np.array([mode['frequency_hz'] for mode in modes['undamped']]))


@dataclass(frozen=True)
class TimeSeries:
    """
    One design's time response.

    Attributes
    ----------
    label : str
    t : numpy.ndarray, shape (S,)
        Time (s).
    q : numpy.ndarray, shape (S, 6)
        Displacements (m, rad).

    """

    label: str
    t: np.ndarray
    q: np.ndarray

    @classmethod
    def from_document(cls, label: str, impulse: dict[str, Any]) -> 'TimeSeries':
        """Build from a ``mount_analysis/impulse/1`` document."""
        return cls(label, np.asarray(impulse['t'], dtype=float),
                   np.asarray(impulse['q'], dtype=float))


def _styles(count: int) -> Sequence[tuple[str, str]]:
    if count == 1:
        return (SINGLE_STYLE,)
    if count > len(STYLES) + len(MORE_COLOURS):
        raise ValueError(f'at most {len(STYLES) + len(MORE_COLOURS)} series per figure, '
                         f'got {count}')
    return STYLES + tuple((colour, '-') for colour in MORE_COLOURS)


def figure_floor(arrays: Sequence[np.ndarray], floor: float) -> float:
    """
    Return the magnitude below which a curve of a figure is numerical dust.

    Parameters
    ----------
    arrays : sequence of numpy.ndarray, shape (samples, 6)
        Every design's response in SI units (m, rad), real or complex.
    floor : float
        Fraction of the largest magnitude in the figure, 0 <= floor < 1.

    Returns
    -------
    float
        ``floor`` times the largest magnitude of all six dofs of all designs.

    Raises
    ------
    ValueError
        When ``floor`` is outside [0, 1).

    """
    if not 0.0 <= floor < 1.0:
        raise ValueError(f'the plot floor must be in [0, 1), got {floor:g}')
    return floor * max(float(np.abs(array).max()) for array in arrays)


def visible(arrays: Sequence[np.ndarray], floor: float) -> np.ndarray:
    """
    Return which (design, dof) curves a figure draws: those that rise above its floor.

    Parameters
    ----------
    arrays : sequence of numpy.ndarray, shape (samples, 6)
        Every design's response in SI units.
    floor : float
        Fraction of the largest magnitude in the figure (see :func:`figure_floor`).

    Returns
    -------
    numpy.ndarray of bool, shape (designs, 6)

    """
    threshold = figure_floor(arrays, floor)
    return np.array([np.abs(array).max(axis=0) > threshold for array in arrays])


def _group(dof: int) -> int:
    return 0 if dof < 3 else 1


def _panels(title: str) -> tuple[Figure, np.ndarray]:
    figure = Figure(figsize=(13.0, 7.5), layout='constrained')
    FigureCanvasAgg(figure)
    axes = figure.subplots(2, 3)
    figure.suptitle(title)
    return figure, axes.ravel()


def _note_zero(axis, labels: Sequence[str], count: int) -> None:
    if len(labels) == count:  # nothing but round-off in this panel: no scale to read
        axis.set_yticks([])
        axis.minorticks_off()
    if labels:
        axis.text(0.5, 0.8, '\n'.join(f'{label}: ~0' for label in labels),
                  transform=axis.transAxes, ha='center', va='center', fontsize=9,
                  color='0.35')


def _legend(figure: Figure, axes: np.ndarray, series: Sequence[Any]) -> None:
    if len(series) > 1:
        styles = _styles(len(series))
        handles = [Line2D([], [], color=color, linestyle=style, linewidth=1.4)
                   for (color, style), _ in zip(styles, series)]
        figure.legend(handles, [s.label for s in series], loc='outside lower center',
                      ncols=min(len(series), 5))


def _plot_scale() -> np.ndarray:
    return np.array([FRF_UNITS[_group(j)][0] for j in range(6)])


def _log_bottom(threshold: float, curves: Sequence[np.ndarray]) -> float:
    """Return the bottom of a log axis: the floor, or without one the smallest positive value."""
    if threshold > 0.0:
        return threshold
    positive = [float(c[c > 0.0].min()) for c in curves if np.any(c > 0.0)]
    return min(positive, default=1.0)


def frf_figure(series: Sequence[FrfSeries], title: str = 'Response to a unit torque',
               floor: float = DEFAULT_FLOOR) -> Figure:
    """
    Draw the six FRF panels (log magnitude vs frequency) of one or more designs.

    Parameters
    ----------
    series : sequence of FrfSeries
        One design, two (the first drawn dashed, the second solid) or up to ten.
    title : str
        Figure title.
    floor : float
        Magnitude floor as a fraction of the largest response of the figure: curves below it
        are not drawn, and the log axes start there (see :func:`figure_floor`).

    Returns
    -------
    matplotlib.figure.Figure

    """
    styles = _styles(len(series))
    magnitudes = [np.abs(s.response) for s in series]
    shown = visible(magnitudes, floor)
    threshold = figure_floor(magnitudes, floor)
    scale = _plot_scale()
    figure, axes = _panels(title)
    for j, axis in enumerate(axes):
        zero = []
        for s, m, drawn, (color, style) in zip(series, magnitudes, shown[:, j], styles):
            for f_n in s.natural_frequency_hz:
                axis.axvline(f_n, color=color, linestyle=':', linewidth=0.7, alpha=0.6)
            if not drawn:
                zero.append(s.label)
                continue
            axis.plot(s.frequency_hz, m[:, j] * scale[j], color=color, linestyle=style,
                      linewidth=1.4, label=s.label)
        top = max(float(m[:, j].max()) for m in magnitudes) * scale[j]
        bottom = _log_bottom(threshold * scale[j], [m[:, j] * scale[j] for m in magnitudes])
        top = max(top, 10.0 * bottom)
        axis.set_yscale('log')
        axis.set_ylim(bottom, 2.0 * top)
        axis.set_xlim(series[0].frequency_hz[0], series[0].frequency_hz[-1])
        axis.set_title(f'({"abcdef"[j]}) {DOF_LABELS[j]}')
        axis.set_xlabel('frequency (Hz)')
        axis.set_ylabel(f'|{DOF_LABELS[j]}| ({FRF_UNITS[_group(j)][1]})')
        axis.grid(True, which='major', alpha=0.3)
        _note_zero(axis, zero, len(series))
    _legend(figure, axes, series)
    return figure


def time_figure(series: Sequence[TimeSeries],
                title: str = 'Response to a 1 N m s torque impulse',
                floor: float = DEFAULT_FLOOR) -> Figure:
    """
    Draw the six time-response panels of one or more designs.

    Parameters
    ----------
    series : sequence of TimeSeries
        One design, two (the first drawn dashed, the second solid) or up to ten.
    title : str
        Figure title.
    floor : float
        Magnitude floor as a fraction of the largest response of the figure: curves below it
        are not drawn (see :func:`figure_floor`).

    Returns
    -------
    matplotlib.figure.Figure

    """
    styles = _styles(len(series))
    values = [s.q for s in series]
    shown = visible(values, floor)
    threshold = figure_floor(values, floor)
    scale = np.array([TIME_UNITS[_group(j)][0] for j in range(6)])
    figure, axes = _panels(title)
    for j, axis in enumerate(axes):
        zero = []
        for s, v, drawn, (color, style) in zip(series, values, shown[:, j], styles):
            if not drawn:
                zero.append(s.label)
                continue
            axis.plot(1e3 * s.t, v[:, j] * scale[j], color=color, linestyle=style,
                      linewidth=1.2, label=s.label)
        half = max([float(np.abs(v[:, j]).max()) for v, d in zip(values, shown[:, j]) if d]
                   + [10.0 * threshold]) * scale[j] * 1.1
        half = half if half > 0.0 else 1.0
        axis.set_ylim(-half, half)
        axis.set_xlim(1e3 * series[0].t[0], 1e3 * series[0].t[-1])
        axis.set_title(f'({"abcdef"[j]}) {DOF_LABELS[j]}')
        axis.set_xlabel('time (ms)')
        axis.set_ylabel(f'{DOF_LABELS[j]} ({TIME_UNITS[_group(j)][1]})')
        axis.grid(True, alpha=0.3)
        _note_zero(axis, zero, len(series))
    _legend(figure, axes, series)
    return figure


def ked_figure(ked_percent: np.ndarray, frequency_hz: Sequence[float],
               title: str = 'Kinetic-energy distribution (%)') -> Figure:
    """
    Draw the KED as a heat map: one column per mode, one row per dof, values annotated.

    Parameters
    ----------
    ked_percent : numpy.ndarray, shape (6, 6)
        KED (%) per dof (rows) and mode (columns).
    frequency_hz : sequence of float
        Undamped natural frequency of each mode (column labels).
    title : str
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure

    """
    ked = np.asarray(ked_percent, dtype=float)
    figure = Figure(figsize=(8.0, 5.5), layout='constrained')
    FigureCanvasAgg(figure)
    axis = figure.subplots()
    image = axis.imshow(ked, cmap='Blues', vmin=0.0, vmax=100.0, aspect='auto')
    for j in range(ked.shape[0]):
        for r in range(ked.shape[1]):
            axis.text(r, j, fixed(ked[j, r], 1), ha='center', va='center', fontsize=9,
                      color='white' if ked[j, r] > 55.0 else 'black')
    axis.set_xticks(range(ked.shape[1]),
                    [f'{r + 1}\n{f:.1f} Hz' for r, f in enumerate(frequency_hz)])
    axis.set_yticks(range(ked.shape[0]), DOF_LABELS)
    axis.set_xlabel('mode')
    axis.set_title(title)
    figure.colorbar(image, ax=axis, label='KED (%)')
    return figure


def save_figure(figure: Figure, path: str | os.PathLike) -> None:
    """
    Write a figure as PNG.

    Raises
    ------
    OSError
        When the file cannot be written.

    """
    figure.savefig(path, format='png', dpi=DPI)


def frf_comparison_figure(estimate: FrfEstimate, title: str,
                          floor: float = DEFAULT_FLOOR) -> Any:
    """
    Draw six panels: |H| estimated and modelled per dof, with the coherence on a right axis.

    Parameters
    ----------
    estimate : FrfEstimate
        From :func:`mount_analysis.logs.frf_estimate.estimate_frf`.
    title : str
        Figure title.
    floor : float
        Magnitude floor as a fraction of the largest model or estimated magnitude of the
        figure: curves below it are not drawn (see :func:`figure_floor`).

    Returns
    -------
    matplotlib.figure.Figure

    """
    figure = Figure(figsize=(13.0, 7.5), layout='constrained')
    FigureCanvasAgg(figure)
    axes = figure.subplots(2, 3).ravel()
    figure.suptitle(title)
    errors = estimate.errors()['dofs']
    frequency = estimate.frequency_hz
    curves = [np.abs(estimate.model), np.abs(estimate.estimate)]
    shown = visible(curves, floor)
    threshold = figure_floor(curves, floor)
    handles = []
    for j, axis in enumerate(axes):
        scale, unit = FRF_UNITS[j // 3]
        model, measured = curves[0][:, j] * scale, curves[1][:, j] * scale
        if shown[0, j]:
            axis.plot(frequency, model, color='black', linewidth=1.4, label='model')
        if shown[1, j]:
            axis.plot(frequency, measured, color='tab:red', linestyle='--', linewidth=1.2,
                      label='H1 from the log')
        name = DOF_NAMES[j]
        if errors[name]['zero'] or not shown[0, j]:
            axis.text(0.5, 0.8, 'model: ~0', transform=axis.transAxes, ha='center',
                      color='0.35')
        if shown[:, j].any():
            axis.set_yscale('log')
            bottom = _log_bottom(threshold * scale, [model, measured])
            axis.set_ylim(bottom, 2.0 * max(model.max(), measured.max(), 10.0 * bottom))
        if not errors[name]['zero']:
            axis.text(0.02, 0.04, f'max rel. error {errors[name]["max_relative_error"]:.2%}',
                      transform=axis.transAxes, fontsize=8)
        right = axis.twinx()
        line = right.plot(frequency, estimate.coherence[:, j], color='tab:blue', linewidth=0.8,
                          alpha=0.6, label='coherence')
        right.set_ylim(0.0, 1.05)
        right.set_ylabel('coherence', color='tab:blue')
        axis.set_xlim(frequency[0], frequency[-1])
        axis.set_title(f'({"abcdef"[j]}) {DOF_LABELS[j]}')
        axis.set_xlabel('frequency (Hz)')
        axis.set_ylabel(f'|{DOF_LABELS[j]}| ({unit})')
        axis.grid(True, alpha=0.3)
        if j == 0:
            handles = [Line2D([], [], color='black', linewidth=1.4),
                       Line2D([], [], color='tab:red', linestyle='--', linewidth=1.2)] + line
    figure.legend(handles, ['model', 'H1 from the log', 'coherence'],
                  loc='outside lower center', ncols=3)
    return figure


def robustness_figure(results: DesignResults, document: dict[str, Any]) -> Figure:
    """
    Return histograms of each natural frequency and of the TRA residuals.

    Parameters
    ----------
    results : DesignResults
        The per-design results of the study.
    document : dict
        Its ``mount_analysis/robustness/1`` document (nominal values, tolerance).

    Returns
    -------
    matplotlib.figure.Figure

    """
    figure = Figure(figsize=(13.0, 6.5), layout='constrained')
    axes = figure.subplots(2, 4)
    valid = results.valid
    for r, mode in enumerate(document['modes']):
        axis = axes.flat[r]
        axis.hist(results.frequency_hz[valid, r], bins=HISTOGRAM_BINS, color='tab:blue')
        axis.axvline(mode['nominal_frequency_hz'], color='k', linestyle='--', label='nominal')
        axis.set_title(f'mode {r + 1} ({mode["nominal_dominant_dof"] or "-"})')
        axis.set_xlabel('natural frequency (Hz)')
        axis.set_ylabel('designs')
    tolerance = document['tra_tolerance']
    for axis, key, label in ((axes.flat[6], 'stiffness_residual', 'stiffness residual (30a)'),
                             (axes.flat[7], 'damping_residual', 'damping residual (30b)')):
        values = getattr(results, key)[valid]
        positive = values[values > 0.0]
        if positive.size:
            # The bins span the values and the tolerance, so that both show.
            span = np.log10([positive.min(), positive.max(), tolerance])
            bins = np.logspace(span.min() - 0.1, span.max() + 0.1, HISTOGRAM_BINS)
            axis.hist(positive, bins=bins, color='tab:orange')
            axis.set_xscale('log')
        axis.axvline(tolerance, color='tab:red', label=f'tolerance {tolerance:g}')
        nominal = document['tra'][f'nominal_{key}']
        if nominal > 0.0:
            axis.axvline(nominal, color='k', linestyle='--', label='nominal')
        axis.set_title(label)
        axis.set_xlabel('residual (sine of an angle)')
        axis.legend(fontsize='small')
    decoupled_fraction = document['tra']['decoupled_fraction']
    figure.suptitle(f'Tolerance study: {document["designs"]} designs '
                    f'({document["method"].replace("_", " ")}), {document["failed"]} failed, '
                    f'{100.0 * decoupled_fraction:.2f} % decoupled')
    return figure
