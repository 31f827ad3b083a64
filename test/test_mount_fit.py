"""fit-mount: recovery of known branch and amplitude parameters, bad files, written parameters."""

import json
from pathlib import Path

from mount_analysis.cli import main as cli
from mount_analysis.design.amplitude_fit import fit_amplitude_mount
from mount_analysis.design.mount_fit import fit_mount, MountData, mount_csv_text
from mount_analysis.design.mount_fit import MountDataError, parse_mount_csv
from mount_analysis.mount_dynamics import axial_dynamic_stiffness
from mount_analysis.params import configuration_from_parameters, load_configuration
from mount_analysis.params import load_parameters_file
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
FREQUENCY = np.geomspace(1.0, 100.0, 60)
CASES = {
    'track': (3.7e5, 160.0, [], [], [4.0e5, 4.0e3, 100.0], False),
    'rubber 2 branches': (3.0e5, 50.0, [2.0e5, 1.0e5],
                          [2.0e5 / (2 * np.pi * 5.0), 1.0e5 / (2 * np.pi * 40.0)], [], False),
    'rubber and track': (3.0e5, 50.0, [2.0e5], [2.0e5 / (2 * np.pi * 20.0)],
                         [4.0e5, 4.0e3, 100.0], True),
}


def synthetic(case):
    """Return the exact K*(w) data of a case and its parameter vector."""
    k_a, c_a, k_j, c_j, track, _ = case
    stiffness = axial_dynamic_stiffness(k_a, c_a, k_j, c_j, track, 2 * np.pi * FREQUENCY)
    values = np.concatenate([[k_a, c_a], k_j, c_j, track])
    return MountData(FREQUENCY, stiffness), values


@pytest.mark.parametrize('name', CASES)
def test_recovers_known_parameters(name):
    """Exact synthetic data: every parameter back to 1e-6 (relative)."""
    data, expected = synthetic(CASES[name])
    fit = fit_mount(data, len(CASES[name][2]), bool(CASES[name][4]))
    found = np.concatenate([[fit.stiffness, fit.damping], fit.maxwell_stiffness,
                            fit.maxwell_damping, fit.track])
    np.testing.assert_allclose(found, expected, rtol=1e-6)
    assert fit.rms_error < 1e-8
    magnitude, angle = fit.point_errors()
    assert np.abs(magnitude).max() < 1e-6 and np.abs(angle).max() < 1e-6


def test_fit_is_passive_even_for_data_it_cannot_match():
    """Data with a loss angle falling where no passive model can follow: all fitted >= 0."""
    angle = np.radians(np.linspace(40.0, 1.0, FREQUENCY.size))
    data = MountData(FREQUENCY, 1e6 * np.exp(1j * angle))
    fit = fit_mount(data, 2, True)
    assert fit.stiffness >= 0 and fit.damping >= 0
    assert np.all(fit.maxwell_stiffness >= 0) and np.all(fit.maxwell_damping >= 0)
    assert np.all(fit.track >= 0)


@pytest.mark.parametrize('text, message', [
    ('freq,k,phase\n1,2,3\n', 'bad columns freq, k, phase'),
    ('frequency_hz,stiffness_n_per_m\n1,2\n', 'bad columns'),
    ('', 'empty'),
    ('frequency_hz,stiffness_n_per_m,loss_angle_deg\n1,2,x\n2,3,4\n3,4,5\n', 'not a number'),
    ('frequency_hz,stiffness_n_per_m,loss_angle_deg\n1,2,3\n2,3\n3,4,5\n', 'line 3'),
    ('frequency_hz,stiffness_n_per_m,loss_angle_deg\n1,2,3\n2,3,4\n', 'at least 3'),
    ('frequency_hz,stiffness_n_per_m,loss_angle_deg\n1,2,3\n2,3,4\n3,4,95\n', 'passive'),
])
def test_bad_files_are_refused(text, message):
    """A file that is not the documented format is refused, saying what is wrong."""
    with pytest.raises(MountDataError, match=message):
        parse_mount_csv(text, 'data.csv')


