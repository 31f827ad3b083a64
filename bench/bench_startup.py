"""
Start-up of the ``mount-analysis`` command: wall time and import time, and what it loads.

Each round runs, in fresh interpreters one after the other, the baseline ``python -c "import
numpy"`` (what any command of the package pays at least), ``mount-analysis --help`` and
``mount-analysis tra CONFIG``; with ``--against DIR`` also the same two commands from the
package sources in DIR (e.g. an older checkout), so that both are timed in the same run. The
figures are the medians over the rounds. ``-X importtime`` (median of three runs) gives the
cumulative import time of ``mount_analysis.cli.main`` and tells whether matplotlib, tqdm or
dask were imported at all.

Usage: ``python bench/bench_startup.py [--repeat N] [--config FILE] [--against DIR]`` with the
package installed (the project venv).
"""

import argparse
import atexit
import os
from pathlib import Path
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

from benchtools import BenchRun

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'focalized.yaml'
# The console script's code, so that the module is imported under its own name.
CLI = 'import sys; from mount_analysis.cli.main import main; sys.exit(main())'
OPTIONAL = ('matplotlib', 'tqdm', 'dask')
PROFILE_REPEAT = 3  # -X importtime runs per command; the median is reported


# ``python -c`` puts the working directory first on sys.path: run from an empty one, so that
# the package comes from the installation or from --against, never from the current directory.
WORKDIR = tempfile.mkdtemp(prefix='bench_startup_')
atexit.register(shutil.rmtree, WORKDIR, ignore_errors=True)


def environment(source: str | None) -> dict[str, str]:
    """Return the environment that imports the package from ``source`` (None: installed)."""
    env = dict(os.environ)
    if source:
        env['PYTHONPATH'] = source
    return env


def wall_time(command: list[str], source: str | None) -> float:
    """Return the wall time (s) of one run of ``command``; fail when it fails."""
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True, env=environment(source),
                   cwd=WORKDIR)
    return time.perf_counter() - start


def import_profile(arguments: list[str], source: str | None) -> tuple[float, list[str]]:
    """Return the cumulative import time (s) of the CLI and the optional modules it loaded."""
    proc = subprocess.run([sys.executable, '-X', 'importtime', '-c', CLI] + arguments,
                          check=True, capture_output=True, text=True, env=environment(source),
                          cwd=WORKDIR)
    total_us, loaded = 0, []
    for line in proc.stderr.splitlines():
        fields = [field.strip() for field in line.split('|')]
        if len(fields) != 3 or not fields[1].isdigit():
            continue
        if fields[2] == 'mount_analysis.cli.main':
            total_us = int(fields[1])
        if fields[2] in OPTIONAL:
            loaded.append(fields[2])
    return total_us * 1e-6, loaded


def main() -> int:
    """Measure and print the start-up figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--repeat', type=int, default=7, help='rounds (default 7)')
    parser.add_argument('--config', default=str(CONFIG), help='CONFIG of the tra run')
    parser.add_argument('--against', metavar='DIR',
                        help='also time the package sources in DIR (a checkout) in each round')
    args = parser.parse_args()
    run = BenchRun(__file__)
    sources = {'installed': None} | ({f'from {args.against}': args.against}
                                     if args.against else {})
    runs = {('baseline', None): ([sys.executable, '-c', 'import numpy'], None)}
    for label, source in sources.items():
        runs[('--help', label)] = ([sys.executable, '-c', CLI, '--help'], source)
        runs[('tra', label)] = ([sys.executable, '-c', CLI, 'tra', args.config], source)
    times: dict[tuple[str, str | None], list[float]] = {key: [] for key in runs}
    for command, source in runs.values():  # warm the file cache
        wall_time(command, source)
    for _ in range(args.repeat):
        for key, (command, source) in runs.items():
            times[key].append(wall_time(command, source))
    baseline = statistics.median(times[('baseline', None)])
    print(f'python -c "import numpy": {baseline * 1e3:.0f} ms wall (median of {args.repeat})')
    for (what, label), values in times.items():
        if what == 'baseline':
            continue
        median = statistics.median(values)
        profiles = [import_profile(runs[(what, label)][0][3:], runs[(what, label)][1])
                    for _ in range(PROFILE_REPEAT)]
        seconds, loaded = statistics.median(p[0] for p in profiles), profiles[0][1]
        print(f'mount-analysis {what} ({label}): {median * 1e3:.0f} ms wall, '
              f'{median / baseline:.2f}x the numpy baseline; -X importtime of '
              f'mount_analysis.cli.main {seconds * 1e3:.0f} ms; optional modules loaded: '
              f'{", ".join(loaded) or "none"}')
        run.figures[f'{what} ({label})'] = {'wall_s': median, 'numpy_baseline_s': baseline,
                                            'import_s': seconds, 'optional_loaded': loaded}
    run.write()
    return 0


if __name__ == '__main__':
    sys.exit(main())
