"""
Warnings of the torque path at most once per period, decided before rclpy's logger is called.

rclpy checks ``throttle_duration_sec`` only after its logger has found the caller (an
``inspect`` walk with file-system calls): most of a millisecond per call even when the message
is then suppressed, so a stream of bad torque messages at 1 kHz would take most of the node's
time. :class:`Throttle` answers "log this now?" in under a microsecond
(``python bench/bench_codec.py`` measures both).
"""

from __future__ import annotations

import time
from typing import Callable

WARNING_PERIOD_S = 5.0


class Throttle:
    """
    Say whether a message of a given kind is due: the first one, then one per period.

    Parameters
    ----------
    period_s : float
        Shortest time between two messages of one kind (s).
    clock : callable
        Returns the time in seconds (monotonic).

    """

    def __init__(self, period_s: float = WARNING_PERIOD_S,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self._period_s = period_s
        self._clock = clock
        self._last: dict[str, float] = {}

    def due(self, kind: str) -> bool:
        """Return True (and start a new period) when a message of ``kind`` may be logged."""
        now = self._clock()
        last = self._last.get(kind)
        if last is not None and now - last < self._period_s:
            return False
        self._last[kind] = now
        return True
