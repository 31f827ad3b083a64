"""Check the whole repository against the ROS 2 (ament) flake8 rules."""

from pathlib import Path

from ament_flake8.main import main_with_errors
import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]

# Build and install trees (colcon's, and the build/ of an editable pip install) hold copies of
# the sources; ament_flake8 itself already skips every directory starting with '.' or '_'
# (.venv, .git, __pycache__).
GENERATED_DIRS = ['build', 'install', 'log']


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8(monkeypatch: pytest.MonkeyPatch) -> None:
    """Run ament_flake8 on every Python file of the repository."""
    monkeypatch.chdir(REPO_ROOT)
    excludes = [str(REPO_ROOT / name) for name in GENERATED_DIRS]
    rc, errors = main_with_errors(argv=[str(REPO_ROOT), '--exclude', *excludes])
    assert rc == 0, \
        'Found %d code style errors / warnings:\n' % len(errors) + '\n'.join(errors)
