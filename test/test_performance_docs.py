"""
Performance figures are reproducible: each names its bench command, each bench records its run.

- Every paragraph (or table row) of the documents that quotes a time per item or a rate names
  the bench script that measures it (``bench_NAME.py`` or ``soak.py``, a file in bench/).
- Every bench script records its run through ``benchtools.BenchRun`` (checked on the source:
  the scripts are not run here), and that record holds the figures, the machine, the load
  before and after, the date and the command.
"""

from __future__ import annotations

import ast
from datetime import datetime
import json
from pathlib import Path
import re
import sys

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
BENCH_DIR = REPO_ROOT / 'bench'
DOCUMENTS = [REPO_ROOT / 'README.md', BENCH_DIR / 'README.md',
             *sorted((REPO_ROOT / 'docs').glob('*.md'))]
# In the paper's pages "ms" is the unit of a damping coefficient (c = beta k), not a cost.
PAPER_PAGES = {'paper_data.md', 'paper_reproduction.md'}
COST = r'(?<![\w.])\d[\d,.]*\s?(?:ns|us|msgs/s|messages/s|msg/s|designs/s{})(?![\w/])'
FIGURE = re.compile(COST.format('|ms'))
PAPER_FIGURE = re.compile(COST.format(''))
# The script that measures a figure (run_all.py runs them all: it names none in particular).
BENCH_COMMAND = re.compile(r'\b((?:bench_\w+|soak)\.py)\b')
RECORDED_SCRIPTS = sorted(BENCH_DIR.glob('bench_*.py')) + [BENCH_DIR / 'soak.py']


def blocks(text: str) -> list[str]:
    """
    Split a Markdown text into the units a figure must be traced in.

    A paragraph is one unit; a table is one unit per row, each row read together with the
    paragraph just above the table (its caption), so that a caption naming one command covers
    its rows. Fenced code blocks are left out.
    """
    units: list[str] = []
    caption, paragraph, fenced, in_table = '', [], False, False
    for line in text.splitlines() + ['']:
        if line.startswith('```'):
            fenced = not fenced
            continue
        if fenced:
            continue
        if paragraph and (not line.strip() or line.startswith('|')):
            caption = ' '.join(paragraph)
            units.append(caption)
            paragraph = []
        if line.startswith('|'):
            units.append(caption + '\n' + line)
            in_table = True
        elif line.strip():
            paragraph.append(line)
        elif in_table:
            caption, in_table = '', False
    return units


def untraced_figures(path: Path) -> list[str]:
    """Return the units of ``path`` that quote a cost or a rate without a bench script."""
    pattern = PAPER_FIGURE if path.name in PAPER_PAGES else FIGURE
    found = []
    for unit in blocks(path.read_text(encoding='utf-8')):
        if not pattern.search(unit):
            continue
        scripts = [name for name in BENCH_COMMAND.findall(unit) if (BENCH_DIR / name).is_file()]
        if not scripts:
            found.append(f'{path.name}: {unit.splitlines()[-1][:160]}')
    return found


def test_the_figure_finder_finds_a_figure_without_its_command(tmp_path: Path) -> None:
    """A quoted cost with no command is found; with its command, or in code, it is not."""
    page = tmp_path / 'page.md'
    page.write_text('The step costs about 7 us.\n\nThe step costs 12 us\n'
                    '(`python bench/bench_simulation_step.py`).\n\n'
                    'Caption naming `bench/bench_codec.py`:\n\n| a | 68.7 us |\n\n'
                    '| no caption | 3,000 msgs/s |\n\n```\n1.7 ms\n```\n', encoding='utf-8')
    lines = [line.split(': ', 1)[1] for line in untraced_figures(page)]
    assert lines == ['The step costs about 7 us.', '| no caption | 3,000 msgs/s |']


@pytest.mark.parametrize('path', DOCUMENTS,
                         ids=lambda path: path.relative_to(REPO_ROOT).as_posix())
def test_every_performance_figure_names_its_bench_command(path: Path) -> None:
    """Each time per item or rate quoted in a document names the bench script measuring it."""
    assert untraced_figures(path) == []


def records_its_run(path: Path) -> bool:
    """Return whether a bench script makes a ``BenchRun(__file__)`` and writes it."""
    tree = ast.parse(path.read_text(encoding='utf-8'), str(path))
    imported = any(isinstance(node, ast.ImportFrom) and node.module == 'benchtools'
                   and any(alias.name == 'BenchRun' for alias in node.names)
                   for node in ast.walk(tree))
    made = any(isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
               and node.func.id == 'BenchRun' and len(node.args) == 1
               and isinstance(node.args[0], ast.Name) and node.args[0].id == '__file__'
               for node in ast.walk(tree))
    written = any(isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                  and node.func.attr == 'write' for node in ast.walk(tree))
    return imported and made and written


def runs_when_executed(path: Path) -> bool:
    """Return whether a script calls something under ``if __name__ == '__main__':``."""
    tree = ast.parse(path.read_text(encoding='utf-8'), str(path))
    return any(isinstance(node, ast.If) and isinstance(node.test, ast.Compare)
               and isinstance(node.test.left, ast.Name) and node.test.left.id == '__name__'
               and any(isinstance(part, ast.Expr) and isinstance(part.value, ast.Call)
                       for part in node.body)
               for node in tree.body)


@pytest.mark.parametrize('path', RECORDED_SCRIPTS, ids=lambda path: path.name)
def test_every_bench_script_records_its_run(path: Path) -> None:
    """Each bench script records its figures with the shared helper and runs when executed."""
    assert records_its_run(path)
    assert runs_when_executed(path), 'the script defines its bench but never runs it'


def test_a_script_without_the_helper_is_caught(tmp_path: Path) -> None:
    """The static check fails a script that prints its figures but records nothing."""
    script = tmp_path / 'bench_new.py'
    script.write_text('from benchtools import machine\n\n\ndef main():\n    print(machine())\n')
    assert not records_its_run(script)


def test_bench_run_record_holds_figures_machine_load_date_and_command(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The run record: NAME.json with the figures, the machine, the load, date and command."""
    monkeypatch.syspath_prepend(str(BENCH_DIR))
    monkeypatch.setattr(sys, 'argv', ['bench/bench_example.py', '--rounds', '3'])
    from benchtools import BenchRun, Comparison
    import numpy as np

    run = BenchRun(str(BENCH_DIR / 'bench_example.py'))
    run.compared('step', Comparison(baseline_s=2e-6, candidate_s=1e-6, ratio=2.0))
    run.figures['count'] = np.int64(3)
    path = run.write(tmp_path)
    assert path == tmp_path / 'bench_example.json'
    record = json.loads(path.read_text())
    assert record['bench'] == 'bench_example'
    assert record['figures'] == {'step': {'baseline_s': 2e-6, 'candidate_s': 1e-6,
                                          'ratio': 2.0}, 'count': 3}
    machine = record['machine']
    assert machine['cores'] >= 1 and machine['cpu_model']
    assert machine['python'] == '.'.join(map(str, sys.version_info[:3]))
    assert machine['numpy'] == np.__version__
    assert [len(record['load'][when]) for when in ('before', 'after')] == [3, 3]
    assert datetime.fromisoformat(record['date']).tzinfo is not None
    assert record['command'] == 'python bench/bench_example.py --rounds 3'