def test_cli_bad_columns_exit_2(tmp_path, capsys):
    """The command: exit 2 and one line naming the file and the expected columns."""
    path = tmp_path / 'bad.csv'
    path.write_text('f,K\n1,2\n', encoding='utf-8')
    status = cli.main(['fit-mount', str(path), '--maxwell', '1'])
    error = capsys.readouterr().err
    assert status == 2
    assert 'bad.csv: bad columns f, k' in error
    assert 'frequency_hz, stiffness_n_per_m, loss_angle_deg' in error
    assert error.count('\n') == 1


def test_cli_fits_the_shipped_curve_and_writes_the_mount(tmp_path, capsys):
    """docs/hydraulic_mount_m1.csv gives back mount m1 of the example, written as a config."""
    out = tmp_path / 'fitted.yaml'
    status = cli.main(['fit-mount', str(ROOT / 'docs' / 'hydraulic_mount_m1.csv'),
                       '--maxwell', '0', '--track', '--config',
                       str(ROOT / 'config' / 'focalized_hydraulic_dynamic.yaml'),
                       '--out', str(out), '--json'])
    document = json.loads(capsys.readouterr().out)
    assert status == 0 and document['schema'] == 'mount_analysis/mount_fit/1'
    np.testing.assert_allclose(document['track'], [4.0e5, 4.0e3, 100.0], rtol=1e-6)
    assert len(document['magnitude_error_percent']) == 40
    fitted = load_configuration(out).system.mounts[0]
    original = load_configuration(ROOT / 'config' / 'focalized_hydraulic_dynamic.yaml')
    np.testing.assert_allclose(fitted.track, original.system.mounts[0].track, rtol=1e-6)
    np.testing.assert_allclose(fitted.stiffness, original.system.mounts[0].stiffness,
                               rtol=1e-6)


def test_cli_without_config_writes_the_branches(tmp_path, capsys):
    """Without --config: the branch parameters of the named mount, readable as a file."""
    data, _ = synthetic(CASES['rubber 2 branches'])
    path = tmp_path / 'rubber.csv'
    path.write_text(mount_csv_text(data.frequency_hz, data.stiffness), encoding='utf-8')
    out = tmp_path / 'branches.yaml'
    assert cli.main(['fit-mount', str(path), '--maxwell', '2', '--mount', 'front',
                     '--out', str(out), '--plot', str(tmp_path / 'fit.png')]) == 0
    assert 'error %' in capsys.readouterr().out
    params = load_parameters_file(out)
    np.testing.assert_allclose(params['mounts.front.maxwell_stiffness'], [2.0e5, 1.0e5],
                               rtol=1e-6)
    assert params['mounts.front.track'] == []
    assert (tmp_path / 'fit.png').stat().st_size > 0


# -- data at several compression amplitudes ------------------------------------------------

AMPLITUDES_M = np.array([5e-5, 2e-4, 1e-3, 4e-3])
AMPLITUDE_CASES = {
    # name: (k_a, c_a, k_j, c_j, track, decoupler_gap_m, payne), maxwell, track, payne, gap
    'hydraulic, decoupler and Payne': (
        (3.7e5, 160.0, [], [], [4.0e5, 4.0e3, 100.0], 1.5e-4, [0.6, 5e-4, 0.6]),
        0, True, True, True),
    'rubber, 2 branches, Payne': (
        (3.0e5, 50.0, [2.0e5, 1.0e5], [2.0e5 / (2 * np.pi * 5.0), 1.0e5 / (2 * np.pi * 40.0)],
         [], 0.0, [0.5, 3e-4, 0.7]), 2, False, True, False),
    'rubber and track, decoupler, Payne': (
        (3.0e5, 50.0, [2.0e5], [2.0e5 / (2 * np.pi * 20.0)], [4.0e5, 4.0e3, 100.0], 3e-4,
         [0.55, 5e-4, 0.6]), 1, True, True, True),
    'hydraulic, decoupler only': (
        (3.7e5, 160.0, [], [], [4.0e5, 4.0e3, 100.0], 1.5e-4, []), 0, True, False, True),
    'rubber, Payne only': ((3.0e5, 80.0, [], [], [], 0.0, [0.5, 3e-4, 0.7]), 0, False, True,
                           False),
}


