"""`mount-analysis sweep`: several designs in one batch, sigma relative to the sweep's largest."""

from __future__ import annotations

import json
from pathlib import Path

from mount_analysis.cli import main as cli
from mount_analysis.params import load_parameters_file
import numpy as np
import pytest
from reference_model import element

CONFIG_DIR = Path(__file__).resolve().parents[1] / 'config'
FOCALIZED = str(CONFIG_DIR / 'focalized.yaml')


def sigma_of_file(path: str, scaled_mount: str, factor: float) -> float:
    """Eq. (31) from an independent assembly, with one mount's damping times ``factor``."""
    params = load_parameters_file(path)
    ixx, iyy, izz, ixy, ixz, iyz = params['body.inertia']
    mass = np.zeros((6, 6))
    mass[:3, :3] = params['body.mass'] * np.eye(3)
    mass[3:, 3:] = [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]
    stiffness, damping = np.zeros((6, 6)), np.zeros((6, 6))
    for name in params['mount_names']:
        position = np.array(params[f'mounts.{name}.position'])
        angles = np.array(params[f'mounts.{name}.orientation_deg'])
        stiffness += element(params[f'mounts.{name}.stiffness'], angles, position)
        rates = np.array(params[f'mounts.{name}.damping']) * (
            factor if name == scaled_mount else 1.0)
        damping += element(rates, angles, position)
    inverse = np.linalg.inv(mass)
    return float(np.abs(damping @ inverse @ stiffness - stiffness @ inverse @ damping).sum())


def sweep_json(capsys: pytest.CaptureFixture, *argv: str) -> dict:
    """Run ``sweep ... --json``; return the document."""
    status = cli.main(['sweep', *argv, '--json'])
    captured = capsys.readouterr()
    assert status == 0, captured.err
    return json.loads(captured.out)


def test_one_mounts_damping_times_1_3_10_gives_sigma_0_r_1(
        capsys: pytest.CaptureFixture) -> None:
    """The paper's Fig. 9 study: sigma relative to the largest is 0, r, 1."""
    document = sweep_json(capsys, FOCALIZED, '--vary', 'mounts.m1.damping_scale=1,3,10')
    relative = [d['nonproportionality_index_relative'] for d in document['designs']]
    sigma = [sigma_of_file(FOCALIZED, 'm1', factor) for factor in (1.0, 3.0, 10.0)]
    r = sigma[1] / sigma[2]
    assert relative[0] == pytest.approx(0.0, abs=1e-12)
    assert relative[1] == pytest.approx(r, rel=1e-9)
    assert relative[2] == 1.0
    # C = C_p + (s - 1) C_1 with C_p proportional: E grows as s - 1, so r = 2 / 9.
    assert r == pytest.approx(2.0 / 9.0, rel=1e-6)
    np.testing.assert_allclose([d['nonproportionality_index'] for d in document['designs']],
                               sigma, rtol=1e-9, atol=1e-6 * sigma[2])


def test_batched_sweep_of_configs_equals_each_config_alone(
        capsys: pytest.CaptureFixture) -> None:
    """A sweep of three files gives each file's own modes and TRA residuals."""
    stems = ['focalized', 'focalized_hydraulic', 'focalized_decoupled']
    document = sweep_json(capsys, *[str(CONFIG_DIR / f'{s}.yaml') for s in stems])
    assert [d['label'] for d in document['designs']] == stems
    for design, stem in zip(document['designs'], stems):
        assert cli.main(['tra', str(CONFIG_DIR / f'{stem}.yaml'), '--json']) == 0
        tra = json.loads(capsys.readouterr().out)
        assert design['stiffness_residual'] == pytest.approx(tra['stiffness_residual'],
                                                             rel=1e-9)
        assert design['damping_residual'] == pytest.approx(tra['damping_residual'], rel=1e-9)
        assert design['decoupled'] is tra['decoupled']


def test_sweep_overlays_the_designs(capsys: pytest.CaptureFixture, tmp_path: Path) -> None:
    """--plot and --impulse-plot write the six-panel figures; the text has one row a design."""
    frf, impulse = tmp_path / 'frf.png', tmp_path / 'impulse.png'
    assert cli.main(['sweep', FOCALIZED, '--vary', 'mounts.m1.damping_scale=1,3,10',
                     '--plot', str(frf), '--impulse-plot', str(impulse),
                     '--duration', '0.2']) == 0
    out = capsys.readouterr().out
    assert frf.stat().st_size > 0 and impulse.stat().st_size > 0
    assert out.count('m1.damping_scale=') == 3


@pytest.mark.parametrize('argv', [
    [FOCALIZED, '--vary', 'mounts.m1.damping_scale=1,3', 'mounts.m2.damping_scale=1,2,3'],
    [FOCALIZED, FOCALIZED, '--vary', 'mounts.m1.damping_scale=1,3'],
    [FOCALIZED],
    [FOCALIZED, '--vary', 'mounts.m9.damping_scale=1,3'],
    [FOCALIZED, '--vary', 'mounts.m1.damping_scale=1,x'],
])
def test_bad_sweeps_are_bad_input(capsys: pytest.CaptureFixture, argv: list[str]) -> None:
    """Unequal lists, --vary with several files, nothing to sweep, unknown names: exit 2."""
    assert cli.main(['sweep', *argv]) == 2
    assert 'error' in capsys.readouterr().err
