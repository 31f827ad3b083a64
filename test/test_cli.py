"""
Tests of the ``mount-analysis`` command line: JSON documents, text, plots, report, bad input.

The numbers are checked against independent computations (a direct complex solve, the matrix
exponential of the state matrix, an energy-based element assembly), not against the package.
"""

import json
import os
from pathlib import Path
import struct
import subprocess
import sys
from typing import Any

from mount_analysis.cli import main as cli
from mount_analysis.model import DOF_NAMES
from mount_analysis.params import load_parameters_file
import numpy as np
import pytest
from reference_model import reference_matrices
import scipy.linalg
import yaml

REPO_ROOT = Path(__file__).resolve().parents[1]
CONFIG_DIR = REPO_ROOT / 'config'
FOCALIZED = str(CONFIG_DIR / 'focalized.yaml')
HYDRAULIC = str(CONFIG_DIR / 'focalized_hydraulic.yaml')
DECOUPLED = str(CONFIG_DIR / 'focalized_decoupled.yaml')
MOUNTS = ['m1', 'm2', 'm3', 'm4']
PNG_MAGIC = b'\x89PNG\r\n\x1a\n'
SUBPROCESS_TIMEOUT_S = 60


def run(capsys: pytest.CaptureFixture, *argv: str) -> tuple[int, str, str]:
    """Run the CLI in-process; return (exit status, stdout, stderr)."""
    status = cli.main(list(argv))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def run_json(capsys: pytest.CaptureFixture, *argv: str) -> dict[str, Any]:
    """Run a ``--json`` command in-process, check it succeeded, return the parsed document."""
    status, out, err = run(capsys, *argv, '--json')
    assert status == 0, err
    return json.loads(out)


def run_subprocess(*argv: str) -> subprocess.CompletedProcess:
    """Run ``python -m mount_analysis.cli.main`` as a separate process."""
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join(
        [str(REPO_ROOT)] + ([env['PYTHONPATH']] if env.get('PYTHONPATH') else []))
    env['MPLBACKEND'] = 'Agg'
    return subprocess.run([sys.executable, '-m', 'mount_analysis.cli.main', *argv], env=env,
                          capture_output=True, text=True, timeout=SUBPROCESS_TIMEOUT_S,
                          cwd=REPO_ROOT)


def png_size(path: Path) -> tuple[int, int]:
    """Return (width, height) of a PNG file, checking its signature and IHDR chunk."""
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC, f'{path} is not a PNG'
    assert data[12:16] == b'IHDR'
    return struct.unpack('>II', data[16:24])


def assert_good_png(path: Path) -> None:
    """Check a PNG is valid and not trivial (a drawn figure, not an empty canvas)."""
    width, height = png_size(path)
    assert width >= 600 and height >= 400
    assert path.stat().st_size > 20_000


def write_config(tmp_path: Path, change: Any, name: str = 'bad.yaml') -> str:
    """Write a copy of focalized.yaml with ``change(parameters)`` applied to its tree."""
    tree = yaml.safe_load(Path(FOCALIZED).read_text())
    change(tree['/**']['ros__parameters'])
    path = tmp_path / name
    path.write_text(yaml.safe_dump(tree))
    return str(path)


# -- JSON documents ------------------------------------------------------------------------


def test_matrices_json_is_three_6x6_si_matrices(capsys: pytest.CaptureFixture) -> None:
    """Matrices: schema, M/K/C 6x6 and equal to an independent energy-based assembly."""
    document = run_json(capsys, 'matrices', DECOUPLED)
    assert document['schema'] == 'mount_analysis/matrices/1'
    mass, stiffness, damping = reference_matrices(DECOUPLED)
    for key, expected in (('M', mass), ('K', stiffness), ('C', damping)):
        value = np.array(document[key])
        assert value.shape == (6, 6)
        np.testing.assert_allclose(value, expected, rtol=1e-10, atol=1e-9 * abs(expected).max())


