"""Check the docstrings of the whole repository against the ament PEP 257 rules."""

from pathlib import Path

from ament_pep257.main import main
import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]

# Build and install trees hold copies of the sources; directories starting with '.' or '_'
# (.venv, .git, __pycache__) are skipped by ament_pep257 itself.
GENERATED_DIRS = ['build', 'install', 'log']


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257(monkeypatch: pytest.MonkeyPatch) -> None:
    """Run ament_pep257 on every Python file of the repository."""
    monkeypatch.chdir(REPO_ROOT)
    excludes = [str(REPO_ROOT / name) for name in GENERATED_DIRS]
    rc = main(argv=[str(REPO_ROOT), '--exclude', *excludes])
    assert rc == 0, 'Found code style errors / warnings'
