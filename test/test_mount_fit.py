"""fit-mount: recovery of known branch parameters, bad files, the written parameters."""

import json
from pathlib import Path

from mount_analysis.cli import main as cli
from mount_analysis.design.mount_fit import fit_mount, MountData, mount_csv_text
from mount_analysis.design.mount_fit import MountDataError, parse_mount_csv
from mount_analysis.mount_dynamics import axial_dynamic_stiffness
from mount_analysis.params import load_configuration, load_parameters_file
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