def test_modes_json_lists_ascending_modes_with_the_documented_keys(
        capsys: pytest.CaptureFixture) -> None:
    """Modes: undamped/damped lists with the listed keys, ascending, KED summing to 100 %."""
    document = run_json(capsys, 'modes', HYDRAULIC)
    assert document['schema'] == 'mount_analysis/modes/1'
    undamped_keys = {'frequency_hz', 'shape', 'ked_percent', 'dominant_dof', 'tra_alignment'}
    damped_keys = {'natural_frequency_hz', 'damped_frequency_hz', 'damping_ratio',
                   'shape_magnitude', 'shape_phase_deg', 'tra_alignment'}
    assert len(document['undamped']) == 6 and len(document['damped']) == 6
    for mode in document['undamped']:
        assert undamped_keys <= set(mode)
        assert len(mode['shape']) == 6 and len(mode['ked_percent']) == 6
        assert mode['dominant_dof'] in DOF_NAMES
        assert sum(mode['ked_percent']) == pytest.approx(100.0, abs=1e-6)
    for mode in document['damped']:
        assert damped_keys <= set(mode)
        assert len(mode['shape_magnitude']) == 6 and len(mode['shape_phase_deg']) == 6
        assert mode['damped_frequency_hz'] <= mode['natural_frequency_hz'] + 1e-12
    undamped_hz = [mode['frequency_hz'] for mode in document['undamped']]
    damped_hz = [mode['natural_frequency_hz'] for mode in document['damped']]
    assert undamped_hz == sorted(undamped_hz) and damped_hz == sorted(damped_hz)
    mass, stiffness, _ = reference_matrices(HYDRAULIC)
    expected_hz = np.sqrt(scipy.linalg.eigh(stiffness, mass, eigvals_only=True)) / (2 * np.pi)
    np.testing.assert_allclose(undamped_hz, expected_hz, rtol=1e-9)
    assert document['nonproportionality_index'] > 0.0


def test_tra_json_keys_and_normalised_direction(capsys: pytest.CaptureFixture) -> None:
    """TRA: the listed keys; q_TRA parallel to M^-1 T with q^T M q = 1."""
    document = run_json(capsys, 'tra', FOCALIZED)
    assert document['schema'] == 'mount_analysis/tra/1'
    keys = {'tra_direction', 'stiffness_residual', 'damping_residual', 'lambda_k', 'lambda_c',
            'tra_mode_index', 'tra_mode_alignment', 'frf_coupling_ratio', 'decoupled',
            'tolerance', 'damping_model'}
    assert keys <= set(document)
    mass, _, _ = reference_matrices(FOCALIZED)
    q = np.array(document['tra_direction'])
    assert q @ mass @ q == pytest.approx(1.0, rel=1e-12)
    expected = np.linalg.solve(mass, [0.0, 0.0, 0.0, 1.0, 0.0, 0.0])
    np.testing.assert_allclose(q, expected / np.sqrt(expected @ mass @ expected), atol=1e-12)


@pytest.mark.parametrize('path, decoupled', [(FOCALIZED, True), (HYDRAULIC, False),
                                             (DECOUPLED, True)])
def test_tra_of_the_focalized_configs(capsys: pytest.CaptureFixture, path: str,
                                      decoupled: bool) -> None:
    """The three focalized designs: decoupled, coupled (hydraulic mounts), decoupled."""
    document = run_json(capsys, 'tra', path)
    assert document['decoupled'] is decoupled
    assert document['stiffness_residual'] < document['tolerance']
    assert (document['damping_residual'] < document['tolerance']) is decoupled


