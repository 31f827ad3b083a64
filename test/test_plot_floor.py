"""The plots' magnitude floor: numerical dust is drawn as nothing, real coupling is kept."""

from __future__ import annotations

from pathlib import Path

from matplotlib.lines import Line2D
from mount_analysis.cli import main as cli
from mount_analysis.output.plots import figure_floor, frf_figure, FrfSeries, time_figure
from mount_analysis.output.plots import TimeSeries
import numpy as np
import pytest

CONFIG_DIR = Path(__file__).resolve().parents[1] / 'config'
FREQUENCY = np.linspace(1.0, 80.0, 200)
ROLL = 3


def resonance(frequency: np.ndarray, peak_hz: float, zeta: float = 0.05) -> np.ndarray:
    """Return a one-dof receptance with its peak at ``peak_hz`` (complex, peak ~1/(2 zeta))."""
    ratio = frequency / peak_hz
    return 1.0 / (1.0 - ratio**2 + 2j * zeta * ratio)


def coupled_response(relative: dict[int, float]) -> np.ndarray:
    """Return a roll FRF of peak 1e-4 rad/(N m) with other dofs at ``relative`` of it."""
    roll = 1e-4 * resonance(FREQUENCY, 38.0) / 10.0
    response = np.zeros((FREQUENCY.size, 6), dtype=complex)
    response[:, ROLL] = roll
    for dof, fraction in relative.items():
        response[:, dof] = fraction * roll
    return response


def drawn(axis, label: str) -> list[Line2D]:
    """Return the data curves labelled ``label`` of one panel."""
    return [line for line in axis.get_lines() if line.get_label() == label]


def test_dust_is_hidden_and_real_coupling_is_kept() -> None:
    """1e-20 of the roll response is not drawn; 1e-3 is, with the log axis reaching it."""
    response = coupled_response({1: 1e-20, 5: 1e-3})
    series = FrfSeries('design', FREQUENCY, response, np.array([38.0]))
    figure = frf_figure([series], floor=1e-4)
    axes = figure.axes
    assert drawn(axes[1], 'design') == []
    assert len(drawn(axes[5], 'design')) == 1 and len(drawn(axes[ROLL], 'design')) == 1
    plotted = drawn(axes[5], 'design')[0].get_ydata()
    np.testing.assert_allclose(plotted, np.abs(response[:, 5]), rtol=1e-12)
    low, _ = axes[5].get_ylim()
    assert low == pytest.approx(1e-4 * np.abs(response).max())
    assert low < plotted.max()
    assert '~0' in ' '.join(text.get_text() for text in axes[1].texts)


def test_floor_is_shared_by_every_panel_and_series() -> None:
    """One floor for the figure: relative to the largest response of all panels and designs."""
    small = coupled_response({})
    large = coupled_response({}) * 1e3
    floor = figure_floor([np.abs(small), np.abs(large)], 1e-4)
    assert floor == pytest.approx(1e-4 * np.abs(large).max())
    series = [FrfSeries('small', FREQUENCY, small, np.array([38.0])),
              FrfSeries('large', FREQUENCY, large, np.array([38.0]))]
    figure = frf_figure(series, floor=1e-4)
    lows = {figure.axes[j].get_ylim()[0] for j in (0, 1, 2)}
    assert len(lows) == 1  # same floor on every translation panel (same unit)
    with pytest.raises(ValueError):
        figure_floor([small], 1.0)


def test_time_figure_hides_dust_and_keeps_coupling() -> None:
    """The impulse panels: the same rule on the peak magnitude of each curve."""
    t = np.linspace(0.0, 1.0, 500)
    q = np.zeros((t.size, 6))
    q[:, ROLL] = 2e-3 * np.exp(-5.0 * t) * np.sin(2 * np.pi * 30.0 * t)
    q[:, 0] = 1e-20 * q[:, ROLL]
    q[:, 4] = 1e-3 * q[:, ROLL]
    figure = time_figure([TimeSeries('design', t, q)], floor=1e-4)
    assert drawn(figure.axes[0], 'design') == []
    assert len(drawn(figure.axes[4], 'design')) == 1


def test_more_than_two_designs_in_one_figure() -> None:
    """A sweep overlays up to ten designs; each gets its own line."""
    series = [FrfSeries(f'd{k}', FREQUENCY, coupled_response({1: 10.0 ** -k}),
                        np.array([38.0])) for k in range(1, 5)]
    figure = frf_figure(series, floor=1e-4)
    shown = [label for label in ('d1', 'd2', 'd3', 'd4') if drawn(figure.axes[1], label)]
    assert shown == ['d1', 'd2', 'd3']  # d4 is 1e-4 of the largest: at the floor, not above


def test_cli_floor_option(tmp_path: Path) -> None:
    """`frf --floor` and `impulse --floor` are accepted; a bad fraction is bad input."""
    config = str(CONFIG_DIR / 'focalized_decoupled.yaml')
    plot = tmp_path / 'frf.png'
    assert cli.main(['frf', config, '--plot', str(plot), '--floor', '1e-3']) == 0
    assert plot.stat().st_size > 0
    assert cli.main(['impulse', config, '--plot', str(tmp_path / 'i.png'), '--floor', '0',
                     '--duration', '0.2']) == 0
    assert cli.main(['frf', config, '--plot', str(plot), '--floor', '2']) == 2


def test_compare_takes_several_designs(tmp_path: Path) -> None:
    """`frf --compare A B` overlays three designs (one --compare still works)."""
    plot = tmp_path / 'three.png'
    assert cli.main(['frf', str(CONFIG_DIR / 'focalized.yaml'), '--plot', str(plot),
                     '--compare', str(CONFIG_DIR / 'focalized_hydraulic.yaml'),
                     str(CONFIG_DIR / 'focalized_decoupled.yaml')]) == 0
    assert cli.main(['impulse', str(CONFIG_DIR / 'focalized.yaml'), '--plot', str(plot),
                     '--duration', '0.1', '--compare',
                     str(CONFIG_DIR / 'focalized_hydraulic.yaml')]) == 0
    assert plot.stat().st_size > 0
