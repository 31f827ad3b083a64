"""
Peak memory of ``replay FILE --check`` against the length of the log.

Node-like logs (torque at 1 kHz, each message with its ``~/response`` and four mount forces:
six messages per torque message; ``test/synthetic_log.py``) of several lengths are written,
then ``python -m mount_analysis.cli.replay FILE --check --json`` runs in a child process and
its peak resident set size (``ru_maxrss``) is read.  The baseline, measured in the same run,
is the same command on the shortest log; a check whose memory is bounded gives ratios near 1.

Usage: ``python bench/bench_replay_memory.py [--messages 10000 100000 1000000]``
(``--messages`` counts every message of the log, all topics).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import subprocess
import sys
import tempfile
import time

REPO_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT / 'test'))

from benchtools import BenchRun  # noqa: E402
from synthetic_log import write_node_log  # noqa: E402

MESSAGES_PER_STEP = 6
LIMIT_MB = 200.0


def check_peak_mb(path: Path) -> tuple[float, float, dict]:
    """Run ``replay --check`` on ``path`` in a child; return peak RSS (MB), seconds, result."""
    command = [sys.executable, '-c',
               'import resource, sys\n'
               'from mount_analysis.cli import replay\n'
               'code = replay.main(sys.argv[1:])\n'
               'print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, file=sys.stderr)\n'
               'sys.exit(code)\n',
               str(path), '--check', '--json', '--no-progress']
    started = time.monotonic()
    done = subprocess.run(command, capture_output=True, text=True)
    seconds = time.monotonic() - started
    if done.returncode != 0:
        raise SystemExit(f'replay --check failed ({done.returncode}): {done.stderr[-2000:]}')
    peak_kib = int(done.stderr.strip().splitlines()[-1])
    return peak_kib / 1024.0, seconds, json.loads(done.stdout)['check']


def main() -> None:
    """Write the logs, measure, print one line per length."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--messages', type=int, nargs='+', default=[10000, 100000, 1000000])
    parser.add_argument('--quick', action='store_true', help='10k and 100k messages only')
    options = parser.parse_args()
    run = BenchRun(__file__)
    counts = [10000, 100000] if options.quick else sorted(options.messages)
    print(f'replay --check peak RSS vs log length (baseline: the {counts[0]:,}-message log, '
          f'same run); limit {LIMIT_MB:.0f} MB')
    baseline = None
    with tempfile.TemporaryDirectory(prefix='bench_replay_') as directory:
        for count in counts:
            path = Path(directory) / f'log_{count}.mcap'
            write_node_log(path, count // MESSAGES_PER_STEP)
            size_mb = path.stat().st_size / 1e6
            peak, seconds, result = check_peak_mb(path)
            baseline = baseline or peak
            verdict = 'met' if peak < LIMIT_MB else 'NOT met'
            print(f'  {count:>9,} messages ({count // MESSAGES_PER_STEP:,} torque, '
                  f'{size_mb:.1f} MB file): peak {peak:.1f} MB, {peak / baseline:.2f}x the '
                  f'baseline, {seconds:.1f} s, check ok={result["ok"]} '
                  f'compared={result["compared"]:,}; < {LIMIT_MB:.0f} MB: {verdict}')
            run.figures[f'{count}_messages'] = {'peak_mb': peak, 'seconds': seconds,
                                                'file_mb': size_mb, 'check': result}
            path.unlink()
    run.write()


if __name__ == '__main__':
    main()
