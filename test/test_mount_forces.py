"""
Tests of the forces each mount puts into the chassis along its own axes p, q, r.

References are independent of the package: the strain-energy element matrices of
``reference_model``, each branch's K*(w) written out from its series spring and damper (or
fluid column), a direct complex solve, the matrix exponential of the state matrix, and
Theta_i^T of Eq. (4) to turn each body-frame force into the mount's axes.
"""

import json
from pathlib import Path
from typing import Any

from mount_analysis.cli import main as cli
from mount_analysis.model import rotation_matrix
from mount_analysis.params import load_parameters_file
import numpy as np
import pytest
from reference_model import element, mount_matrices, reference_matrices
import scipy.linalg

REPO_ROOT = Path(__file__).resolve().parents[1]
CONFIGS = sorted((REPO_ROOT / 'config').glob('*.yaml'))
PNG_MAGIC = b'\x89PNG\r\n\x1a\n'


def run_json(capsys: pytest.CaptureFixture, *argv: str) -> dict[str, Any]:
    """Run a ``--json`` command in-process; return the parsed document."""
    status = cli.main([*argv, '--json'])
    captured = capsys.readouterr()
    assert status == 0, captured.err
    return json.loads(captured.out)


@pytest.mark.parametrize('path', CONFIGS, ids=lambda p: p.stem)
def test_frf_local_forces_are_theta_transpose_times_the_mount_force(
        capsys: pytest.CaptureFixture, path: Path) -> None:
    """``mount_force_local`` equals Theta_i^T F_i(w), F_i from the independent solve."""
    params = load_parameters_file(path)
    mass, _, _ = reference_matrices(path)
    torque_axis = np.asarray(params.get('excitation.torque_axis', [1.0, 0.0, 0.0]))
    torque = np.concatenate([np.zeros(3), torque_axis / np.linalg.norm(torque_axis)])
    document = run_json(capsys, 'frf', str(path), '--f-min', '2', '--f-max', '60',
                        '--points', '7')
    for index, frequency in enumerate(document['frequency_hz']):
        omega = 2.0 * np.pi * frequency
        mounts = mount_matrices(params, omega)
        response = np.linalg.solve(sum(mounts.values()) - omega ** 2 * mass, torque)
        for name, matrix in mounts.items():
            angles = params.get(f'mounts.{name}.orientation_deg', [0.0] * 3)
            local = rotation_matrix(angles).T @ (matrix @ response)[:3]
            entry = document['mount_force_local'][name]
            got = np.asarray(entry['real'][index]) + 1j * np.asarray(entry['imag'][index])
            scale = np.abs(local).max()
            np.testing.assert_allclose(got, local, rtol=1e-9, atol=1e-10 * scale)
            np.testing.assert_allclose(entry['magnitude'][index], np.abs(local), rtol=1e-9,
                                       atol=1e-10 * scale)


def test_impulse_local_forces_follow_the_matrix_exponential(
        capsys: pytest.CaptureFixture) -> None:
    """The impulse's local forces are Theta_i^T (K_i q + C_i dq/dt) of expm(A t) x0."""
    path = REPO_ROOT / 'config' / 'v6_diesel.yaml'
    params = load_parameters_file(path)
    mass, stiffness, damping = reference_matrices(path)
    document = run_json(capsys, 'impulse', str(path), '--duration', '0.2', '--dt', '0.01')
    inverse = np.linalg.inv(mass)
    system = np.block([[np.zeros((6, 6)), np.eye(6)],
                       [-inverse @ stiffness, -inverse @ damping]])
    start = np.concatenate([np.zeros(6), inverse @ np.array([0, 0, 0, 1.0, 0, 0])])
    for index, t in enumerate(document['t']):
        state = scipy.linalg.expm(system * t) @ start
        for name in params['mount_names']:
            position = np.asarray(params[f'mounts.{name}.position'])
            angles = np.asarray(params[f'mounts.{name}.orientation_deg'])
            force = (element(params[f'mounts.{name}.stiffness'], angles, position) @ state[:6]
                     + element(params[f'mounts.{name}.damping'], angles, position)
                     @ state[6:])[:3]
            expected = rotation_matrix(angles).T @ force
            np.testing.assert_allclose(document['mount_force_local'][name]['value'][index],
                                       expected, rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize('command, extra', [
    ('frf', ['--points', '50']), ('impulse', ['--duration', '0.1'])])
def test_mount_plot_is_written(capsys: pytest.CaptureFixture, tmp_path: Path, command: str,
                               extra: list[str]) -> None:
    """``--mount-plot`` writes the per-mount figure and says where."""
    plot = tmp_path / 'mounts.png'
    path = str(REPO_ROOT / 'config' / 'v6_diesel.yaml')
    assert cli.main([command, path, *extra, '--mount-plot', str(plot)]) == 0
    assert f'mount force plot written to {plot}' in capsys.readouterr().out
    assert plot.read_bytes()[:8] == PNG_MAGIC
