"""
Where a TRA verdict holds: evaluation frequency, amplitude and the bands of the two windows.

The report of the hydraulic example headed its page "TRA status: DECOUPLED" while its FRF
showed y and theta_z coupled at every other frequency, and tra/1 and the diagnostics said no
more: a verdict of frequency-dependent mounts that does not say where it holds misleads. The
references here are independent: the residuals (the sine of the angle between M^-1/2 X q and
M^1/2 q) and the forced response D(w)^-1 T from the strain-energy assembly of
``reference_model``, each mount's K*(w) written out.
"""

from __future__ import annotations

import json
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticStatus
from mount_analysis import verdict_scope
from mount_analysis.amplitude_response import HarmonicBalanceError
from mount_analysis.analysis import analyse
from mount_analysis.cli.main import main
from mount_analysis.documents import tra_document
from mount_analysis.output.report import render_markdown, report_blocks, report_documents
from mount_analysis.params import configuration_from_parameters, load_configuration
from mount_analysis.params import load_parameters_file, parameters_to_yaml
from mount_analysis.ros.diagnostics import tra_status
import numpy as np
import pytest
from reference_model import mount_matrices

CONFIG = Path(__file__).resolve().parents[1] / 'config'
HYDRAULIC = CONFIG / 'focalized_hydraulic_dynamic.yaml'
NODE = '/left/mount_analysis'
EDGE_MARGIN = 1e-3  # relative: the edges are refined to 1e-4 of the frequency


