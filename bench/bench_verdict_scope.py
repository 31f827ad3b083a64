"""
Cost of saying where a verdict holds: ``~/get_tra_status`` with and without the scope.

For config/focalized_hydraulic_dynamic.yaml (inertia tracks, free decouplers), measured in the
same run:

- baseline: ``analyse`` of the configuration (what ``~/get_tra_status`` and the node's first
  TRA diagnostics cost before, the document itself being a few dictionary entries);
- candidate: ``tra_document(analyse(config))``, whose ``holds`` entry samples the band at
  ``verdict_scope.SCOPE_POINTS`` frequencies and refines each edge in two passes, linear and
  at a torque amplitude of 20 N m (the harmonic balance).

The scope is computed once per model (``Analysis.scope`` is cached), so the node pays it once
per parameter change, not per request or per diagnostics period.

Usage: ``python bench/bench_verdict_scope.py [--repeat R]``
"""

import argparse
from dataclasses import replace
from pathlib import Path

from benchtools import BenchRun, compare, format_time, machine
from mount_analysis.analysis import analyse
from mount_analysis.documents import tra_document
from mount_analysis.params import load_configuration
from mount_analysis.verdict_scope import EDGE_PASSES, EDGE_SUBDIVISIONS, SCOPE_POINTS

REPO_ROOT = Path(__file__).resolve().parents[1]
TORQUES_NM = (0.0, 20.0)


def main() -> None:
    """Print the analysis with and without the scope, and their ratio."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--repeat', type=int, default=9)
    args = parser.parse_args()
    run = BenchRun(__file__)
    shipped = load_configuration(REPO_ROOT / 'config' / 'focalized_hydraulic_dynamic.yaml')
    print(machine())
    print(f'scope: {SCOPE_POINTS} samples, {EDGE_PASSES} passes of {EDGE_SUBDIVISIONS} per edge')
    for torque in TORQUES_NM:
        config = replace(shipped, settings=replace(shipped.settings,
                                                   torque_amplitude_nm=torque))
        result = compare(lambda: analyse(config), 1, lambda: tra_document(analyse(config)), 1,
                         args.repeat)
        cost = 1.0 / result.ratio
        print(f'{"linear" if not torque else f"{torque:g} N m"}: analyse '
              f'{format_time(result.baseline_s)}, tra/1 with its scope '
              f'{format_time(result.candidate_s)} ({cost:.2f}x; the scope alone '
              f'{format_time(result.candidate_s - result.baseline_s)})')
        run.compared(f'analyse_vs_tra_document_with_scope_{torque:g}_nm', result)
    run.figures['scope_points'] = SCOPE_POINTS
    run.write()


if __name__ == '__main__':
    main()