def dead_zone_first_harmonic(ratio: np.ndarray) -> np.ndarray:
    """N(a) by quadrature: the sin-component of a unit dead zone driven by a sin(t), over a."""
    theta = (np.arange(20000) + 0.5) * (2 * np.pi / 20000)
    drive = np.asarray(ratio)[..., None] * np.sin(theta)
    output = np.sign(drive) * np.maximum(np.abs(drive) - 1.0, 0.0)
    return np.mean(output * np.sin(theta), axis=-1) * 2.0 / np.asarray(ratio)


def amplitude_synthetic(case, frequency=FREQUENCY, amplitudes=AMPLITUDES_M):
    """Return K*(w, X) built from the closed forms (N by quadrature), and the parameters."""
    k_a, c_a, k_j, c_j, track, gap, payne = case[0]
    f, x = (grid.ravel() for grid in np.meshgrid(frequency, amplitudes))
    omega = 2 * np.pi * f
    rubber = axial_dynamic_stiffness(k_a, c_a, k_j, c_j, [], omega)
    if payne:
        ratio_inf, corner, exponent = payne
        rubber += k_a * (ratio_inf + (1 - ratio_inf) / (1 + (x / corner) ** (2 * exponent)) - 1)
    if track:
        k_t, c_t, m_t = track
        fluid = 1j * omega * c_t - omega ** 2 * m_t
        factor = dead_zone_first_harmonic(x / gap) if gap else 1.0
        rubber = rubber + factor * k_t * fluid / (k_t + fluid)
    values = np.concatenate([[k_a, c_a], k_j, c_j, track, [gap], payne])
    return MountData(f, rubber, x), values


def fitted_values(fit):
    """Return the fitted parameters in the order of :func:`amplitude_synthetic`."""
    return np.concatenate([[fit.stiffness, fit.damping], fit.maxwell_stiffness,
                           fit.maxwell_damping, fit.track, [fit.decoupler_gap_m], fit.payne])


@pytest.mark.parametrize('name', AMPLITUDE_CASES)
def test_amplitude_fit_recovers_known_parameters(name):
    """Data at 4 amplitudes from known parameters: all of them back to 1e-5 (relative)."""
    case = AMPLITUDE_CASES[name]
    data, expected = amplitude_synthetic(case)
    fit = fit_amplitude_mount(data, *case[1:])
    np.testing.assert_allclose(fitted_values(fit), expected, rtol=1e-5)
    assert fit.rms_error < 1e-6
    assert np.all(fit.amplitude_errors() < 1e-6)


@pytest.mark.parametrize('name', AMPLITUDE_CASES)
def test_amplitude_fit_with_noise_stays_near_the_parameters(name):
    """1 % noise on |K*| and 0.01 rad on the loss angle: parameters within 10 %, error ~1 %."""
    case = AMPLITUDE_CASES[name]
    data, expected = amplitude_synthetic(case)
    rng = np.random.default_rng(7)
    noisy = data.stiffness * (1 + 0.01 * rng.standard_normal(data.stiffness.size)) \
        * np.exp(0.01j * rng.standard_normal(data.stiffness.size))
    fit = fit_amplitude_mount(MountData(data.frequency_hz, noisy, data.amplitude_m), *case[1:])
    found = fitted_values(fit)
    # c_a is small beside the branches' loss (and, alone, beside the noise): 25 % for it
    tolerance = np.full(expected.size, 0.1)
    tolerance[1] = 0.25
    assert np.all(np.abs(found - expected) <= tolerance * np.abs(expected)), (found, expected)
    assert 0.005 < fit.rms_error < 0.02


