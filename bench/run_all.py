"""
Run every bench script (bench/bench_*.py) one after the other and print all their figures.

Usage: ``python bench/run_all.py [--quick]`` with the package installed (the project venv:
``bash scripts/setup_venv.sh`` then ``.venv/bin/python bench/run_all.py``).
Each script runs in its own process with this interpreter and records its run as JSON in
bench/results/ (``benchtools.BenchRun``); a failing script is reported and the others still
run. ``--quick`` passes smaller sizes to the longer scripts (a smoke run: the figures are then
less reliable).
"""

import argparse
from pathlib import Path
import subprocess
import sys
import time

BENCH_DIR = Path(__file__).resolve().parent
REPO_ROOT = BENCH_DIR.parent
QUICK_ARGUMENTS = {
    'bench_analysis.py': ['--batch', '200', '--repeat', '3'],
    'bench_montecarlo.py': ['--samples', '20000', '--loop-designs', '500', '--repeat', '3'],
    'bench_corners.py': ['--repeat', '3'],
    'bench_frf.py': ['--frequencies', '2000', '--repeat', '3'],
    'bench_time_response.py': ['--duration', '0.1', '--repeat', '3'],
    'bench_replay_memory.py': ['--quick'],
    'bench_replay_bomb.py': [],
    'bench_stream_during_decouple.py': ['--quick'],
    'bench_simulation_step.py': ['--messages', '5000', '--rounds', '3'],
    'bench_node_rate.py': ['--duration', '5', '--rates', '1000,2000'],
    'bench_robustness_floor.py': ['--samples', '50000', '--rounds', '3'],
    'bench_codec.py': ['--messages', '2000', '--rounds', '3', '--calls', '200'],
}
TIMEOUT_S = 1800


def main() -> int:
    """Run the scripts; return 1 when any of them failed."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--quick', action='store_true', help='smaller sizes (smoke run)')
    args = parser.parse_args()
    failed = []
    for script in sorted(BENCH_DIR.glob('bench_*.py')):
        extra = QUICK_ARGUMENTS.get(script.name, []) if args.quick else []
        print(f'\n=== {script.name} {" ".join(extra)}'.rstrip(), flush=True)
        start = time.perf_counter()
        try:
            status = subprocess.run([sys.executable, str(script)] + extra, cwd=REPO_ROOT,
                                    timeout=TIMEOUT_S).returncode
        except subprocess.TimeoutExpired:
            status = 'timeout'
        print(f'=== {script.name}: {"ok" if status == 0 else f"FAILED ({status})"} in '
              f'{time.perf_counter() - start:.0f} s', flush=True)
        if status != 0:
            failed.append(script.name)
    print(f'\n{len(failed)} of {len(list(BENCH_DIR.glob("bench_*.py")))} bench scripts failed'
          + (f': {", ".join(failed)}' if failed else ''))
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
