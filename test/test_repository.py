"""
Rules of the repository as a whole, checked on the files.

- No function of the package is over 80 lines. A module's length is not checked: a module
  holds one idea and is as long as that idea needs.
- The README's layout section lists the package's folders as they are on disk (from the list
  ``module_tree.py`` gives; the architecture document, checked against the same list, names
  every module).
- Nothing refers to files outside the repository or to the work items that changed it.
"""

from __future__ import annotations

import ast
from pathlib import Path
import re

from module_tree import module_files, PACKAGE_DIR, REPO_ROOT
import pytest

MAX_FUNCTION_LINES = 80
TEXT_FILES = ('mount_analysis/**/*.py', 'test/*.py', 'bench/*.py', '*.md', 'docs/*.md',
              'bench/*.md', 'scripts/*', 'config/*.yaml')


def package_files() -> list[Path]:
    """Return every module of the package."""
    return sorted(PACKAGE_DIR.rglob('*.py'))


def text_files() -> list[Path]:
    """Return the sources, tests, bench scripts, documents, scripts and configs."""
    return sorted(path for pattern in TEXT_FILES for path in REPO_ROOT.glob(pattern)
                  if path.name != Path(__file__).name)


def long_functions(path: Path) -> list[str]:
    """Return the functions of a module longer than the limit (decorators and docstring in)."""
    tree = ast.parse(path.read_text(encoding='utf-8'), str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            first = min([node.lineno] + [d.lineno for d in node.decorator_list])
            length = node.end_lineno - first + 1
            if length > MAX_FUNCTION_LINES:
                found.append(f'{path.relative_to(REPO_ROOT)}:{node.lineno} {node.name} '
                             f'({length} lines)')
    return found


def test_no_function_over_80_lines() -> None:
    """Every function and method of the package is at most 80 lines long."""
    found = [line for path in package_files() for line in long_functions(path)]
    assert not found, '\n'.join(found)


def readme_layout() -> str:
    """Return the code block of the README's ``## Layout`` section."""
    text = (REPO_ROOT / 'README.md').read_text(encoding='utf-8')
    section = text.split('\n## Layout\n', 1)[1].split('\n## ', 1)[0]
    return section.split('```', 2)[1]


def test_readme_layout_lists_the_package_folders_on_disk() -> None:
    """Each subpackage on disk is in the README's layout, and nothing else is listed."""
    layout = readme_layout()
    listed = set(re.findall(r'^  (\w+)/', layout, flags=re.MULTILINE))
    on_disk = {name.partition('/')[0] for name in module_files() if '/' in name}
    assert sorted(listed ^ on_disk) == [], 'README layout differs from the tree on disk'
    assert 'docs/architecture.md' in (REPO_ROOT / 'README.md').read_text(encoding='utf-8')


# The needles are split so that this file does not name them itself.
@pytest.mark.parametrize('name', ['SPEC' '.md', '/work/' 'shared', '../' 'shared',
                                  'shared/' 'reference'])
def test_nothing_refers_outside_the_repository(name: str) -> None:
    """No source, test, bench script or document names files outside the repository."""
    found = [str(p.relative_to(REPO_ROOT)) for p in text_files()
             if name in p.read_text(encoding='utf-8')]
    assert not found, '\n'.join(found)


def test_no_comment_names_an_issue_number() -> None:
    """Sources and tests say what the code does, not which work item asked for it."""
    pattern = re.compile(r'\bissues?\s*#?\d+', re.IGNORECASE)
    found = [f'{p.relative_to(REPO_ROOT)}: {m.group(0)}' for p in text_files()
             for m in pattern.finditer(p.read_text(encoding='utf-8'))]
    assert not found, '\n'.join(found)


def test_the_readme_is_the_newcomers_page() -> None:
    """Under 200 lines: the reference, the paper and the figures are in docs/ pages it links."""
    text = (REPO_ROOT / 'README.md').read_text(encoding='utf-8')
    assert len(text.splitlines()) < 200
    for page in ('conventions.md', 'cli.md', 'ros_interface.md', 'paper_reproduction.md',
                 'performance.md', 'architecture.md'):
        assert f'(docs/{page})' in text, page
        assert (REPO_ROOT / 'docs' / page).is_file(), page
