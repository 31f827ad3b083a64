"""
Helpers for tests that run ROS 2 processes: isolation, node processes, a test-side client.

Isolation: every test takes its ROS_DOMAIN_ID from test/domain_lock.py (held under a
machine-wide lock, never one a foreign DDS participant already uses) and sets
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, and passes both to the processes it starts, so that
test runs in parallel and other ROS nodes on the machine do not see each other and only
loopback traffic is made.
"""

from __future__ import annotations

import os
from pathlib import Path
from contextlib import contextmanager
import signal
import subprocess
import sys
import tempfile
import time
from typing import Any, Callable, Iterator, Sequence

from domain_lock import locked_domain
import rclpy
from rclpy.executors import SingleThreadedExecutor

REPO_ROOT = Path(__file__).resolve().parents[1]
CONFIG_DIR = REPO_ROOT / 'config'


def domain_id(offset: int = 0) -> int:
    """Return a ROS domain id (1 .. 100) held by this test module, one per ``offset``."""
    return locked_domain(offset)


def ros_environment(domain: int) -> dict[str, str]:
    """Return an environment for a child process on ``domain``, localhost only."""
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domain)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.pop('ROS_STATIC_PEERS', None)
    env['PYTHONPATH'] = os.pathsep.join(
        [str(REPO_ROOT)] + [p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p])
    env['PYTHONUNBUFFERED'] = '1'
    return env


class RosProcess:
    """
    A ``python -m <module>`` child process on its own domain, output kept in files.

    Parameters
    ----------
    module : str
        Module to run, e.g. ``mount_analysis.ros.node``.
    arguments : sequence of str
        Command-line arguments (``--ros-args ...``).
    domain : int
        ROS domain id.

    """

    def __init__(self, module: str, arguments: Sequence[str], domain: int) -> None:
        self._directory = tempfile.TemporaryDirectory(prefix='rostest_')
        self._stdout = open(Path(self._directory.name) / 'stdout', 'w+')
        self._stderr = open(Path(self._directory.name) / 'stderr', 'w+')
        self.process = subprocess.Popen(
            [sys.executable, '-m', module, *arguments], env=ros_environment(domain),
            stdout=self._stdout, stderr=self._stderr, start_new_session=True,
            cwd=str(REPO_ROOT))

    @property
    def returncode(self) -> int | None:
        """Return the exit code, None while running."""
        return self.process.poll()

    def wait(self, timeout: float = 20.0) -> int:
        """Wait for the process to end and return its exit code."""
        return self.process.wait(timeout=timeout)

    def stop(self, signum: int = signal.SIGINT, timeout: float = 15.0) -> int:
        """Send ``signum``, wait for the exit and return the exit code (kills on timeout)."""
        if self.process.poll() is None:
            self.process.send_signal(signum)
        try:
            return self.process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
            raise

    def stderr(self) -> str:
        """Return what the process wrote to stderr so far."""
        self._stderr.flush()
        return (Path(self._directory.name) / 'stderr').read_text()

    def stdout(self) -> str:
        """Return what the process wrote to stdout so far."""
        self._stdout.flush()
        return (Path(self._directory.name) / 'stdout').read_text()

    def close(self) -> None:
        """Kill the process if it still runs and remove its output files."""
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()
        self._stdout.close()
        self._stderr.close()
        self._directory.cleanup()


def start_node(domain: int, params_file: str | Path | None = None,
               extra: Sequence[str] = ()) -> RosProcess:
    """Start ``python -m mount_analysis.ros.node`` with an optional parameters file."""
    arguments = ['--ros-args']
    if params_file is not None:
        arguments += ['--params-file', str(params_file)]
    arguments += list(extra)
    return RosProcess('mount_analysis.ros.node', arguments, domain)


class TestClient:
    """A test-side rclpy context, node and executor on ``domain``."""

    __test__ = False

    def __init__(self, domain: int, name: str = 'tester') -> None:
        os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
        os.environ['ROS_DOMAIN_ID'] = str(domain)
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node(f'{name}_{os.getpid()}', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_for(self, seconds: float) -> None:
        """Process callbacks for ``seconds``."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.05, max(0.0, end - time.monotonic())))

    def spin_until(self, predicate: Callable[[], bool], timeout: float = 10.0) -> bool:
        """Process callbacks until ``predicate()`` is true; return whether it became true."""
        end = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > end:
                return False
            self.executor.spin_once(timeout_sec=0.02)
        return True

    def call(self, service_type: Any, name: str, request: Any, timeout: float = 10.0) -> Any:
        """Call a service and return its response (AssertionError on a timeout)."""
        client = self.node.create_client(service_type, name)
        try:
            assert self.spin_until(client.service_is_ready, timeout), f'{name} not available'
            future = client.call_async(request)
            assert self.spin_until(future.done, timeout), f'{name} did not answer'
            return future.result()
        finally:
            self.node.destroy_client(client)

    def close(self) -> None:
        """Destroy the node and shut the context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def wait_for_service_process(client: TestClient, name: str, process: RosProcess,
                             timeout: float = 20.0) -> None:
    """Wait until ``name`` is available, failing early with the output if the process ends."""
    from std_srvs.srv import Trigger

    probe = client.node.create_client(Trigger, name)
    try:
        def ready() -> bool:
            return probe.service_is_ready() or process.returncode is not None

        client.spin_until(ready, timeout)
        assert process.returncode is None, f'process exited:\n{process.stderr()}'
        assert probe.service_is_ready(), f'{name} not available:\n{process.stderr()}'
    finally:
        client.node.destroy_client(probe)


@contextmanager
def node_and_client(domain: int, params_file: str | Path | None = None,
                    name: str = 'tester') -> Iterator[tuple[RosProcess, TestClient]]:
    """
    Start the node and a test client on ``domain``; stop the node with SIGINT at the end.

    The node must exit 0 and print no traceback; the client and the process are closed
    whatever happens.
    """
    process = start_node(domain, params_file)
    client = TestClient(domain, name)
    try:
        wait_for_service_process(client, '/mount_analysis/get_modes', process)
        yield process, client
        assert process.stop(signal.SIGINT) == 0, process.stderr()
        assert 'Traceback' not in process.stderr()
    finally:
        client.close()
        process.close()
