"""The paper's Table 3 view of the modes: |entries| in mm and deg over the dominant one."""

from __future__ import annotations

import json
from pathlib import Path

from mount_analysis.cli import main as cli
from mount_analysis.output.tables import table3_entries, table3_table
import numpy as np
import pytest

CONFIG_DIR = Path(__file__).resolve().parents[1] / 'config'
# The focalized engine is mirror-symmetric in x (mounts at x = +-318 mm) and in y (mounts at
# y = +-198 mm with opposite inclinations). Under the x-mirror, x, theta_y and theta_z change
# sign; under the y-mirror, y, theta_x and theta_z do. A mode belongs to one class of both.
SYMMETRY_CLASSES = ({2}, {1, 3}, {0, 4}, {5})


def modes_json(capsys: pytest.CaptureFixture, stem: str) -> dict:
    """Return the modes document of a config."""
    assert cli.main(['modes', str(CONFIG_DIR / f'{stem}.yaml'), '--json']) == 0
    return json.loads(capsys.readouterr().out)


def test_entries_are_in_mm_and_degrees_over_the_largest() -> None:
    """1 mm and 2 deg (as m and rad) become 0.5 and 1; a complex phase does not matter."""
    shape = np.array([1e-3, 0.0, 0.0, np.radians(2.0), 0.0, 0.0]) * np.exp(0.7j)
    np.testing.assert_allclose(table3_entries(shape), [0.5, 0, 0, 1, 0, 0], atol=1e-15)


@pytest.mark.parametrize('stem', ['focalized', 'focalized_decoupled'])
def test_focalized_modes_have_zeros_where_symmetry_says(capsys: pytest.CaptureFixture,
                                                        stem: str) -> None:
    """Every entry outside the symmetry class of a mode's dominant entry is zero."""
    document = modes_json(capsys, stem)
    shapes = [mode['shape'] for mode in document['undamped']]
    if stem == 'focalized':  # dampers as springs: the x-mirror holds for C too
        shapes += [mode['shape_magnitude'] for mode in document['damped']]
    for shape in shapes:
        entries = table3_entries(shape)
        dominant = int(np.argmax(entries))
        group = next(c for c in SYMMETRY_CLASSES if dominant in c)
        others = [entries[j] for j in range(6) if j not in group]
        assert max(others) < 1e-9
        assert entries[dominant] == 1.0


def test_roll_mode_of_the_decoupled_design_is_pure_roll_to_two_digits(
        capsys: pytest.CaptureFixture) -> None:
    """The C_N design: the complex roll mode prints as theta_x 1 and zeros (like Table 3)."""
    document = modes_json(capsys, 'focalized_decoupled')
    rows = table3_table(document, 'damped').rows
    columns = list(zip(*[row[1:] for row in rows[:6]]))
    roll = [c for c in columns if c[3] == '1.00']
    assert len(roll) == 1
    assert all(float(value) <= 0.01 for j, value in enumerate(roll[0]) if j != 3)


def test_modal_damping_ratio_equals_the_complex_one_for_proportional_damping(
        capsys: pytest.CaptureFixture) -> None:
    """Focalized: C and K from the same mounts with c/k constant per direction pattern."""
    document = modes_json(capsys, 'focalized')
    real = [mode['modal_damping_ratio'] for mode in document['undamped']]
    complex_ = [mode['damping_ratio'] for mode in document['damped']]
    np.testing.assert_allclose(real, complex_, rtol=1e-6)


def test_modes_text_and_report_show_the_view(capsys: pytest.CaptureFixture,
                                             tmp_path: Path) -> None:
    """`modes` prints both views; `report` includes the complex one."""
    assert cli.main(['modes', str(CONFIG_DIR / 'focalized_hydraulic.yaml')]) == 0
    out = capsys.readouterr().out
    assert "Table 3" in out and '|theta_x| (deg)' in out
    assert cli.main(['report', str(CONFIG_DIR / 'focalized.yaml'), '--out',
                     str(tmp_path), '--duration', '0.1']) == 0
    assert 'theta_x\\| (deg)' in (tmp_path / 'report.md').read_text()
