"""
Peak memory of ``replay`` on a decompression bomb: a 30 kB MCAP file of one 600 MB zstd chunk.

Three child processes, each's peak resident set size (``ru_maxrss``) read after it ends:

- baseline: ``replay --check`` of a short node-like log (``test/synthetic_log.py``), the
  memory replay needs anyway;
- bomb: ``replay`` and ``replay --check`` of the bomb, which the reader refuses before
  decompressing (its chunk declares more than ``MAX_CHUNK_BYTES``);
- unbounded: the bomb's chunk decompressed by mcap's own ``breakup_chunk`` (what the reader did
  before it checked the size), for comparison.

Usage: ``python bench/bench_replay_bomb.py [--megabytes 600]``; prints one line per case and
writes the figures with the machine and its load as JSON (``benchtools.BenchRun``).
"""

from __future__ import annotations

import argparse
from pathlib import Path
import subprocess
import sys
import tempfile

REPO_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT / 'test'))

from benchtools import BenchRun  # noqa: E402
from synthetic_log import write_decompression_bomb, write_node_log  # noqa: E402

REPLAY = ('import resource, sys\n'
          'from mount_analysis.cli import replay\n'
          'code = replay.main(sys.argv[1:])\n'
          'print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, file=sys.stderr)\n'
          'sys.exit(code)\n')
UNBOUNDED = ('import resource, sys\n'
             'from mcap.data_stream import ReadDataStream\n'
             'from mcap.stream_reader import StreamReader\n'
             'from mcap.records import Chunk\n'
             'from mcap.stream_reader import get_chunk_data_stream\n'
             'for record in StreamReader(open(sys.argv[1], "rb"), skip_magic=False,'
             ' emit_chunks=True).records:\n'
             '    if isinstance(record, Chunk):\n'
             '        get_chunk_data_stream(record)\n'
             'print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, file=sys.stderr)\n')


def peak_mb(script: str, *arguments: str) -> tuple[float, int, str]:
    """Run ``python -c script ARGS``; return its peak RSS (MB), exit code, last stderr line."""
    done = subprocess.run([sys.executable, '-c', script, *arguments], capture_output=True,
                          text=True, cwd=REPO_ROOT, timeout=600)
    lines = done.stderr.strip().splitlines()
    try:
        peak = int(lines[-1]) / 1024.0
    except (IndexError, ValueError):
        raise SystemExit(f'no peak reported ({done.returncode}): {done.stderr[-2000:]}')
    return peak, done.returncode, lines[-2] if len(lines) > 1 else ''


def main() -> None:
    """Write the files, measure, print and write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--megabytes', type=int, default=600,
                        help='zeros in the bomb\'s chunk (MB, default 600)')
    options = parser.parse_args()
    run = BenchRun(__file__)
    results = {}
    with tempfile.TemporaryDirectory(prefix='bench_bomb_') as directory:
        log = Path(directory) / 'log.mcap'
        bomb = Path(directory) / 'bomb.mcap'
        write_node_log(log, 1000)
        write_decompression_bomb(bomb, options.megabytes * 1_000_000)
        size_kb = bomb.stat().st_size / 1e3
        print(f'replay peak RSS on a {size_kb:.0f} kB file of one {options.megabytes} MB zstd '
              'chunk (baseline: replay --check of a 1,000-step node log, same run)')
        cases = {
            'baseline_check_of_a_node_log': (REPLAY, str(log), '--check', '--no-progress'),
            'bomb_summary': (REPLAY, str(bomb), '--no-progress'),
            'bomb_check': (REPLAY, str(bomb), '--check', '--no-progress'),
            'bomb_unbounded_mcap_decompression': (UNBOUNDED, str(bomb)),
        }
        for name, (script, *arguments) in cases.items():
            peak, code, message = peak_mb(script, *arguments)
            results[name] = {'peak_rss_mb': peak, 'exit_code': code, 'stderr': message}
    baseline = results['baseline_check_of_a_node_log']['peak_rss_mb']
    for name, result in results.items():
        result['ratio_to_baseline'] = result['peak_rss_mb'] / baseline
        print(f'  {name}: peak {result["peak_rss_mb"]:.0f} MB '
              f'({result["ratio_to_baseline"]:.2f}x the baseline), exit {result["exit_code"]}'
              + (f': {result["stderr"]}' if result['exit_code'] else ''))
    run.figures.update({'bomb_file_bytes': int(size_kb * 1e3),
                        'chunk_megabytes': options.megabytes, 'results': results})
    run.write()


if __name__ == '__main__':
    main()
