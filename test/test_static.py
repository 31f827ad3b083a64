"""
Tests of the static load cases (``mount-analysis static``) and of the eTRA's static screw.

Every figure is checked against an independent computation: K from the strain-energy
assembly of ``reference_model`` and a direct solve, each spring's deflection from the body
point's displacement u + theta x r, Hooke's law in the mount's own axes, and the screw axis
as the locus of points that move along the rotation axis (found by least squares).
"""

import json
from pathlib import Path
from typing import Any

from mount_analysis.cli import main as cli
from mount_analysis.model import rotation_matrix
from mount_analysis.params import load_parameters_file
import numpy as np
import pytest
from reference_model import reference_matrices

REPO_ROOT = Path(__file__).resolve().parents[1]
CONFIGS = sorted((REPO_ROOT / 'config').glob('*.yaml'))
V6 = str(REPO_ROOT / 'config' / 'v6_diesel.yaml')


def run_json(capsys: pytest.CaptureFixture, *argv: str) -> dict[str, Any]:
    """Run a ``--json`` command in-process; return the parsed document."""
    status = cli.main([*argv, '--json'])
    captured = capsys.readouterr()
    assert status == 0, captured.err
    return json.loads(captured.out)


def unit_torque(params: dict[str, Any]) -> np.ndarray:
    """Return [0, 0, 0, a] for the file's torque axis a (normalised)."""
    axis = np.asarray(params.get('excitation.torque_axis', [1.0, 0.0, 0.0]), dtype=float)
    return np.concatenate([np.zeros(3), axis / np.linalg.norm(axis)])


@pytest.mark.parametrize('path', CONFIGS, ids=lambda p: p.stem)
def test_static_displacement_is_the_solve_of_k_and_the_load(
        capsys: pytest.CaptureFixture, path: Path) -> None:
    """Every case's displacement is K^-1 f of the independent K to 1e-9 (relative)."""
    params = load_parameters_file(path)
    _, stiffness, _ = reference_matrices(path)
    gravity = np.array([0.3, -0.4, -9.81])
    document = run_json(capsys, 'static', str(path), '--torque', '150', '-40',
                        '--gravity', *map(str, gravity))
    assert document['schema'] == 'mount_analysis/static/1'
    weight = np.concatenate([params['body.mass'] * gravity, np.zeros(3)])
    loads = [('gravity', weight), ('torque_+150', 150.0 * unit_torque(params)),
             ('torque_-40', -40.0 * unit_torque(params))]
    assert [case['name'] for case in document['load_cases']] == [name for name, _ in loads]
    for case, (_, load) in zip(document['load_cases'], loads):
        expected = np.linalg.solve(stiffness, load)
        np.testing.assert_allclose(case['load'], load, rtol=1e-12, atol=1e-12)
        error = np.linalg.norm(np.asarray(case['displacement']) - expected)
        assert error <= 1e-9 * np.linalg.norm(expected)


@pytest.mark.parametrize('path', CONFIGS, ids=lambda p: p.stem)
def test_mount_forces_balance_the_weight_and_follow_hookes_law(
        capsys: pytest.CaptureFixture, path: Path) -> None:
    """The vertical mount forces sum to the weight; each force is k times its deflection."""
    params = load_parameters_file(path)
    document = run_json(capsys, 'static', str(path))
    gravity_case = document['load_cases'][0]
    assert gravity_case['name'] == 'gravity'
    weight = params['body.mass'] * 9.81
    mounts = gravity_case['mounts']
    vertical = sum(mount['force_body'][2] for mount in mounts.values())
    assert abs(vertical + weight) <= 1e-9 * weight
    assert abs(sum(mount['weight_share'] for mount in mounts.values()) - 1.0) <= 1e-9
    for case in document['load_cases']:
        u, theta = np.split(np.asarray(case['displacement']), 2)
        for name, mount in case['mounts'].items():
            axes = rotation_matrix(params.get(f'mounts.{name}.orientation_deg', [0.0] * 3))
            position = np.asarray(params[f'mounts.{name}.position'])
            deflection = axes.T @ (u + np.cross(theta, position))
            np.testing.assert_allclose(mount['deflection_local'], deflection, rtol=1e-9,
                                       atol=1e-12 * np.abs(deflection).max())
            k_a, k_b, k_c = params[f'mounts.{name}.stiffness']
            hooke = np.array([k_b, k_c, k_a]) * deflection
            np.testing.assert_allclose(mount['force_local'], hooke, rtol=1e-9,
                                       atol=1e-9 * np.abs(hooke).max())
            np.testing.assert_allclose(axes @ np.asarray(mount['force_local']),
                                       mount['force_body'], rtol=1e-9,
                                       atol=1e-9 * np.abs(hooke).max())


def test_v6_diesel_static_figures(capsys: pytest.CaptureFixture) -> None:
    """Mount 3 carries 748 of 1634 N, the CG sags 1.67 mm; 1000 N m: 0.87 deg, 3.7 mm."""
    document = run_json(capsys, 'static', V6, '--torque', '1000')
    gravity, torque = document['load_cases']
    assert document['weight_n'] == pytest.approx(1634.0, abs=0.5)
    assert -gravity['mounts']['m3']['force_body'][2] == pytest.approx(748.0, abs=0.5)
    assert gravity['mounts']['m3']['weight_share'] == pytest.approx(748.0 / 1634.0, abs=5e-4)
    assert -1e3 * gravity['displacement'][2] == pytest.approx(1.67, abs=0.005)
    assert np.degrees(torque['displacement'][3]) == pytest.approx(0.87, abs=0.005)
    assert -1e3 * torque['displacement'][1] == pytest.approx(3.7, abs=0.05)


