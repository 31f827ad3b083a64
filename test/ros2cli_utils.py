"""
Helpers for tests that drive the package with the real ``ros2`` command line.

The package is built with colcon into a temporary workspace (from a copy of the sources, so
the repository gets no build trees) and every command runs in an environment that sourced
its ``install/setup.bash``, as a user's shell would. Each command gets the caller's own
ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST.
"""

from __future__ import annotations

import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import time
from typing import Callable, Sequence

REPO_ROOT = Path(__file__).resolve().parents[1]
BIN_DIR = Path(sys.executable).parent
PACKAGE = 'mount_analysis'
NOT_SOURCES = shutil.ignore_patterns(
    '.git', '.venv', 'build', 'install', 'log', 'out', '__pycache__', '*.egg-info',
    '.pytest_cache', '.hypothesis', '*.mcap')
BUILD_TIMEOUT_S = 300
COMMAND_TIMEOUT_S = 60


def find_ros2() -> str | None:
    """Return the ``ros2`` executable: the one next to this Python, else one on PATH."""
    beside = BIN_DIR / 'ros2'
    if beside.is_file() and os.access(beside, os.X_OK):
        return str(beside)
    return shutil.which('ros2')


def build_workspace(root: Path) -> dict[str, str]:
    """
    Build a copy of the repository with colcon under ``root``; return the sourced environment.

    Parameters
    ----------
    root : Path
        An empty directory: gets ``src/``, ``build/``, ``install/`` and ``log/``.

    Returns
    -------
    dict of str to str
        The environment after ``source install/setup.bash`` (AMENT_PREFIX_PATH starting
        with this venv, as for a PyPI ROS install).

    """
    source = root / 'src' / PACKAGE
    shutil.copytree(REPO_ROOT, source, ignore=NOT_SOURCES)
    env = dict(os.environ)
    env.pop('COLCON', None)
    env['PATH'] = os.pathsep.join([str(BIN_DIR), env.get('PATH', '')])
    if (BIN_DIR.parent / 'share' / 'ament_index').is_dir():
        env['AMENT_PREFIX_PATH'] = os.pathsep.join(
            p for p in [str(BIN_DIR.parent), env.get('AMENT_PREFIX_PATH', '')] if p)
    colcon = shutil.which('colcon', path=env['PATH'])
    assert colcon, 'colcon is not installed'
    proc = subprocess.run(
        [colcon, '--log-base', str(root / 'log'), 'build', '--base-paths', str(source),
         '--build-base', str(root / 'build'), '--install-base', str(root / 'install')],
        cwd=root, env=env, capture_output=True, text=True, timeout=BUILD_TIMEOUT_S)
    assert proc.returncode == 0, f'colcon build failed:\n{proc.stdout}\n{proc.stderr}'
    script = f'set +u; source {root / "install" / "setup.bash"}; env -0'
    proc = subprocess.run(['bash', '-c', script], env=env, capture_output=True, timeout=60,
                          check=True)
    sourced = dict(item.split('=', 1) for item in proc.stdout.decode().split('\0') if '=' in item)
    # The tool and the nodes must come from the install tree, not from the source checkout.
    sourced.pop('PYTHONSAFEPATH', None)
    sourced['PYTHONUNBUFFERED'] = '1'
    return sourced


class Ros2Shell:
    """
    Run commands in the sourced workspace environment on one ROS domain.

    Parameters
    ----------
    env : dict of str to str
        The environment of :func:`build_workspace`.
    domain : int
        ROS domain id of everything this shell starts.
    cwd : Path
        Working directory of the commands.

    """

    def __init__(self, env: dict[str, str], domain: int, cwd: Path) -> None:
        self.env = dict(env, ROS_DOMAIN_ID=str(domain),
                        ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
        self.env.pop('ROS_STATIC_PEERS', None)
        self.cwd = cwd
        self._processes: list[Background] = []

    def run(self, *arguments: str, timeout: float = COMMAND_TIMEOUT_S,
            input_text: str | None = None) -> subprocess.CompletedProcess:
        """Run a command to its end and return it (output as text)."""
        return subprocess.run(list(arguments), env=self.env, cwd=self.cwd, capture_output=True,
                              text=True, timeout=timeout, input=input_text,
                              start_new_session=True)

    def ros2(self, *arguments: str, timeout: float = COMMAND_TIMEOUT_S
             ) -> subprocess.CompletedProcess:
        """Run ``ros2 ARGUMENTS...`` and return it."""
        return self.run('ros2', *arguments, timeout=timeout)

    def start(self, *arguments: str) -> 'Background':
        """Start a long-running command in its own session; it is stopped by :meth:`close`."""
        process = Background(list(arguments), self.env, self.cwd)
        self._processes.append(process)
        return process

    def close(self) -> None:
        """Stop what is still running and the ros2 daemon of this domain, if one started."""
        for process in self._processes:
            process.stop()
        subprocess.run(['ros2', 'daemon', 'stop'], env=self.env, cwd=self.cwd,
                       capture_output=True, timeout=COMMAND_TIMEOUT_S)


class Background:
    """A command running in its own session, output kept in files."""

    def __init__(self, arguments: Sequence[str], env: dict[str, str], cwd: Path) -> None:
        self._log = cwd / f'background_{os.getpid()}_{time.monotonic_ns()}'
        self._stdout = open(f'{self._log}.out', 'w+')
        self._stderr = open(f'{self._log}.err', 'w+')
        self.process = subprocess.Popen(list(arguments), env=env, cwd=cwd, stdout=self._stdout,
                                        stderr=self._stderr, start_new_session=True)

    def output(self) -> str:
        """Return what the process wrote so far, stdout then stderr."""
        for stream in (self._stdout, self._stderr):
            if not stream.closed:
                stream.flush()
        return Path(f'{self._log}.out').read_text() + Path(f'{self._log}.err').read_text()

    def wait_for_output(self, predicate: Callable[[str], bool], timeout: float = 30.0) -> bool:
        """Wait until ``predicate(output)`` holds or the process ends; return whether it held."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate(self.output()):
                return True
            if self.process.poll() is not None:
                return predicate(self.output())
            time.sleep(0.2)
        return False

    def stop(self, signum: int = signal.SIGINT, timeout: float = 20.0) -> int:
        """Send ``signum`` to the process group, wait for the exit and return the code."""
        if self.process.poll() is None:
            os.killpg(self.process.pid, signum)  # as Ctrl-C: the whole process group
            try:
                self.process.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait()
        self._stdout.close()
        self._stderr.close()
        return self.process.returncode
