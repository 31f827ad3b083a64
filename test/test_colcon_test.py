"""`colcon test` runs the pytest suite: test-result counts the real tests, a failure fails it."""

import re
import shutil
import subprocess

import pytest

from ros2cli_utils import build_workspace, PACKAGE

SELECTED = ('test_every_key_is_upstream_or_defined_by_the_repository or '
            'test_the_repository_defines_only_what_upstream_lacks')
FAILING_TEST = '''"""A test that fails, to check that colcon reports it."""


def test_deliberately_fails():
    """Fail."""
    assert 1 == 2
'''
SUMMARY = re.compile(r'Summary: (\d+) tests?, (\d+) errors?, (\d+) failures?, (\d+) skipped')

pytest.importorskip('colcon_core', reason='colcon is not installed (pip install '
                    'colcon-common-extensions)')


def colcon(env: dict[str, str], root, *arguments: str) -> subprocess.CompletedProcess:
    """Run colcon in the workspace ``root`` with its sourced environment."""
    executable = shutil.which('colcon', path=env['PATH'])
    return subprocess.run([executable, '--log-base', str(root / 'log'), *arguments], cwd=root,
                          env=env, capture_output=True, text=True, timeout=300)


def colcon_test_results(env: dict[str, str], root, selection: str) -> tuple[tuple[int, ...], int]:
    """Run `colcon test` on a pytest selection; return test-result's counts and exit code."""
    tested = colcon(env, root, 'test', '--base-paths', str(root / 'src'),
                    '--build-base', str(root / 'build'), '--install-base', str(root / 'install'),
                    '--event-handlers', 'console_direct-', '--pytest-args', '-k', selection)
    assert tested.returncode == 0, tested.stdout + tested.stderr
    result = colcon(env, root, 'test-result', '--test-result-base', str(root / 'build'),
                    '--verbose')
    match = SUMMARY.search(result.stdout)
    assert match, result.stdout + result.stderr
    return tuple(int(group) for group in match.groups()), result.returncode


@pytest.mark.slow
def test_colcon_test_reports_the_pytest_tests_and_their_failures(tmp_path):
    """Three selected tests are counted as three; the failing one makes test-result fail."""
    env = build_workspace(tmp_path)
    (tmp_path / 'src' / PACKAGE / 'test' / 'test_deliberate_failure.py').write_text(FAILING_TEST)
    counts, code = colcon_test_results(env, tmp_path, f'{SELECTED} or test_deliberately_fails')
    assert counts == (3, 0, 1, 0) and code != 0
