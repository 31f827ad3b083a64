"""
The package's modules as they are on disk: the one list the architecture and layout checks use.

``test_architecture.py`` checks the imports and docs/architecture.md against it,
``test_repository.py`` the README's layout section (its folders).
"""

from __future__ import annotations

from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
PACKAGE_DIR = REPO_ROOT / 'mount_analysis'


def package_modules() -> dict[str, Path]:
    """Return every module of the package by dotted name (a package by its folder's name)."""
    modules = {}
    for path in sorted(PACKAGE_DIR.rglob('*.py')):
        parts = path.relative_to(REPO_ROOT).with_suffix('').parts
        if parts[-1] == '__init__':
            parts = parts[:-1]
        modules['.'.join(parts)] = path
    return modules


def module_files() -> set[str]:
    """Return every module file of the package but ``__init__.py``, as ``folder/name.py``."""
    return {path.relative_to(PACKAGE_DIR).as_posix() for path in PACKAGE_DIR.rglob('*.py')
            if path.name != '__init__.py'}
