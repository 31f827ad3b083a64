"""
Start-up of the ``mount-analysis`` command: wall time and import time, and what it loads.

Each round runs, in fresh interpreters one after the other, the baseline ``python -c "import
numpy"`` (what any command of the package pays at least) and ``mount-analysis --help`` and
``mount-analysis tra CONFIG``; the figures are the medians over the rounds. ``-X importtime``
gives the cumulative import time of ``mount_analysis.cli.main`` and tells whether matplotlib,
tqdm or dask were imported at all.

Usage: ``python bench/bench_startup.py [--repeat N] [--config FILE]`` with the package installed
(the project venv).
"""

import argparse
from pathlib import Path
import statistics
import subprocess
import sys
import time

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'focalized.yaml'
# The console script's code, so that the module is imported under its own name.
COMMAND = [sys.executable, '-c',
           'import sys; from mount_analysis.cli.main import main; sys.exit(main())']
OPTIONAL = ('matplotlib', 'tqdm', 'dask')


def wall_time(command: list[str]) -> float:
    """Return the wall time (s) of one run of ``command``; fail when it fails."""
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True)
    return time.perf_counter() - start


def import_profile(arguments: list[str]) -> tuple[float, list[str]]:
    """Return the cumulative import time (s) of the CLI and the optional modules it loaded."""
    proc = subprocess.run([sys.executable, '-X', 'importtime'] + COMMAND[1:] + arguments,
                          check=True, capture_output=True, text=True)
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
    args = parser.parse_args()
    commands = {
        'python -c "import numpy"': [sys.executable, '-c', 'import numpy'],
        'mount-analysis --help': COMMAND + ['--help'],
        'mount-analysis tra CONFIG': COMMAND + ['tra', args.config],
    }
    times: dict[str, list[float]] = {name: [] for name in commands}
    for command in commands.values():  # warm the file cache
        wall_time(command)
    for _ in range(args.repeat):
        for name, command in commands.items():
            times[name].append(wall_time(command))
    baseline = statistics.median(times['python -c "import numpy"'])
    for name, values in times.items():
        median = statistics.median(values)
        print(f'{name}: {median * 1e3:.0f} ms wall (median of {args.repeat}), '
              f'{median / baseline:.2f}x the numpy baseline')
    for label, arguments in (('--help', ['--help']), ('tra', ['tra', args.config])):
        seconds, loaded = import_profile(arguments)
        print(f'-X importtime, mount-analysis {label}: mount_analysis.cli.main '
              f'{seconds * 1e3:.0f} ms cumulative; optional modules loaded: '
              f'{", ".join(loaded) or "none"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
