"""The paper's V6 study configs: verdicts as docs/paper_reproduction.md states them; Table 2."""

from __future__ import annotations

import json
from pathlib import Path
import re
import subprocess
import sys

from mount_analysis.cli import main as cli
from mount_analysis.params import load_parameters_file
from mount_analysis.output.tables import table3_entries
import numpy as np
import pytest
from reference_model import reference_matrices
import scipy.linalg

CONFIG_DIR = Path(__file__).resolve().parents[1] / 'config'
TABLE2_UNDAMPED_HZ = [4.47, 5.97, 7.48, 9.87, 12.27, 16.45]
TABLE2_DAMPED_HZ = [4.43, 5.83, 7.13, 9.00, 10.79, 12.49]
# docs/paper_reproduction.md, "Example configurations": file -> decoupled?
VERDICTS = {'v6_diesel': False, 'v6_decoupled': False, 'v6_decoupled_hydraulic': False,
            'v6_decoupled_cn': False}


def json_of(capsys: pytest.CaptureFixture, *argv: str) -> dict:
    """Run a --json command; return its document."""
    assert cli.main([*argv, '--json']) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize('stem, decoupled', sorted(VERDICTS.items()))
def test_v6_configs_give_their_readme_verdicts(capsys: pytest.CaptureFixture, stem: str,
                                               decoupled: bool) -> None:
    """Each V6 config's TRA verdict is the one its row in docs/paper_reproduction.md states."""
    path = CONFIG_DIR / f'{stem}.yaml'
    assert json_of(capsys, 'tra', str(path))['decoupled'] is decoupled
    assert cli.main(['tra', str(path), '--check']) == (0 if decoupled else 1)
    capsys.readouterr()


def test_reconstructed_body_reproduces_table_2(capsys: pytest.CaptureFixture) -> None:
    """Undamped column within 1 % (independent eigen-solve); damped Im(lambda)/2pi within 1 %."""
    path = CONFIG_DIR / 'v6_diesel.yaml'
    mass, stiffness, _ = reference_matrices(path)
    undamped_hz = np.sqrt(scipy.linalg.eigh(stiffness, mass, eigvals_only=True)) / (2 * np.pi)
    np.testing.assert_allclose(undamped_hz, TABLE2_UNDAMPED_HZ, rtol=0.01)
    modes = json_of(capsys, 'modes', str(path))
    damped_hz = [mode['damped_frequency_hz'] for mode in modes['damped']]
    np.testing.assert_allclose(damped_hz, TABLE2_DAMPED_HZ, rtol=0.01)


def test_table5_cp_design_with_the_reconstructed_body(capsys: pytest.CaptureFixture) -> None:
    """
    Table 5 C_p: proportional damping (sigma 0), far less coupled than the original V6.

    The bounce mode is pure z as in Table 3 (entries below 0.01); the stiffness residual stays
    at about 0.15 (the paper's tables cannot all hold: docs/paper_data.md section 5).
    """
    decoupled = CONFIG_DIR / 'v6_decoupled.yaml'
    tra = json_of(capsys, 'tra', str(decoupled))
    original = json_of(capsys, 'tra', str(CONFIG_DIR / 'v6_diesel.yaml'))
    assert 0.1 < tra['stiffness_residual'] < 0.2 < original['stiffness_residual']
    modes = json_of(capsys, 'modes', str(decoupled))
    assert modes['nonproportionality_index_normalised'] < 1e-9
    entries = [table3_entries(mode['shape']) for mode in modes['undamped']]
    bounce = max(entries, key=lambda e: e[2] - max(np.delete(e, 2)))
    assert bounce[2] == 1.0 and max(np.delete(bounce, 2)) < 0.01


def test_sigma_of_the_highly_damped_designs_in_the_papers_normalisation(
        capsys: pytest.CaptureFixture) -> None:
    """Sigma over that of mount 1's damping x10 (Fig. 9's largest): 1.0 and 1.1."""
    fig9 = json_of(capsys, 'sweep', str(CONFIG_DIR / 'v6_decoupled.yaml'), '--vary',
                   'mounts.m1.damping_scale=1,3,10')
    largest = fig9['designs'][2]['nonproportionality_index']
    for stem, expected in (('v6_decoupled_hydraulic', 1.0), ('v6_decoupled_cn', 1.1)):
        sigma = json_of(capsys, 'modes', str(CONFIG_DIR / f'{stem}.yaml'))[
            'nonproportionality_index']
        assert sigma / largest == pytest.approx(expected, rel=1e-3)


def residual(matrix: np.ndarray, mass: np.ndarray, direction: np.ndarray) -> float:
    """Return the sine between M^-1/2 X q and M^1/2 q (independent of the package)."""
    root = np.real(scipy.linalg.sqrtm(mass))
    image = np.linalg.solve(root, matrix @ direction)
    target = root @ direction
    cosine = abs(image @ target) / (np.linalg.norm(image) * np.linalg.norm(target))
    return float(np.sqrt(max(0.0, 1.0 - cosine ** 2)))


def test_cn_dampers_satisfy_eq_30b_and_the_springs_stay_coupled() -> None:
    """Table 5 C_N: the dampers meet Eq. (30b) (below 0.01); Eq. (30a) stays at 0.15."""
    path = CONFIG_DIR / 'v6_decoupled_cn.yaml'
    mass, stiffness, damping = reference_matrices(path)
    direction = np.linalg.solve(mass, np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0]))
    assert residual(damping, mass, direction) < 1e-4
    assert 0.1 < residual(stiffness, mass, direction) < 0.2


def test_cn_rates_are_those_the_derivation_script_prints() -> None:
    """docs/scripts/v6_cn_damping.py prints the damping rates the config holds."""
    script = CONFIG_DIR.parent / 'docs' / 'scripts' / 'v6_cn_damping.py'
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          timeout=120, check=True, cwd=CONFIG_DIR.parent)
    printed = dict(re.findall(r'(m\d): damping: (\[[^\]]*\])', done.stdout))
    params = load_parameters_file(CONFIG_DIR / 'v6_decoupled_cn.yaml')
    assert sorted(printed) == ['m1', 'm2', 'm3', 'm4']
    for name, text in printed.items():
        np.testing.assert_allclose(params[f'mounts.{name}.damping'], json.loads(text),
                                   rtol=1e-5)
