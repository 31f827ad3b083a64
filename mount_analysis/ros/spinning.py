"""
Spinning a node so that SIGINT and SIGTERM always stop it, even under a busy callback.

The executor spins in its own thread while the main thread (where Python runs signal handlers)
waits for the stop request.  A callback running at the request gets a grace period to finish
(so a step publishes all its outputs and the recording stays consistent); after that the
process is ended without waiting for it, whatever the callback is doing, with exit status
:data:`EXIT_STUCK` (not 0: a supervisor or a test sees that the stop was not clean).

A signal only asks for the stop (:func:`stop_on_signals`); once shutting down, further
SIGINT and SIGTERM are ignored (:func:`shut_down`).  Ctrl-C in the terminal of ``ros2 launch``
reaches the nodes twice, from the terminal and forwarded by launch, a few milliseconds apart:
the second one must not end the process halfway through its shutdown (with exit code -2, or a
KeyboardInterrupt traceback, and a recording without its footer).
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from typing import Callable

import rclpy
from rclpy.executors import Executor, ExternalShutdownException
from rclpy.node import Node

SHUTDOWN_GRACE_S = 2.0
EXIT_STUCK = 3  # the exit status when a callback outlived the stop request and its grace
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def stop_on_signals() -> threading.Event:
    """
    Make SIGINT and SIGTERM set the returned event, and do nothing else (main thread only).

    Python's SIGINT handler would raise KeyboardInterrupt anywhere (e.g. inside the MCAP
    writer), and rclpy's shuts the context down at once, under a running callback; so the
    executables install these instead and pass ``SignalHandlerOptions.NO`` to ``rclpy.init``.
    """
    stop = threading.Event()
    for signum in STOP_SIGNALS:
        signal.signal(signum, lambda number, frame: stop.set())
    return stop


def _spin(executor: Executor, stop: threading.Event, poll_s: float,
          failures: list[BaseException],
          on_error: Callable[[Exception], None] | None = None) -> None:
    """Spin until ``stop`` is set (the executor thread); keep what ended it otherwise."""
    try:
        while not stop.is_set():
            try:
                executor.spin_once(timeout_sec=poll_s)
            except ExternalShutdownException:
                raise
            except Exception as error:  # noqa: B902 - a callback's failure, see on_error
                if on_error is None or not executor.context.ok():
                    raise
                on_error(error)
    except ExternalShutdownException:
        pass
    except BaseException as error:  # noqa: B902 - handed to the main thread
        failures.append(error)
    finally:
        stop.set()


def spin_until_stopped(executor: Executor, stop: threading.Event, poll_s: float,
                       on_stuck: Callable[[], None],
                       grace_s: float = SHUTDOWN_GRACE_S,
                       on_error: Callable[[Exception], None] | None = None) -> None:
    """
    Spin ``executor`` in a thread until ``stop`` is set; call from the main thread.

    Parameters
    ----------
    executor : rclpy.executors.Executor
        With the node added.
    stop : threading.Event
        Set by the signal handlers (and when spinning ends by itself).
    poll_s : float
        Longest wait of one spin and of the main thread between looks at ``stop``.
    on_stuck : callable
        Called when a callback is still running ``grace_s`` after the stop request (close
        the recording there); the process then exits with status :data:`EXIT_STUCK` at
        once.
    grace_s : float
        How long a running callback may take to finish after the stop request.
    on_error : callable, optional
        Called with an exception a callback raised; spinning then goes on. Without it, such
        an exception ends the spinning and is raised here.

    Raises
    ------
    BaseException
        What ended the spinning other than the stop request or a ROS shutdown.

    """
    failures: list[BaseException] = []
    spinner = threading.Thread(target=_spin, args=(executor, stop, poll_s, failures, on_error),
                               name='executor', daemon=True)
    spinner.start()
    while not stop.wait(poll_s):
        pass
    spinner.join(grace_s)
    if spinner.is_alive():
        on_stuck()
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(EXIT_STUCK)
    if failures:
        raise failures[0]


def shut_down(node: Node | None) -> None:
    """
    Destroy ``node`` (when it was made) and shut ROS down, whatever stopped the spin.

    SIGINT and SIGTERM are ignored from here on (call from the main thread): Python would
    otherwise restore their default action at its finalisation, still under way when a
    second Ctrl-C arrives.
    """
    for signum in STOP_SIGNALS:
        signal.signal(signum, signal.SIG_IGN)
    if node is not None:
        node.destroy_node()
    rclpy.try_shutdown()
