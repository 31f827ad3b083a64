"""
The analysis of the running model, computed off the torque path after a change.

At start-up, and while recording (the model record carries the new model's documents), the
analysis of the running model (modes, the FRF over ``analysis.points``, the TRA status) is
computed where it is first asked for. After an accepted change otherwise, it runs in a worker
process of its own (:class:`~mount_analysis.ros.worker.AnalysisWorker`: isolated, nice 19,
dying with the node), so the executor goes on simulating torque messages meanwhile:

- ``~/get_modes`` and ``~/get_tra_status`` await :meth:`RunningAnalysis.when_ready` (their
  request is answered with the documents of the model running when the analysis is done);
- the ``TRA decoupling`` status of ``/diagnostics`` is STALE (:class:`AnalysisPending`);
- once done, ``on_ready`` runs in the executor thread (the node publishes ``~/modes`` and
  the ``~/markers`` scene of the new model then).

A change made while an analysis runs supersedes it: only the latest model's is handed over.
A process, not a thread: an analysis in a thread holds the interpreter lock most of the time,
and the executor then gets it about once per switch interval (5 ms), far too rarely for a
1 kHz stream.
"""

from __future__ import annotations

from typing import Callable, Optional

from rclpy.node import Node
from rclpy.task import Future

from mount_analysis.analysis import analyse, Analysis
from mount_analysis.params import Configuration
from mount_analysis.ros.worker import AnalysisWorker


class AnalysisPending(RuntimeError):
    """The running model's analysis is still being computed in its worker process."""


class RunningAnalysis:
    """
    The analysis of the running model: computed at once, or in a worker process after a change.

    Parameters
    ----------
    node : rclpy.node.Node
        The node; its executor runs the hand-over of a finished analysis.
    compute_here : callable
        ``compute_here(config)`` returns the analysis computed in the node's process (with
        the BLAS threads of the services).
    on_ready : callable
        Called without arguments in the executor thread when a background analysis of the
        running model is done (or failed: :meth:`current` then raises what it raised).

    """

    def __init__(self, node: Node, compute_here: Callable[[Configuration], Analysis],
                 on_ready: Callable[[], None]) -> None:
        self._node = node
        self._worker = AnalysisWorker(node)
        self._compute_here = compute_here
        self._on_ready = on_ready
        self._config: Optional[Configuration] = None
        self._analysis: Optional[Analysis] = None
        self._error: Optional[BaseException] = None
        self._pending: Optional[Future] = None
        self._stopped = False

    @property
    def pending(self) -> bool:
        """Whether the running model's analysis is still running in its process."""
        return self._pending is not None

    def set_model(self, config: Configuration, background: bool) -> None:
        """
        Make ``config`` the running model; analyse it in a worker process with ``background``.

        The process starts once the callback making the change has returned (one request
        setting many parameters starts one process), and a superseded model's is killed.
        Without ``background`` (or without an executor) it is analysed when first asked for.
        """
        if self._pending is not None:
            self._pending.cancel()  # whoever awaits it goes on to the new model's
        self._config, self._analysis, self._error, self._pending = config, None, None, None
        executor = self._node.executor
        if background and executor is not None and not self._stopped:
            ready = Future()
            self._pending = ready
            executor.create_task(self._analyse_in_worker, config, ready)

    def current(self) -> Analysis:
        """
        Return the running model's analysis, computing it here when not done (blocking).

        Raises
        ------
        Exception
            What the analysis raised.

        """
        if self._error is not None:
            raise self._error
        if self._analysis is None:
            self._analysis = self._compute_here(self._config)
            if self._pending is not None:
                self._pending.set_result(self._analysis)
                self._pending = None
        return self._analysis

    def ready(self) -> Analysis:
        """
        Return the running model's analysis without blocking (what :meth:`current` returns).

        Raises
        ------
        AnalysisPending
            While its worker process runs.

        """
        if self._pending is not None:
            raise AnalysisPending('the analysis of the new model is still running')
        return self.current()

    async def when_ready(self) -> Analysis:
        """Return the running model's analysis, awaiting its worker process (the stream runs)."""
        while self._pending is not None:
            pending, config = self._pending, self._config
            try:
                result = await pending
            except Exception:  # noqa: B902 - the running model's failure is the answer
                if config is self._config:
                    raise
                continue
            if config is self._config and not pending.cancelled():
                return result
        return self.current()

    def shutdown(self) -> None:
        """Kill a running analysis process; later ones are computed here."""
        self._stopped = True
        self._worker.shutdown()

    async def _analyse_in_worker(self, config: Configuration, ready: Future) -> None:
        """In the executor thread: analyse ``config`` in a worker process, unless superseded."""
        if ready is not self._pending:
            return  # superseded before it started
        self._worker.cancel_running()  # a superseded model's
        try:
            result, error = await self._worker.run(analyse, config), None
        except Exception as failure:  # noqa: B902 - reported to whoever asks
            result, error = None, failure
        if self._stopped or ready is not self._pending:
            return  # the node stops, superseded by a later change, or computed here meanwhile
        self._analysis, self._error, self._pending = result, error, None
        if error is None:
            ready.set_result(result)
        else:
            ready.set_exception(error)
        self._on_ready()
