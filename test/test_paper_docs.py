"""The documents cite the paper, and their claims about the paper's tables hold."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]


def test_paper_is_cited_by_its_journal_reference() -> None:
    """README and the paper's pages cite J. Sound Vib. 313(3-5):841-857, 2008."""
    for name in ('README.md', 'docs/paper_data.md', 'docs/paper_reproduction.md'):
        text = ' '.join((REPO_ROOT / name).read_text().split())
        assert 'J. Sound Vib. 313(3-5):841-857, 2008' in text


def test_damper_focal_height_is_0_14995_m() -> None:
    """Table 4's C_N damper height: 0.101 * 24 sin30 cos30 / (25 sin^2 30 + cos^2 30)."""
    theta = np.radians(30.0)
    height = 0.101 * 24 * np.sin(theta) * np.cos(theta) / (
        25 * np.sin(theta) ** 2 + np.cos(theta) ** 2)
    assert round(height, 5) == 0.14995
    assert '0.14995 m' in (REPO_ROOT / 'docs/paper_data.md').read_text()


def test_table4_decouples_only_with_ka_along_the_third_column() -> None:
    """The evidence of docs/scripts/ka_column.py: one reading decouples, and it is ours."""
    spec = importlib.util.spec_from_file_location('ka_column',
                                                  REPO_ROOT / 'docs/scripts/ka_column.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    from mount_analysis.params import load_configuration
    from mount_analysis.tra import eigen_residual, tra_direction

    config = load_configuration(REPO_ROOT / module.CONFIG)
    matrices = config.system.design().matrices()
    direction = tra_direction(matrices.M, matrices.T)
    decoupled = []
    for column in range(3):
        for angle in range(3):
            for sign in (1.0, -1.0):
                k = module.stiffness(config, column, angle, sign)[None]
                if eigen_residual(matrices.M, k, direction)[0] < 0.01:
                    decoupled.append((column, angle, sign))
    assert decoupled == [(2, 0, 1.0)]
    ours = eigen_residual(matrices.M, matrices.K, direction)[0]
    assert ours == pytest.approx(eigen_residual(
        matrices.M, module.stiffness(config, 2, 0, 1.0)[None], direction)[0], rel=1e-9)
