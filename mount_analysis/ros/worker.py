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
the node stops (it is terminated), whatever it is doing.  The job (a module-level function
and plain arguments) goes to the process pickled on its stdin, the answer comes back pickled
on its stdout; the cost is starting an interpreter per job (about a second), small next to
the analyses sent there.
"""

from __future__ import annotations

import os
import pickle
import signal
import subprocess
import sys
import threading
from typing import Any, Callable

from rclpy.node import Node
from rclpy.task import Future

WORKER_NICENESS = 19
_BOOT = ('import os, sys; os.nice({nice}); '
         'from mount_analysis.ros.worker import serve_one_job; serve_one_job()')


class WorkerStopped(RuntimeError):
    """The job's process ended without an answer (the node is stopping, or it crashed)."""


def serve_one_job() -> None:
    """Run the job pickled on stdin and write (ok, result or error) pickled to stdout."""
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
        self._running: set[Any] = set()
        self._stopped = False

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
            process = subprocess.Popen(
                [sys.executable, '-c', _BOOT.format(nice=WORKER_NICENESS)],
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=dict(os.environ))
            self._running.add(process)
        threading.Thread(target=self._collect, args=(process, job, future),
                         name='analysis-result', daemon=True).start()
        return future

    def _collect(self, process: subprocess.Popen, job: bytes, future: Future) -> None:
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
            self._running.discard(process)
        if ok:
            future.set_result(value)
        else:
            future.set_exception(value)
        self._done.trigger()

    def shutdown(self) -> None:
        """Terminate the running jobs; later :meth:`run` calls fail at once."""
        with self._lock:
            self._stopped = True
            running = list(self._running)
        for process in running:
            process.terminate()