def test_frf_json_agrees_with_a_direct_solve(capsys: pytest.CaptureFixture) -> None:
    """FRF: keys, shapes, the requested grid, and Q = (K - w^2 M + j w C)^-1 T."""
    document = run_json(capsys, 'frf', HYDRAULIC, '--f-min', '5', '--f-max', '60',
                        '--points', '23')
    assert document['schema'] == 'mount_analysis/frf/1'
    frequency = np.array(document['frequency_hz'])
    assert frequency.shape == (23,)
    assert frequency[0] == pytest.approx(5.0) and frequency[-1] == pytest.approx(60.0)
    real, imag = np.array(document['real']), np.array(document['imag'])
    assert real.shape == (23, 6) and imag.shape == (23, 6)
    assert sorted(document['mount_force_magnitude']) == MOUNTS
    for values in document['mount_force_magnitude'].values():
        assert np.array(values).shape == (23, 3)
    mass, stiffness, damping = reference_matrices(HYDRAULIC)
    index = 11
    omega = 2 * np.pi * frequency[index]
    expected = np.linalg.solve(stiffness - omega ** 2 * mass + 1j * omega * damping,
                               [0.0, 0.0, 0.0, 1.0, 0.0, 0.0])
    np.testing.assert_allclose(real[index] + 1j * imag[index], expected, rtol=1e-9,
                               atol=1e-12 * abs(expected).max())


def test_frf_grid_defaults_to_the_config_band(capsys: pytest.CaptureFixture) -> None:
    """Without --f-min/--f-max/--points the grid is analysis.band_hz and analysis.points."""
    params = load_parameters_file(HYDRAULIC)
    frequency = run_json(capsys, 'frf', HYDRAULIC)['frequency_hz']
    assert len(frequency) == params.get('analysis.points', 400)
    assert frequency[0] == pytest.approx(params['analysis.band_hz'][0])
    assert frequency[-1] == pytest.approx(params['analysis.band_hz'][1])


def test_impulse_json_is_the_exact_free_response(capsys: pytest.CaptureFixture) -> None:
    """Impulse: t and q; q(t) = expm(A t) [0; M^-1 T] for a 1 N m s impulse."""
    document = run_json(capsys, 'impulse', HYDRAULIC, '--duration', '0.2', '--dt', '0.002')
    assert document['schema'] == 'mount_analysis/impulse/1'
    t, q = np.array(document['t']), np.array(document['q'])
    assert t.shape == (101,) and q.shape == (101, 6)
    np.testing.assert_allclose(np.diff(t), 0.002, rtol=1e-9)
    mass, stiffness, damping = reference_matrices(HYDRAULIC)
    state_matrix = np.block([[np.zeros((6, 6)), np.eye(6)],
                             [-np.linalg.solve(mass, stiffness), -np.linalg.solve(mass, damping)]])
    initial = np.concatenate([np.zeros(6), np.linalg.solve(mass, [0, 0, 0, 1.0, 0, 0])])
    for k in (1, 17, 100):
        expected = scipy.linalg.expm(state_matrix * t[k]) @ initial
        np.testing.assert_allclose(q[k], expected[:6], atol=1e-9 * abs(q).max())


# -- text output ---------------------------------------------------------------------------


def test_text_outputs(capsys: pytest.CaptureFixture) -> None:
    """The readable forms name what they show and agree with the verdicts."""
    status, out, _ = run(capsys, 'modes', HYDRAULIC)
    assert status == 0 and 'Undamped modes' in out and 'Damped' in out and 'sigma' in out
    assert 'KED theta_x %' in out
    status, out, _ = run(capsys, 'tra', HYDRAULIC)
    assert status == 0 and 'COUPLED' in out and 'DECOUPLED' not in out
    status, out, _ = run(capsys, 'tra', DECOUPLED)
    assert status == 0 and 'DECOUPLED' in out
    status, out, _ = run(capsys, 'matrices', FOCALIZED)
    assert status == 0 and out.count('theta_z') >= 6
    status, out, _ = run(capsys, 'frf', FOCALIZED, '--points', '50')
    assert status == 0 and 'theta_x' in out and 'm4' in out
    status, out, _ = run(capsys, 'impulse', FOCALIZED, '--duration', '0.1')
    assert status == 0 and 'theta_x' in out


def test_tra_check_exit_status(capsys: pytest.CaptureFixture) -> None:
    """``tra --check`` exits 1 for a coupled design and 0 for a decoupled one."""
    assert run(capsys, 'tra', HYDRAULIC, '--check')[0] == 1
    assert run(capsys, 'tra', FOCALIZED, '--check')[0] == 0


