"""The reference pages in docs/ name every parameter of the parameter table."""

from __future__ import annotations

from pathlib import Path
import re

from mount_analysis.parameter_table import GLOBAL_PARAMETERS, MOUNT_FIELDS

REPO_ROOT = Path(__file__).resolve().parents[1]


def documented_names() -> set[str]:
    """Return the backquoted names of the docs/ pages (``a.b``, ``mounts.<name>.c``, ``.c``)."""
    text = '\n'.join(path.read_text(encoding='utf-8')
                     for path in sorted((REPO_ROOT / 'docs').glob('*.md')))
    return set(re.findall(r'`([^`\s]+)`', text))


def undocumented(names: set[str]) -> list[str]:
    """Return the table's parameters that no docs/ page names."""
    missing = [spec.name for spec in GLOBAL_PARAMETERS if spec.name not in names]
    missing += [f'mounts.<name>.{spec.name}' for spec in MOUNT_FIELDS
                if f'.{spec.name}' not in names and f'mounts.<name>.{spec.name}' not in names]
    return missing


def test_every_parameter_is_named_in_the_reference() -> None:
    """Each global parameter and each mount field of the table is named in a docs/ page."""
    assert undocumented(documented_names()) == []


def test_a_parameter_missing_from_the_pages_is_found() -> None:
    """Without ``body.mass`` and ``.track`` in the pages, exactly those two are reported."""
    names = documented_names() - {'body.mass', '.track', 'mounts.<name>.track'}
    assert undocumented(names) == ['body.mass', 'mounts.<name>.track']
