"""The elastic torque roll axis (eTRA) beside the TRA: `tra` text/JSON and robustness."""

from __future__ import annotations

import json
from pathlib import Path

from mount_analysis.cli import main as cli
from mount_analysis.params import load_parameters_file
from mount_analysis.params import load_configuration
from mount_analysis.studies.statistics import robustness_document
from mount_analysis.studies.tolerance import make_plan, run_study
from mount_analysis.studies.tolerance import Tolerances
import numpy as np
import pytest
from reference_model import reference_matrices

CONFIG_DIR = Path(__file__).resolve().parents[1] / 'config'


def inertia_from_file(path: Path) -> np.ndarray:
    """Return J from ``body.inertia``."""
    ixx, iyy, izz, ixy, ixz, iyz = load_parameters_file(path)['body.inertia']
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def tra_json(capsys: pytest.CaptureFixture, path: Path) -> dict:
    """Run ``mount-analysis tra PATH --json`` and return the document."""
    assert cli.main(['tra', str(path), '--json']) == 0
    return json.loads(capsys.readouterr().out)


def angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """Angle between two vectors (deg)."""
    cosine = a @ b / (np.linalg.norm(a) * np.linalg.norm(b))
    return float(np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0))))


@pytest.mark.parametrize('stem', ['focalized', 'focalized_hydraulic', 'v6_diesel'])
def test_etra_is_the_rotation_of_the_static_twist(capsys: pytest.CaptureFixture,
                                                  stem: str) -> None:
    """The eTRA is the rotation part of K^-1 [0, 0, 0, t], solved here from an independent K."""
    path = CONFIG_DIR / f'{stem}.yaml'
    document = tra_json(capsys, path)
    torque = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0])
    deflection = np.linalg.solve(reference_matrices(path)[1], torque)
    np.testing.assert_allclose(document['static_deflection'], deflection, rtol=1e-9,
                               atol=1e-12 * np.abs(deflection).max())
    etra = deflection[3:] / np.linalg.norm(deflection[3:])
    np.testing.assert_allclose(document['etra_axis'], etra, atol=1e-9)
    tra = np.linalg.solve(inertia_from_file(path), torque[3:])
    np.testing.assert_allclose(document['tra_axis'], tra / np.linalg.norm(tra), atol=1e-12)
    assert document['tra_etra_angle_deg'] == pytest.approx(angle_deg(tra, etra), abs=1e-6)


def test_angle_is_zero_for_the_focalized_engine_and_clear_for_the_v6(
        capsys: pytest.CaptureFixture) -> None:
    """Focalized (residual 1.6e-3): below 0.5 deg; the coupled V6: clearly positive."""
    focalized = tra_json(capsys, CONFIG_DIR / 'focalized.yaml')
    assert focalized['stiffness_residual'] < 0.01
    assert focalized['tra_etra_angle_deg'] < 0.5
    v6 = tra_json(capsys, CONFIG_DIR / 'v6_diesel.yaml')
    assert not v6['decoupled']
    assert v6['tra_etra_angle_deg'] > 5.0


def test_angle_follows_a_spring_height_error(capsys: pytest.CaptureFixture,
                                             tmp_path: Path) -> None:
    """Mount 1 alone 20 mm low: the axes part, by the angle of the static twist."""
    text = (CONFIG_DIR / 'focalized.yaml').read_text().replace(
        '[0.318, -0.198, -0.094]', '[0.318, -0.198, -0.114]')
    path = tmp_path / 'low.yaml'
    path.write_text(text)
    document = tra_json(capsys, path)
    deflection = np.linalg.solve(reference_matrices(path)[1], [0.0, 0.0, 0.0, 1.0, 0.0, 0.0])
    assert document['tra_etra_angle_deg'] == pytest.approx(
        angle_deg(deflection[3:], np.array([1.0, 0.0, 0.0])), rel=1e-9)
    assert document['tra_etra_angle_deg'] > 0.5


def test_tra_text_reports_the_angle(capsys: pytest.CaptureFixture) -> None:
    """`tra` prints the eTRA and the angle."""
    assert cli.main(['tra', str(CONFIG_DIR / 'v6_diesel.yaml')]) == 0
    out = capsys.readouterr().out
    assert 'eTRA axis' in out and 'TRA-eTRA angle (deg)' in out


def test_robustness_reports_the_angle_statistics() -> None:
    """Robustness: the angle's statistics, the nominal value inside the range."""
    config = load_configuration(CONFIG_DIR / 'v6_diesel.yaml')
    plan = make_plan(config, Tolerances(0.1), 'monte_carlo', 64, seed=1)
    results = run_study(plan)
    stats = robustness_document(plan, results)['tra']['tra_etra_angle_deg']
    np.testing.assert_allclose(stats['max'], results.tra_etra_angle_deg.max())
    assert 5.0 < stats['min'] <= stats['mean'] <= stats['max'] < 90.0