def test_amplitude_fit_reports_the_error_per_amplitude():
    """Noise on the rows of one amplitude only: that amplitude's error stands out."""
    case = AMPLITUDE_CASES['hydraulic, decoupler and Payne']
    data, _ = amplitude_synthetic(case)
    rng = np.random.default_rng(3)
    noisy = data.stiffness.copy()
    rows = data.amplitude_m == AMPLITUDES_M[2]
    noisy[rows] *= 1 + 0.02 * rng.standard_normal(rows.sum())
    fit = fit_amplitude_mount(MountData(data.frequency_hz, noisy, data.amplitude_m), *case[1:])
    errors = fit.amplitude_errors()
    assert np.argmax(errors) == 2 and errors[2] > 5 * np.delete(errors, 2).max()


def test_amplitude_column_is_read_and_refused_when_broken():
    """The four-column format round-trips; amplitudes must be positive, finite, in metres."""
    data, _ = amplitude_synthetic(AMPLITUDE_CASES['hydraulic, decoupler only'])
    text = mount_csv_text(data.frequency_hz, data.stiffness, data.amplitude_m)
    read = parse_mount_csv(text)
    np.testing.assert_array_equal(read.amplitudes, AMPLITUDES_M)
    np.testing.assert_allclose(read.stiffness, data.stiffness, rtol=1e-9)
    header = 'frequency_hz,amplitude_m,stiffness_n_per_m,loss_angle_deg\n'
    for rows, message in ((['1,-1e-3,2,3', '2,-1e-3,3,4', '3,-1e-3,4,5'], 'positive'),
                          (['1,nan,2,3', '2,nan,3,4', '3,nan,4,5'], 'positive'),
                          (['1,2,2,3', '2,2,3,4', '3,2,4,5'], 'not millimetres'),
                          (['1,1e-3,2,3', '2,1e-3,3,4', '3,2e-3,4,5'], 'at least 3')):
        with pytest.raises(MountDataError, match=message):
            parse_mount_csv(header + '\n'.join(rows) + '\n')


def test_cli_without_amplitudes_gives_the_output_it_gave_before(tmp_path, capsys, monkeypatch):
    """The shipped three-column curve: text, JSON and written config byte for byte as before."""
    monkeypatch.chdir(ROOT)
    data = ROOT / 'test' / 'data'
    base = ['fit-mount', 'docs/hydraulic_mount_m1.csv', '--maxwell', '0', '--track']
    assert cli.main(base) == 0
    assert capsys.readouterr().out == (data / 'fit_mount_m1.txt').read_text()
    assert cli.main(base + ['--json']) == 0
    assert capsys.readouterr().out == (data / 'fit_mount_m1.json').read_text()
    out = tmp_path / 'fitted.yaml'
    assert cli.main(base + ['--config', 'config/focalized_hydraulic_dynamic.yaml',
                            '--out', str(out)]) == 0
    assert out.read_bytes() == (data / 'fit_mount_m1_config.yaml').read_bytes()


def test_cli_amplitude_fit_writes_a_mount_the_node_accepts(tmp_path, capsys):
    """--config: the written file loads by the node's rules with the fitted gap and Payne."""
    case = AMPLITUDE_CASES['hydraulic, decoupler and Payne']
    data, expected = amplitude_synthetic(case)
    path = tmp_path / 'amplitudes.csv'
    path.write_text(mount_csv_text(data.frequency_hz, data.stiffness, data.amplitude_m))
    out = tmp_path / 'fitted.yaml'
    status = cli.main(['fit-mount', str(path), '--maxwell', '0', '--track', '--quiet',
                       '--config', str(ROOT / 'config' / 'focalized_hydraulic_dynamic.yaml'),
                       '--out', str(out), '--json'])
    document = json.loads(capsys.readouterr().out)
    assert status == 0
    assert [entry['amplitude_m'] for entry in document['amplitudes']] == AMPLITUDES_M.tolist()
    assert all(entry['points'] == FREQUENCY.size for entry in document['amplitudes'])
    mount = load_configuration(out).system.mounts[0]
    np.testing.assert_allclose(mount.decoupler_gap_m, expected[5], rtol=1e-5)
    np.testing.assert_allclose(mount.payne, expected[6:], rtol=1e-5)
    np.testing.assert_allclose(mount.track, expected[2:5], rtol=1e-5)
    np.testing.assert_allclose(mount.stiffness[0], expected[0], rtol=1e-5)


