"""
Long analyses off the executor thread: a worker process whose result an async callback awaits.

A service callback declared ``async`` awaits :meth:`AnalysisWorker.run`; the executor goes on
taking torque messages, timers and other requests while the job computes, and resumes the
callback (in the executor thread, so it may use the node) when the result is there.

Each job runs in its own Python process at the lowest CPU priority (``nice`` 19), not in a
thread: a thread shares the interpreter lock with the executor, and a CPU-bound optimisation
holding it slows the torque stream until its queue overflows (measured: hundreds of
messages lost at 2 kHz during a decouple in a thread), and on a machine with few cores a
worker at normal priority takes the CPU the stream needs.  A process also ends at once when
the node stops (it is killed), whatever it is doing.  The job (a module-level function
and plain arguments) goes to the process pickled on its stdin, the answer comes back pickled
on its stdout; the cost is starting an interpreter per job (about a second), small next to
the analyses sent there.

The process is started isolated (``python -I``: no working directory, script directory,
``PYTHON*`` variables or user site on its path, so a ``pickle.py`` where the node runs is never
imported), in a fixed working directory (:data:`WORKER_DIRECTORY`), with the module path of the
node itself (absolute entries of its ``sys.path``, passed on the command line).  It dies with
the node: between fork and exec it asks the kernel for SIGKILL when its parent goes
(``prctl(PR_SET_PDEATHSIG)``, Linux, through ctypes; the kernel delivers it to a stopped
process too), it exits at start when the node is already gone, and
:meth:`AnalysisWorker.shutdown` kills it with SIGKILL, which also ends a stopped (SIGSTOP)
process.
:meth:`AnalysisWorker.activity` says what it is doing and how its last job ended (the
``decouple worker`` status of ``/diagnostics``).
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
import os
import pickle
import signal
import subprocess
import sys
import threading
import time
from typing import Any, Callable, Mapping, Optional

from rclpy.node import Node
from rclpy.task import Future

WORKER_NICENESS = 19
WORKER_DIRECTORY = '/'
PR_SET_PDEATHSIG = 1
_BOOT = ('import os, sys; sys.path[:] = {path!r}; os.nice({nice}); '
         'from mount_analysis.ros.worker import serve_one_job; serve_one_job({parent})')


class WorkerStopped(RuntimeError):
    """The job's process ended without an answer (the node is stopping, or it crashed)."""


@dataclass(frozen=True)
class JobOutcome:
    """
    How one job ended.

    Attributes
    ----------
    job : str
        The job's function name, e.g. ``decouple_document``.
    ok : bool
        Whether it returned (False: it raised, or its process ended without an answer).
    result : str
        One line: the error, ``success: true|false; <message>`` for a document with a
        ``success`` key (a decouple that found no design is a job that returned), else
        ``done``.
    duration_s : float
        Wall time from the request to the answer.

    """

    job: str
    ok: bool
    result: str
    duration_s: float


@dataclass(frozen=True)
class WorkerActivity:
    """
    What the worker is doing: the jobs running now, how many ended, how the last one ended.

    Attributes
    ----------
    running : tuple of str
        The function names of the jobs running now (empty: idle).
    finished : int
        Jobs ended since the start, whatever their outcome.
    last : JobOutcome or None
        The job that ended last (None before the first).

    """

    running: tuple[str, ...] = ()
    finished: int = 0
    last: Optional[JobOutcome] = None


def outcome_line(ok: bool, value: Any) -> str:
    """Return :attr:`JobOutcome.result` for a job's answer (see there)."""
    if not ok:
        text = f'{type(value).__name__}: {value}'
    elif isinstance(value, Mapping) and 'success' in value:
        success = 'true' if value['success'] else 'false'
        message = value.get('message')
        text = f'success: {success}' + (f'; {message}' if message else '')
    else:
        text = 'done'
    return ' '.join(text.split())


def _parent_death_signal() -> Callable[[], None] | None:
    """Return a pre-exec function asking for SIGKILL at the parent's death (Linux), or None."""
    if not sys.platform.startswith('linux'):
        return None
    prctl = ctypes.CDLL(None, use_errno=True).prctl  # resolved before the fork
    option, number = PR_SET_PDEATHSIG, int(signal.SIGKILL)

    def ask() -> None:
        prctl(option, number, 0, 0, 0)

    return ask


