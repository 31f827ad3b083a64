"""
What the ``mount-analysis`` command loads: no plotting or progress library unless it draws.

(scipy.optimize is counted too: the design solvers are imported by ``decouple`` and
``identify`` only.)

Each check runs the command in a fresh interpreter and lists the optional modules in
``sys.modules`` afterwards; a missing optional module is simulated by a ``None`` entry in
``sys.modules`` (which makes its import fail as if it were not installed).
"""

from __future__ import annotations

import json
from pathlib import Path
import subprocess
import sys

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
CONFIG = REPO_ROOT / 'config' / 'focalized.yaml'
# Optional libraries, and scipy.optimize: only the design commands' solvers need it.
OPTIONAL = ('matplotlib', 'tqdm', 'dask', 'distributed', 'rclpy', 'scipy.optimize')
TIMEOUT_S = 120
PROBE = '''
import json, sys
for name in json.loads(sys.argv[1]):
    sys.modules[name] = None
from mount_analysis.cli.main import main
try:
    status = main(sys.argv[3:])
except SystemExit as exit_request:
    status = exit_request.code
loaded = [name for name in json.loads(sys.argv[2]) if sys.modules.get(name) is not None]
print('LOADED ' + json.dumps(loaded))
sys.exit(status)
'''


def run_cli(*args: str, block: tuple[str, ...] = ()) -> tuple[int, list[str], str]:
    """Run ``mount-analysis ARGS``; return the status, the optional modules loaded, stderr."""
    proc = subprocess.run(
        [sys.executable, '-c', PROBE, json.dumps(list(block)), json.dumps(OPTIONAL), *args],
        capture_output=True, text=True, timeout=TIMEOUT_S, cwd=REPO_ROOT)
    marker = [line for line in proc.stdout.splitlines() if line.startswith('LOADED ')]
    assert marker, proc.stdout + proc.stderr
    return proc.returncode, json.loads(marker[-1][len('LOADED '):]), proc.stderr


@pytest.mark.parametrize('args', [('--help',), ('tra', str(CONFIG)), ('modes', str(CONFIG))])
def test_commands_that_do_not_draw_load_no_optional_module(args: tuple[str, ...]) -> None:
    """``--help``, ``tra`` and ``modes`` import no plotting, progress, dask, ROS or solver."""
    status, loaded, stderr = run_cli(*args)
    assert status == 0, stderr
    assert loaded == []


def test_a_plot_loads_matplotlib(tmp_path: Path) -> None:
    """The check above can fail: ``frf --plot`` does load matplotlib."""
    status, loaded, stderr = run_cli('frf', str(CONFIG), '--plot', str(tmp_path / 'f.png'))
    assert status == 0, stderr
    assert 'matplotlib' in loaded


@pytest.mark.parametrize('args', [('frf', str(CONFIG), '--plot', 'PLOT'),
                                  ('impulse', str(CONFIG), '--plot', 'PLOT'),
                                  ('robustness', str(CONFIG), '--tolerance', '0.1', '--corners',
                                   '--per-mount', '--quiet', '--plot', 'PLOT')])
def test_missing_matplotlib_is_one_line_saying_what_to_install(
        args: tuple[str, ...], tmp_path: Path) -> None:
    """Without matplotlib a plotting command exits 2 with one line, no traceback."""
    args = tuple(str(tmp_path / 'p.png') if a == 'PLOT' else a for a in args)
    status, _, stderr = run_cli(*args, block=('matplotlib',))
    assert status == 2
    assert stderr.strip().splitlines() == [
        f'mount-analysis: error: {args[0]} needs matplotlib, which is not installed: '
        'pip install matplotlib']