def test_cli_amplitude_fit_without_config_writes_fields_the_node_accepts(tmp_path, capsys):
    """Without --config: the branch and amplitude fields pass the node's parameter rules."""
    case = AMPLITUDE_CASES['rubber, 2 branches, Payne']
    data, expected = amplitude_synthetic(case)
    path = tmp_path / 'rubber.csv'
    path.write_text(mount_csv_text(data.frequency_hz, data.stiffness, data.amplitude_m))
    out = tmp_path / 'fields.yaml'
    plot = tmp_path / 'fit.png'
    assert cli.main(['fit-mount', str(path), '--maxwell', '2', '--quiet', '--out', str(out),
                     '--plot', str(plot)]) == 0
    text = capsys.readouterr().out
    assert 'rms error %' in text and 'payne: ratio_inf' in text
    fields = load_parameters_file(out)
    assert 'mounts.m1.decoupler_gap_m' not in fields
    params = load_parameters_file(ROOT / 'config' / 'focalized.yaml')
    params.update(fields)
    params['mounts.m1.stiffness'] = [expected[0]] + list(params['mounts.m1.stiffness'][1:])
    mount = configuration_from_parameters(params).system.mounts[0]
    np.testing.assert_allclose(mount.payne, expected[-3:], rtol=1e-5)
    np.testing.assert_allclose(mount.maxwell_stiffness, [2.0e5, 1.0e5], rtol=1e-5)
    assert plot.stat().st_size > 0


def test_cli_fits_the_shipped_amplitude_curves(capsys):
    """docs/hydraulic_mount_m1_amplitudes.csv (synthetic, 0.5 % noise) gives back its m1."""
    status = cli.main(['fit-mount', str(ROOT / 'docs' / 'hydraulic_mount_m1_amplitudes.csv'),
                       '--maxwell', '0', '--track', '--quiet', '--json'])
    document = json.loads(capsys.readouterr().out)
    assert status == 0
    mount = load_configuration(ROOT / 'config' / 'focalized_hydraulic_dynamic.yaml') \
        .system.mounts[0]
    np.testing.assert_allclose(document['track'], mount.track, rtol=0.01)
    np.testing.assert_allclose(document['decoupler_gap_m'], mount.decoupler_gap_m, rtol=0.01)
    np.testing.assert_allclose(document['payne'], [0.6, 5e-4, 0.6], rtol=0.1)
    np.testing.assert_allclose(document['stiffness'], mount.stiffness[0], rtol=0.05)
    assert all(0.002 < entry['rms_relative_error'] < 0.01 for entry in document['amplitudes'])


def test_cli_payne_alone_is_something_to_fit(tmp_path, capsys):
    """--maxwell 0 without --track fits k_a's Payne softening; --no-payne leaves nothing."""
    data, expected = amplitude_synthetic(AMPLITUDE_CASES['rubber, Payne only'])
    path = tmp_path / 'rubber.csv'
    path.write_text(mount_csv_text(data.frequency_hz, data.stiffness, data.amplitude_m))
    assert cli.main(['fit-mount', str(path), '--maxwell', '0', '--quiet', '--json']) == 0
    np.testing.assert_allclose(json.loads(capsys.readouterr().out)['payne'], expected[-3:],
                               rtol=1e-5)
    assert cli.main(['fit-mount', str(path), '--maxwell', '0', '--no-payne']) == 2
    assert 'nothing to fit' in capsys.readouterr().err