def exit_if_orphaned(parent: int) -> None:
    """
    Exit at once when the process that started this one has already ended.

    Parameters
    ----------
    parent : int
        The pid of the process that started this one.

    """
    if os.getppid() != parent:
        os._exit(1)


def worker_path() -> list[str]:
    """Return the module path a worker gets: the absolute entries of this process's."""
    return [entry for entry in sys.path if entry and os.path.isabs(entry)]


def serve_one_job(parent: int | None = None) -> None:
    """
    Run the job pickled on stdin and write (ok, result or error) pickled to stdout.

    Parameters
    ----------
    parent : int, optional
        The node's pid: the process ends at once when the node already has.

    """
    if parent is not None:
        exit_if_orphaned(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    output = sys.stdout.buffer
    sys.stdout = sys.stderr
    function, args, kwargs = pickle.load(sys.stdin.buffer)
    try:
        answer = (True, function(*args, **kwargs))
    except Exception as error:  # noqa: B902 - every failure is the caller's answer
        answer = (False, error)
    try:
        data = pickle.dumps(answer)
    except Exception as error:  # noqa: B902 - e.g. an exception that does not pickle
        data = pickle.dumps((False, RuntimeError(f'{type(error).__name__}: {error}')))
    output.write(data)
    output.flush()


class AnalysisWorker:
    """
    Run a node's long analyses in worker processes, one process per job.

    Parameters
    ----------
    node : rclpy.node.Node
        The node; a guard condition of it wakes the executor when a job is done.

    """

    def __init__(self, node: Node) -> None:
        self._done = node.create_guard_condition(lambda: None)
        self._lock = threading.Lock()
        self._running: dict[Any, str] = {}
        self._finished = 0
        self._last: Optional[JobOutcome] = None
        self._stopped = False
        self._before_exec = _parent_death_signal()

    def activity(self) -> WorkerActivity:
        """Return the jobs running now and how the last one ended (any thread)."""
        with self._lock:
            return WorkerActivity(tuple(self._running.values()), self._finished, self._last)

    def run(self, function: Callable[..., Any], *args: Any, **kwargs: Any) -> Future:
        """
        Run ``function(*args, **kwargs)`` in a new worker process.

        ``function`` and the arguments must pickle (a module-level function, plain data).

        Returns
        -------
        rclpy.task.Future
            Completes with the result, or the exception raised (:class:`WorkerStopped` when
            the process ended without an answer); await it in an async callback.

        """
        future = Future()
        job = pickle.dumps((function, args, kwargs))
        with self._lock:
            if self._stopped:
                future.set_exception(WorkerStopped('the node is shutting down'))
                return future
            boot = _BOOT.format(path=worker_path(), nice=WORKER_NICENESS, parent=os.getpid())
            process = subprocess.Popen(
                [sys.executable, '-I', '-c', boot], stdin=subprocess.PIPE,
                stdout=subprocess.PIPE, env=dict(os.environ), cwd=WORKER_DIRECTORY,
                preexec_fn=self._before_exec)
            self._running[process] = getattr(function, '__name__', type(function).__name__)
        threading.Thread(target=self._collect, args=(process, job, future, time.monotonic()),
                         name='analysis-result', daemon=True).start()
        return future

    def _collect(self, process: subprocess.Popen, job: bytes, future: Future,
                 started_s: float) -> None:
        """Send one job and wait for its answer (a helper thread); complete its future."""
        try:
            output, _ = process.communicate(job)
            ok, value = pickle.loads(output)
        except Exception:  # noqa: B902 - no answer: killed, crashed or unreadable
            ok, value = False, WorkerStopped(
                'the node is shutting down' if self._stopped else
                f'the analysis process ended without an answer (exit code '
                f'{process.returncode})')
        with self._lock:
            name = self._running.pop(process)
            self._finished += 1
            self._last = JobOutcome(name, ok, outcome_line(ok, value),
                                    time.monotonic() - started_s)
        if ok:
            future.set_result(value)
        else:
            future.set_exception(value)
        self._done.trigger()

    def cancel_running(self) -> None:
        """Kill the running jobs (SIGKILL); their futures fail, later :meth:`run` calls run."""
        with self._lock:
            running = list(self._running)
        for process in running:
            process.kill()

    def shutdown(self) -> None:
        """Kill the running jobs (SIGKILL: stopped ones too); later :meth:`run` calls fail."""
        with self._lock:
            self._stopped = True
            running = list(self._running)
        for process in running:
            process.kill()
