"""
Helpers shared by the bench scripts: interleaved repeats, medians, ratios, and the JSON record.

These machines are noisy, so a figure is always a ratio of two timings made in the same run:
each repeat times the baseline and the candidate back to back, and the figures reported are
the medians over the repeats (of the per-item times and of the per-repeat ratios).

Every bench script records its run with :class:`BenchRun`: its figures, the machine (CPU model,
cores, Python, numpy, scipy), the load average before and after, the date and the command, as
JSON in ``bench/results/SCRIPT.json`` (or the directory named by ``MOUNT_ANALYSIS_BENCH_RESULTS``).
"""

from dataclasses import asdict, dataclass
from datetime import datetime, timezone
import json
import os
from pathlib import Path
import platform
import statistics
import sys
import time
from typing import Any, Callable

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


def median_per_call_us(function: Callable[[], object], repeats: int, rounds: int = 5) -> float:
    """Return the median over ``rounds`` rounds of the time per call (us), after one warm-up."""
    function()
    times = []
    for _ in range(rounds):
        start = time.perf_counter()
        for _ in range(repeats):
            function()
        times.append((time.perf_counter() - start) / repeats * 1e6)
    return float(statistics.median(times))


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


RESULTS_DIR = Path(__file__).resolve().parent / 'results'
RESULTS_DIR_VARIABLE = 'MOUNT_ANALYSIS_BENCH_RESULTS'


def cpu_model() -> str:
    """Return the CPU's model name (``/proc/cpuinfo``; the platform's name elsewhere)."""
    try:
        with open('/proc/cpuinfo') as cpuinfo:
            for line in cpuinfo:
                if line.startswith('model name'):
                    return line.split(':', 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine_info() -> dict[str, Any]:
    """Return the machine a figure was measured on: CPU model, cores, Python, numpy, scipy."""
    return {'cpu_model': cpu_model(), 'cores': os.cpu_count(),
            'python': platform.python_version(), 'numpy': np.__version__,
            'scipy': scipy.__version__, 'platform': platform.platform()}


def machine() -> str:
    """Return one line naming the CPU, the core count and the Python/numpy/scipy versions."""
    info = machine_info()
    return (f'{info["cpu_model"]}, {info["cores"]} CPUs; Python {info["python"]}, '
            f'numpy {info["numpy"]}, scipy {info["scipy"]}')


def json_value(value: Any) -> Any:
    """Return a JSON value for what ``json`` cannot write itself (numpy scalars and arrays)."""
    return value.tolist() if hasattr(value, 'tolist') else str(value)


class BenchRun:
    """
    The record of one bench run, written as JSON when the run is done.

    Made when the script starts (the load average and the date are taken then); the script
    puts its figures into :attr:`figures` (JSON values: numbers, strings, lists, dicts) and
    calls :meth:`write` at the end, which adds the load average after the run.

    Parameters
    ----------
    script : str
        The bench script's ``__file__``: its name names the JSON file.

    """

    def __init__(self, script: str) -> None:
        self.name = Path(script).stem
        self.figures: dict[str, Any] = {}
        self._load_before = os.getloadavg()
        self._date = datetime.now(timezone.utc).isoformat(timespec='seconds')
        self._command = ' '.join(['python', *sys.argv])

    def compared(self, key: str, comparison: Comparison) -> Comparison:
        """Record a :class:`Comparison` under ``key`` (seconds per item, ratio); return it."""
        self.figures[key] = asdict(comparison)
        return comparison

    def document(self) -> dict[str, Any]:
        """Return the record: figures, machine, load before and after, date and command."""
        return {'bench': self.name, 'figures': self.figures, 'machine': machine_info(),
                'load': {'before': list(self._load_before), 'after': list(os.getloadavg())},
                'date': self._date, 'command': self._command}

    def write(self, directory: Path | None = None) -> Path:
        """Write the record to ``DIRECTORY/NAME.json``, say where, and return the path."""
        directory = Path(directory or os.environ.get(RESULTS_DIR_VARIABLE) or RESULTS_DIR)
        directory.mkdir(parents=True, exist_ok=True)
        path = directory / f'{self.name}.json'
        path.write_text(json.dumps(self.document(), indent=2, default=json_value) + '\n')
        print(f'results: {path}', flush=True)
        return path