def test_help_for_every_command(capsys: pytest.CaptureFixture) -> None:
    """``--help`` works for the tool and each command."""
    status, out, _ = run(capsys, '--help')
    assert status == 0
    for command in cli.COMMANDS:
        assert command.name in out
        status, sub_out, _ = run(capsys, command.name, '--help')
        assert status == 0 and ('CONFIG' in sub_out or 'SERVICE' in sub_out), command.name
        assert '----------' not in sub_out, f'{command.name}: a raw numpydoc docstring'


# -- plots and report ----------------------------------------------------------------------


def test_frf_and_impulse_plots_are_pngs(capsys: pytest.CaptureFixture, tmp_path: Path) -> None:
    """``--plot`` (with ``--compare``) writes real figures; --json output stays pure JSON."""
    frf_png, impulse_png = tmp_path / 'frf.png', tmp_path / 'impulse.png'
    status, out, err = run(capsys, 'frf', HYDRAULIC, '--compare', DECOUPLED, '--plot',
                           str(frf_png), '--points', '120', '--json')
    assert status == 0, err
    json.loads(out)
    assert_good_png(frf_png)
    status, out, err = run(capsys, 'impulse', FOCALIZED, '--plot', str(impulse_png),
                           '--duration', '0.3')
    assert status == 0, err
    assert str(impulse_png) in out
    assert_good_png(impulse_png)


def test_report_writes_markdown_html_and_figures(capsys: pytest.CaptureFixture,
                                                 tmp_path: Path) -> None:
    """``report`` writes report.md/html, four plots and six mode stills; names mounts, status."""
    out_dir = tmp_path / 'review'
    status, out, err = run(capsys, 'report', HYDRAULIC, '--out', str(out_dir),
                           '--points', '150', '--duration', '0.5')
    assert status == 0, err
    assert str(out_dir / 'report.md') in out
    images = ['frf.png', 'impulse.png', 'ked.png', 'mount_forces.png'] + [
        f'mode_{n}.png' for n in range(1, 7)]
    for name in images:
        assert_good_png(out_dir / name)
    markdown = (out_dir / 'report.md').read_text()
    for mount in MOUNTS:
        assert f'| {mount} |' in markdown
    assert 'COUPLED' in markdown and 'DECOUPLED' not in markdown
    assert '## Static load cases' in markdown and 'weight share (%)' in markdown
    for image in images:
        assert f']({image})' in markdown
    page = (out_dir / 'report.html').read_text()
    assert page.startswith('<!DOCTYPE html>') and page.count('<img src="data:image/png') == 10
    assert all(f'>{mount}<' in page for mount in MOUNTS)


# -- bad input -----------------------------------------------------------------------------


def _negative_stiffness(p: dict) -> None:
    p['mounts']['m1']['stiffness'][0] = -840000.0


def _missing_stiffness(p: dict) -> None:
    del p['mounts']['m2']['stiffness']


def _non_pd_inertia(p: dict) -> None:
    p['body']['inertia'] = [1.65, 2.43, 2.54, 3.0, 0.0, 0.0]


def _mount_without_parameters(p: dict) -> None:
    p['mount_names'] = MOUNTS + ['m5']


def _wrong_length(p: dict) -> None:
    p['mounts']['m3']['position'] = [0.3, -0.2]


def _nan(p: dict) -> None:
    p['body']['mass'] = float('nan')


BAD_CONFIGS = [
    (_negative_stiffness, 'mounts.m1.stiffness'),
    (_missing_stiffness, 'mounts.m2.stiffness'),
    (_non_pd_inertia, 'body.inertia'),
    (_mount_without_parameters, 'mounts.m5.'),
    (_wrong_length, 'mounts.m3.position'),
    (_nan, 'body.mass'),
]


def assert_one_line_error(status: int, err: str, names: str) -> None:
    """Check exit status 2 and exactly one ``mount-analysis: error:`` line naming ``names``."""
    assert status == 2
    assert 'Traceback' not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith('mount-analysis: error: ') and names in lines[0], lines[0]