def reference_windows(params: dict, frequency_hz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the larger residual and the forced coupling ratio at each frequency."""
    mass = np.zeros((6, 6))
    ixx, iyy, izz, ixy, ixz, iyz = params['body.inertia']
    mass[:3, :3] = params['body.mass'] * np.eye(3)
    mass[3:, 3:] = [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]
    torque = np.zeros(6)
    torque[3:] = np.asarray(params['excitation.torque_axis']) / np.linalg.norm(
        params['excitation.torque_axis'])
    direction = np.linalg.solve(mass, torque)
    direction /= np.sqrt(direction @ mass @ direction)
    root = np.linalg.cholesky(mass)  # M = L L^T: |v|_M = |L^T v|
    residual, coupling = [], []
    for f in frequency_hz:
        omega = 2.0 * np.pi * f
        mounts = sum(mount_matrices(params, omega).values())
        worst = 0.0
        for matrix in (mounts.real, mounts.imag / omega):
            u = np.linalg.solve(root, matrix @ direction)  # L^-1 X q, |.| = |X q|_M^-1
            w = root.T @ direction
            cosine = (u @ w) / (np.linalg.norm(u) * np.linalg.norm(w))
            worst = max(worst, np.sqrt(max(1.0 - cosine ** 2, 0.0)))
        residual.append(worst)
        response = np.linalg.solve(mounts - omega ** 2 * mass, torque)
        along = direction @ mass @ response
        rest = response - along * direction
        coupling.append(np.sqrt((rest.conj() @ mass @ rest).real) / abs(along))
    return np.array(residual), np.array(coupling)


def assert_band_edges(params: dict, band: list[float], window: int, tolerance: float,
                      limits: tuple[float, float] = (1.0, 80.0)) -> None:
    """Inside the band the window is below the tolerance; just outside an edge it is not."""
    low, high = band
    inside = np.geomspace(low * (1 + EDGE_MARGIN), high * (1 - EDGE_MARGIN), 25)
    assert np.all(reference_windows(params, inside)[window] < tolerance)
    outside = [f for f, limit in ((low * (1 - EDGE_MARGIN), low != limits[0]),
                                  (high * (1 + EDGE_MARGIN), high != limits[1])) if limit]
    assert np.all(reference_windows(params, np.array(outside))[window] >= tolerance)


@pytest.fixture(scope='module')
def hydraulic():
    """Return the example's parameters, configuration and tra/1."""
    params = load_parameters_file(HYDRAULIC)
    config = load_configuration(HYDRAULIC)
    return params, config, tra_document(analyse(config))


def test_tra_document_says_where_the_hydraulic_verdict_holds(hydraulic):
    """At 25 Hz, linear; the two windows' bands end where the independent windows cross 0.01."""
    params, config, document = hydraulic
    holds = document['holds']
    assert holds['evaluation_hz'] == 25.0 and holds['torque_amplitude_nm'] == 0.0
    assert holds['linear'] and holds['band_hz'] == [1.0, 80.0]
    [residual] = holds['residual_decoupled_bands_hz']
    [forced] = holds['forced_decoupled_bands_hz']
    assert residual[0] < 25.0 < residual[1] and forced[0] < forced[1] < 25.5
    assert_band_edges(params, residual, 0, document['tolerance'])
    assert_band_edges(params, forced, 1, document['tolerance'])
    # Both windows are narrow: 1 Hz and 2 Hz wide, nowhere else in the band.
    assert residual[1] - residual[0] < 1.0 and forced[1] - forced[0] < 2.5
    coarse = np.geomspace(1.0, 80.0, 60)
    windows = reference_windows(params, coarse)
    outside = (coarse < forced[0]) | (coarse > residual[1])
    assert np.all(np.maximum(windows[0], windows[1])[outside] >= document['tolerance'])


def test_at_a_tiny_torque_amplitude_the_bands_are_those_without_the_tracks(hydraulic):
    """
    At 1 mN m the decouplers take every compression: the linear windows without the tracks.

    With the focalized rubber (840 kN/m, 300 N s/m) on the hydraulic mounts that is the
    focalized design: the residuals vanish over the whole band, the forced response is
    coupled only between its modes; linear, the tracks couple it.
    """
    params = dict(hydraulic[0])
    for name in ('m1', 'm2'):
        params[f'mounts.{name}.stiffness'] = [840000.0, 336000.0, 336000.0]
        params[f'mounts.{name}.damping'] = [300.0, 120.0, 120.0]
    tiny = dict(params, **{'analysis.torque_amplitude_nm': 1e-3})
    holds = tra_document(analyse(configuration_from_parameters(tiny)))['holds']
    assert not holds['linear'] and holds['torque_amplitude_nm'] == 1e-3
    assert holds['residual_decoupled_bands_hz'] == [[1.0, 80.0]]
    without = {key: value for key, value in params.items()
               if not key.endswith(('.track', '.decoupler_gap_m'))}
    assert len(holds['forced_decoupled_bands_hz']) == 2
    for band in holds['forced_decoupled_bands_hz']:
        assert_band_edges(without, band, 1, params['tra.tolerance'])
    linear = tra_document(analyse(configuration_from_parameters(params)))['holds']
    assert linear['residual_decoupled_bands_hz'] != [[1.0, 80.0]]


def test_without_amplitude_models_a_torque_amplitude_changes_nothing(hydraulic):
    """The tracks alone at 20 N m: the linear bands, said to be linear."""
    params = {key: value for key, value in hydraulic[0].items()
              if not key.endswith('.decoupler_gap_m')}
    linear = tra_document(analyse(configuration_from_parameters(params)))['holds']
    at_20 = tra_document(analyse(configuration_from_parameters(dict(params, **{
        'analysis.torque_amplitude_nm': 20.0}))))['holds']
    assert at_20.pop('torque_amplitude_nm') == 20.0 and linear.pop('torque_amplitude_nm') == 0
    assert at_20 == linear and linear['linear']


def test_at_an_operating_amplitude_the_scope_is_that_of_the_linearised_model(
        hydraulic, capsys, tmp_path):
    """
    At X_op = 50 mm (100 gaps) the tracks carry N(100) of their force: the bands of that model.

    N(a) = 1 - (2 / pi) (asin(1 / a) + sqrt(1 - 1 / a^2) / a) scales k_t, c_t and m_t of a
    track written out by hand without a decoupler; the verdict says it is linearised there.
    """
    params = dict(hydraulic[0], **{'simulation.operating_amplitude_m': 0.05})
    holds = tra_document(analyse(configuration_from_parameters(params)))['holds']
    ratio = 100.0
    factor = 1.0 - 2.0 / np.pi * (np.arcsin(1.0 / ratio) + np.sqrt(1.0 - ratio ** -2) / ratio)
    by_hand = {key: value for key, value in hydraulic[0].items()
               if not key.endswith('.decoupler_gap_m')}
    for name in ('m1', 'm2'):
        by_hand[f'mounts.{name}.track'] = [factor * v for v in by_hand[f'mounts.{name}.track']]
    expected = tra_document(analyse(configuration_from_parameters(by_hand)))['holds']
    assert holds.pop('operating_amplitude_m') == 0.05 and not holds.pop('linear')
    assert expected.pop('linear')
    assert holds['residual_decoupled_bands_hz'] and holds['forced_decoupled_bands_hz']
    for key in ('residual_decoupled_bands_hz', 'forced_decoupled_bands_hz'):
        assert np.allclose(holds.pop(key), expected.pop(key), rtol=1e-9)
    assert holds == expected
    path = tmp_path / 'operating.yaml'
    path.write_text(parameters_to_yaml(params), encoding='utf-8')
    assert main(['tra', str(path)]) == 0
    assert ('linearised at a compression amplitude of 50 mm (simulation.operating_amplitude_m)'
            in capsys.readouterr().out)


def test_constant_mounts_have_no_scope_and_say_nothing_more():
    """The verdict of constant linear mounts holds everywhere: documents and text unchanged."""
    for stem in ('focalized', 'v6_diesel', 'focalized_hydraulic'):
        document = tra_document(analyse(load_configuration(CONFIG / f'{stem}.yaml')))
        assert 'holds' not in document


def test_tra_text_report_headline_and_json(hydraulic, capsys, tmp_path):
    """The ``tra`` line and the report's headline say at 25 Hz, both windows and linear."""
    _, _, document = hydraulic
    residual = document['holds']['residual_decoupled_bands_hz'][0]
    forced = document['holds']['forced_decoupled_bands_hz'][0]
    expected = (f'DECOUPLED at 25 Hz (residuals < 0.01 over {residual[0]:.4g}-'
                f'{residual[1]:.4g} Hz; forced coupling < 1 % over {forced[0]:.4g}-'
                f'{forced[1]:.4g} Hz), linear')
    assert main(['tra', str(HYDRAULIC)]) == 0
    assert f'focalized_hydraulic_dynamic: {expected} (tolerance' in capsys.readouterr().out
    assert main(['tra', str(HYDRAULIC), '--json']) == 0
    assert json.loads(capsys.readouterr().out)['holds'] == document['holds']
    assert main(['report', str(HYDRAULIC), '--out', str(tmp_path), '--points', '40',
                 '--duration', '0.05']) == 0
    markdown = (tmp_path / 'report.md').read_text(encoding='utf-8')
    assert f'**TRA status: {expected} (stiffness residual' in markdown


def test_at_a_torque_amplitude_the_text_names_it(hydraulic, capsys, tmp_path):
    """At T0 > 0 the linear verdict at 25 Hz and the bands at T0, said apart."""
    path = tmp_path / 'at_amplitude.yaml'
    path.write_text(parameters_to_yaml(dict(hydraulic[0], **{
        'analysis.torque_amplitude_nm': 20.0})), encoding='utf-8')
    assert main(['tra', str(path)]) == 0
    assert ('DECOUPLED at 25 Hz, linear; at T0 = 20 N m: residuals < 0.01 nowhere in 1-80 Hz; '
            'forced coupling < 1 % nowhere in 1-80 Hz') in capsys.readouterr().out
    assert main(['tra', str(path), '--over-band', '--json', '--points', '100']) == 0
    band = json.loads(capsys.readouterr().out)
    assert not band['decoupled_bands_hz'] and not band['forced_decoupled_bands_hz']
    # The report's headline says the same and its FRF (and mount forces) are those at 20 N m.
    config = load_configuration(path)
    docs = report_documents(analyse(config), np.geomspace(1.0, 80.0, 30), 0.05, 1e-3)
    assert main(['frf', str(path), '--json', '--points', '30']) == 0
    frf = json.loads(capsys.readouterr().out)
    assert frf['amplitude']['torque_nm'] == 20.0 and docs['frf'] == frf
    linear = tra_document(analyse(load_configuration(HYDRAULIC)))  # 0 N m: the linear FRF
    assert 'amplitude' not in report_documents(analyse(load_configuration(HYDRAULIC)),
                                               np.geomspace(1.0, 80.0, 30))['frf']
    markdown = render_markdown(report_blocks(path.stem, str(path), config, docs))
    assert 'at T0 = 20 N m: residuals < 0.01 nowhere in 1-80 Hz' in markdown
    assert 'At a torque amplitude of 20 N m (analysis.torque_amplitude_nm)' in markdown
    assert linear['decoupled'] and 'DECOUPLED at 25 Hz, linear; at T0' in markdown


def test_diagnostics_add_the_scope_after_the_pinned_keys(hydraulic):
    """The TRA status keeps its keys first and adds where the verdict holds."""
    _, config, document = hydraulic
    analysis = analyse(config)
    status = tra_status(NODE, 'mount_analysis', lambda: analysis, config.settings.tolerance,
                        {'messages_simulated': 3})
    keys = [item.key for item in status.values]
    assert keys == ['messages_simulated', 'stiffness_residual', 'damping_residual',
                    'tra_etra_angle_deg', 'tolerance', 'first_natural_frequency_hz',
                    'last_natural_frequency_hz', 'evaluation_hz', 'torque_amplitude_nm',
                    'residual_decoupled_bands_hz', 'forced_decoupled_bands_hz']
    values = {item.key: item.value for item in status.values}
    assert float(values['evaluation_hz']) == 25.0 and float(values['torque_amplitude_nm']) == 0
    for key in ('residual_decoupled_bands_hz', 'forced_decoupled_bands_hz'):
        assert np.allclose(json.loads(values[key]), document['holds'][key], rtol=1e-5)
    assert status.level == DiagnosticStatus.OK
    assert status.message.startswith('roll mode decoupled along the TRA at 25 Hz (residuals')
    assert status.message.endswith('), linear')


def test_a_failing_harmonic_balance_leaves_the_linear_verdict(hydraulic, monkeypatch):
    """The bands at T0 that cannot be computed are unknown; the linear verdict stays."""
    def failing(*args, **kwargs):
        raise HarmonicBalanceError(np.array([28.5]), 0.03)

    monkeypatch.setattr(verdict_scope, 'amplitude_band', failing)
    params = dict(hydraulic[0], **{'analysis.torque_amplitude_nm': 300.0})
    document = tra_document(analyse(configuration_from_parameters(params)))
    assert document['decoupled'] is True
    holds = document['holds']
    assert holds['residual_decoupled_bands_hz'] is None
    assert 'does not converge at 28.5 Hz' in holds['failure']
