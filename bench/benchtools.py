"""
Timing helpers shared by the bench scripts: interleaved repeats, medians and ratios.

These machines are noisy, so a figure is always a ratio of two timings made in the same run:
each repeat times the baseline and the candidate back to back, and the figures reported are
the medians over the repeats (of the per-item times and of the per-repeat ratios).
"""

from dataclasses import dataclass
import os
import platform
import statistics
import time
from typing import Callable

import numpy as np
import scipy


@dataclass(frozen=True)
class Comparison:
    """Median per-item times of a baseline and a candidate, and their median ratio."""

    baseline_s: float
    candidate_s: float
    ratio: float

    def line(self, what: str, baseline: str, candidate: str, unit: str = 'design') -> str:
        """Return one report line: both per-item times and the speed-up."""
        return (f'{what}: {candidate} {format_time(self.candidate_s)}/{unit}, '
                f'{baseline} {format_time(self.baseline_s)}/{unit}: '
                f'{self.ratio:.1f}x faster than {baseline}')


def format_time(seconds: float) -> str:
    """Format a duration with a readable unit."""
    for unit, scale in (('s', 1.0), ('ms', 1e-3), ('us', 1e-6)):
        if seconds >= scale:
            return f'{seconds / scale:.3g} {unit}'
    return f'{seconds / 1e-9:.3g} ns'


def elapsed(function: Callable[[], object],
            clock: Callable[[], float] = time.perf_counter) -> float:
    """Return the time of one call (s) by ``clock`` (wall time by default)."""
    start = clock()
    function()
    return clock() - start


def compare(baseline: Callable[[], object], baseline_items: int,
            candidate: Callable[[], object], candidate_items: int,
            repeat: int = 5, clock: Callable[[], float] = time.perf_counter) -> Comparison:
    """
    Time a baseline and a candidate in alternation and return the medians.

    Parameters
    ----------
    baseline, candidate : callable
        Each call processes ``*_items`` items (designs, frequencies, ...).
    baseline_items, candidate_items : int
        Items per call, so that a baseline loop over a subset can be extrapolated per item.
    repeat : int
        Number of alternating rounds (after one warm-up call of each).
    clock : callable
        The timer: ``time.perf_counter`` (wall, default) or ``time.process_time`` (CPU).

    Returns
    -------
    Comparison

    """
    baseline()
    candidate()
    base_times, cand_times, ratios = [], [], []
    for _ in range(repeat):
        base = elapsed(baseline, clock) / baseline_items
        cand = elapsed(candidate, clock) / candidate_items
        base_times.append(base)
        cand_times.append(cand)
        ratios.append(base / cand)
    return Comparison(statistics.median(base_times), statistics.median(cand_times),
                      statistics.median(ratios))


def machine() -> str:
    """Return one line naming the CPU, the core count and the Python/numpy/scipy versions."""
    model = platform.processor() or platform.machine()
    try:
        with open('/proc/cpuinfo') as cpuinfo:
            for line in cpuinfo:
                if line.startswith('model name'):
                    model = line.split(':', 1)[1].strip()
                    break
    except OSError:
        pass
    return (f'{model}, {os.cpu_count()} CPUs; Python {platform.python_version()}, '
            f'numpy {np.__version__}, scipy {scipy.__version__}')