@pytest.mark.parametrize('change, parameter', BAD_CONFIGS,
                         ids=[change.__name__.strip('_') for change, _ in BAD_CONFIGS])
def test_bad_config_gives_one_line_naming_the_parameter(
        capsys: pytest.CaptureFixture, tmp_path: Path, change: Any, parameter: str) -> None:
    """Every bad-input case exits 2 with one clear line naming the parameter, per command."""
    path = write_config(tmp_path, change)
    for argv in (['matrices', path, '--json'], ['modes', path], ['tra', path, '--json'],
                 ['frf', path, '--plot', str(tmp_path / 'f.png')], ['impulse', path],
                 ['report', path, '--out', str(tmp_path / 'r')]):
        status, out, err = run(capsys, *argv)
        assert out == ''
        assert_one_line_error(status, err, parameter)
    assert not (tmp_path / 'f.png').exists() and not (tmp_path / 'r').exists()


def test_nan_written_as_yaml_dot_nan(capsys: pytest.CaptureFixture, tmp_path: Path) -> None:
    """A literal ``.nan`` in the file is rejected with the parameter's name."""
    path = tmp_path / 'nan.yaml'
    path.write_text(Path(FOCALIZED).read_text().replace(
        'orientation_deg: [30.0, 0.0, 0.0]', 'orientation_deg: [.nan, 0.0, 0.0]', 1))
    status, _, err = run(capsys, 'modes', str(path))
    assert_one_line_error(status, err, 'mounts.m1.orientation_deg')


def test_missing_files_and_unwritable_outputs(capsys: pytest.CaptureFixture,
                                              tmp_path: Path) -> None:
    """A missing CONFIG or --compare file, an unwritable --plot or --out: one line, exit 2."""
    missing = str(tmp_path / 'nope.yaml')
    assert_one_line_error(*run(capsys, 'modes', missing)[::2], 'nope.yaml')
    assert_one_line_error(*run(capsys, 'frf', FOCALIZED, '--plot', str(tmp_path / 'p.png'),
                               '--compare', missing)[::2], 'nope.yaml')
    blocker = tmp_path / 'a_file'
    blocker.write_text('not a directory')
    assert_one_line_error(*run(capsys, 'report', FOCALIZED, '--out',
                               str(blocker / 'sub'))[::2], '--out')
    assert_one_line_error(*run(capsys, 'frf', FOCALIZED, '--plot',
                               str(blocker / 'x.png'))[::2], '--plot')


@pytest.mark.parametrize('argv, names', [
    (['frf', FOCALIZED, '--points', '1'], '--points'),
    (['frf', FOCALIZED, '--f-min', '40', '--f-max', '20'], '--f-min'),
    (['impulse', FOCALIZED, '--dt', '-0.1'], '--dt'),
    (['impulse', FOCALIZED, '--duration', '0.01', '--dt', '0.1'], '--dt'),
    (['wobble', FOCALIZED], 'wobble'),
    ([], 'COMMAND'),
])
def test_bad_options_give_one_line(capsys: pytest.CaptureFixture, argv: list[str],
                                   names: str) -> None:
    """Usage errors are one line too, naming the option."""
    assert_one_line_error(*run(capsys, *argv)[::2], names)


# -- the real entry point ------------------------------------------------------------------


def test_module_entry_point_runs_as_a_process() -> None:
    """``python -m mount_analysis.cli.main`` prints the JSON document and exits 0."""
    result = run_subprocess('tra', HYDRAULIC, '--json')
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)['decoupled'] is False


def test_module_entry_point_bad_input_has_no_traceback(tmp_path: Path) -> None:
    """In a real process, bad input exits 2 with one line and no traceback."""
    path = write_config(tmp_path, _negative_stiffness)
    result = run_subprocess('modes', path)
    assert result.stdout == ''
    assert_one_line_error(result.returncode, result.stderr, 'mounts.m1.stiffness')
