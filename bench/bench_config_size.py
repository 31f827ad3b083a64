"""
The command line's time on a 10 MB parameters file, against the shipped config.

A shared robot parameters file holds many nodes' sections; the CLI reads only its own. The
large file is the shipped focalized config plus other nodes' sections up to just under the
reader's size cap (10 MiB). Figures: ``mount-analysis tra FILE`` wall time as a process for
both files (start-up included), and the in-process read of the large file with the package's
reader (values built from the C parser's events in the pass that refuses anchors, aliases
and deep nesting) against PyYAML's ``yaml.safe_load`` (pure Python, what the reader used
before) of the same text.

Usage: ``python bench/bench_config_size.py [--repeat R]``
"""

import argparse
from pathlib import Path
import subprocess
import sys
import tempfile

from benchtools import BenchRun, elapsed, format_time, machine
from mount_analysis.parameter_files import LOADER, MAX_FILE_BYTES, parameters_from_yaml
import yaml

REPO_ROOT = Path(__file__).resolve().parents[1]
CONFIG = REPO_ROOT / 'config' / 'focalized.yaml'


def large_config(target_bytes: int) -> str:
    """Return the focalized config followed by other nodes' sections up to ``target_bytes``."""
    parts = [CONFIG.read_text(encoding='utf-8')]
    size = len(parts[0])
    node = 0
    while True:
        lines = [f'camera_driver_{node}:', '  ros__parameters:']
        lines += [f'    gain_{i}: [{i}.5, {i}.25, {i}.125]' for i in range(2000)]
        block = '\n'.join(lines) + '\n'
        if size + len(block) > target_bytes:
            return ''.join(parts)
        parts.append(block)
        size += len(block)
        node += 1


def cli_seconds(path: Path) -> float:
    """Return the wall time of ``mount-analysis tra PATH`` as a process."""
    def run() -> None:
        result = subprocess.run([sys.executable, '-m', 'mount_analysis.cli.main', 'tra',
                                 str(path)], capture_output=True, text=True)
        assert result.returncode in (0, 1), result.stderr

    return elapsed(run)


def median(values: list[float]) -> float:
    """Return the median of a list."""
    ordered = sorted(values)
    return ordered[len(ordered) // 2]


def main() -> None:
    """Print the CLI's times and the reader's ratio."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--repeat', type=int, default=3)
    args = parser.parse_args()
    run = BenchRun(__file__)
    print(machine())
    text = large_config(MAX_FILE_BYTES - 1024)
    with tempfile.TemporaryDirectory() as directory:
        path = Path(directory) / 'large.yaml'
        path.write_text(text, encoding='utf-8')
        small, large = [], []
        for _ in range(args.repeat):
            small.append(cli_seconds(CONFIG))
            large.append(cli_seconds(path))
    megabytes = len(text.encode('utf-8')) / 1e6
    print(f'mount-analysis tra: {megabytes:.1f} MB config {format_time(median(large))}, '
          f'shipped config ({CONFIG.stat().st_size / 1e3:.1f} kB) {format_time(median(small))}: '
          f'{median(large) / median(small):.1f}x the time')
    reader = median([elapsed(lambda: parameters_from_yaml(text))
                     for _ in range(args.repeat)])
    pure = median([elapsed(lambda: yaml.load(text, Loader=yaml.SafeLoader))  # noqa: S506
                   for _ in range(max(1, args.repeat // 2))])
    print(f'reading the {megabytes:.1f} MB file in-process: package reader '
          f'(one pass over the {LOADER.__name__} events) {format_time(reader)}, pure-Python '
          f'yaml.safe_load {format_time(pure)}: {pure / reader:.1f}x faster')
    run.figures.update(config_mb=megabytes, cli_large_s=median(large), cli_shipped_s=median(small),
                       reader_s=reader, pure_python_safe_load_s=pure)
    run.write()


if __name__ == '__main__':
    main()