def independent_screw(twist: np.ndarray) -> tuple[np.ndarray, float]:
    """
    Return the screw axis point nearest the CG and the pitch of a twist, by least squares.

    The axis is where a body point moves along the rotation: (I - n n^T)(u + theta x r) = 0,
    with r . n = 0 for the point nearest the origin; the pitch is that point's slide along
    n per radian.
    """
    u, theta = twist[:3], twist[3:]
    n = theta / np.linalg.norm(theta)
    across = np.eye(3) - np.outer(n, n)
    cross = np.array([np.cross(theta, e) for e in np.eye(3)]).T  # r -> theta x r
    matrix = np.vstack([across @ cross, n[None]])
    rhs = np.concatenate([-(across @ u), [0.0]])
    point = np.linalg.lstsq(matrix, rhs, rcond=None)[0]
    slide = u + np.cross(theta, point)
    return point, float(slide @ n) / np.linalg.norm(theta)


@pytest.mark.parametrize('path', CONFIGS, ids=lambda p: p.stem)
def test_etra_screw_is_the_independent_screw_of_k_inverse_t(
        capsys: pytest.CaptureFixture, path: Path) -> None:
    """
    The screw in ``static`` and ``tra`` equals the least-squares screw of its static twist.

    ``static`` solves with the springs' static K (here the independent assembly); ``tra``
    reports the screw of its ``static_deflection`` (K at ``analysis.evaluation_hz`` for
    frequency-dependent mounts, the static K otherwise).
    """
    params = load_parameters_file(path)
    _, stiffness, _ = reference_matrices(path)
    static_twist = np.linalg.solve(stiffness, unit_torque(params))
    tra = run_json(capsys, 'tra', str(path))
    if not params.get('analysis.evaluation_hz'):
        np.testing.assert_allclose(tra['static_deflection'], static_twist, rtol=1e-9,
                                   atol=1e-12 * np.abs(static_twist).max())
    for twist, screw in ((static_twist, run_json(capsys, 'static', str(path))['etra_screw']),
                         (np.asarray(tra['static_deflection']), tra['etra_screw'])):
        point, pitch = independent_screw(twist)
        scale = max(np.linalg.norm(point), abs(pitch))
        np.testing.assert_allclose(screw['point'], point, atol=1e-9 * scale)
        assert screw['distance_m'] == pytest.approx(np.linalg.norm(point), abs=1e-9 * scale)
        assert screw['pitch_m_per_rad'] == pytest.approx(pitch, abs=1e-9 * scale)
        np.testing.assert_allclose(screw['direction'], twist[3:] / np.linalg.norm(twist[3:]),
                                   atol=1e-9)


def test_v6_diesel_screw_figures(capsys: pytest.CaptureFixture) -> None:
    """The V6's static screw axis passes 252 mm from the CG with a pitch of 28.9 mm/rad."""
    screw = run_json(capsys, 'tra', V6)['etra_screw']
    assert 1e3 * screw['distance_m'] == pytest.approx(252.0, abs=0.5)
    assert 1e3 * screw['pitch_m_per_rad'] == pytest.approx(28.9, abs=0.05)


def test_static_text_shows_every_mount_and_the_screw(capsys: pytest.CaptureFixture) -> None:
    """The text output has a table per case, the sum check and the screw."""
    assert cli.main(['static', V6, '--torque', '1000']) == 0
    out = capsys.readouterr().out
    assert 'gravity: CG translation' in out and 'torque_+1000: CG translation' in out
    assert out.count('\n  m3 ') == 2
    assert 'eTRA screw distance (mm)' in out and '252' in out


@pytest.mark.parametrize('argv, message', [
    (['--gravity', '0', '0', '0'], '--gravity: must not be the zero vector'),
    (['--gravity', '0', '0'], '--gravity'),
    (['--torque', 'x'], '--torque'),
])
def test_static_bad_input_is_one_error_line(capsys: pytest.CaptureFixture, argv: list[str],
                                            message: str) -> None:
    """Bad options exit with status 2 and one ``error:`` line naming the option."""
    assert cli.main(['static', V6, *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'error:' in err[0] and message in err[0]


def test_static_parameters_are_checked(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """static.gravity of zero is refused naming the parameter; static.torques sets the cases."""
    text = (REPO_ROOT / 'config' / 'focalized.yaml').read_text(encoding='utf-8')
    bad = tmp_path / 'bad.yaml'
    bad.write_text(text + '    static:\n      gravity: [0.0, 0.0, 0.0]\n', encoding='utf-8')
    assert cli.main(['static', str(bad)]) == 2
    assert 'static.gravity' in capsys.readouterr().err
    good = tmp_path / 'good.yaml'
    good.write_text(text + '    static:\n      torques: [10.0]\n', encoding='utf-8')
    names = [case['name'] for case in run_json(capsys, 'static', str(good))['load_cases']]
    assert names == ['gravity', 'torque_+10']
