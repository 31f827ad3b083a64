"""
Benchmark of decouple and identify on the paper's engines: wall time of each example.

Each example runs with the package's batched central-difference Jacobians (one model
evaluation of 2n designs per Jacobian, the differential-evolution population in one call) and,
as the baseline measured in the same run, with scipy ``least_squares``' default 2-point finite
differences (one model evaluation per design). The best of ``--repeat`` rounds is reported,
with the designs evaluated and the batched calls made.

The examples:

- decouple ``config/focalized.yaml`` with the four mounts 20 mm high, their z tied together;
- decouple ``config/focalized_hydraulic.yaml`` on the m1/m2 damper y, z (m2.y = -m1.y);
- decouple the hydraulic engine with the default variables (four damper coordinates);
- an infeasible decouple (z in [-0.03, -0.02]: least squares, then differential evolution);
- identify inertia (+-10 %) and one angle from the model's own perturbed frequencies;
- identify ``config/v6_diesel.yaml`` from the paper's Table 2 (inertia +-5 %, the angles phi
  +-12 %; undamped and damped model frequencies), when that file exists.

Usage: ``python bench/bench_design.py [--repeat 5]``
"""

import argparse
from pathlib import Path
import time
from typing import Callable

from benchtools import BenchRun
from mount_analysis.design.decouple import solve
from mount_analysis.design.identify import identify_document
from mount_analysis.design.measurements import modal_data
from mount_analysis.params import configuration_from_parameters, load_parameters_file

CONFIG_DIR = Path(__file__).resolve().parents[1] / 'config'
MOUNTS = ('m1', 'm2', 'm3', 'm4')
TIED_Z = [f'mounts.{m}.position[2]=mounts.m1.position[2]' for m in MOUNTS[1:]]
DAMPERS = ['mounts.m1.damper_position[1]=-0.3:0', 'mounts.m1.damper_position[2]=-0.3:0',
           'mounts.m2.damper_position[2]=-0.3:0',
           'mounts.m2.damper_position[1]=-mounts.m1.damper_position[1]']
TABLE_2_HZ = ['4.17', '5.66', '6.47', '8.76', '-', '12.47']


def lowered():
    """Return the focalized engine with its mounts at z = -0.074."""
    flat = load_parameters_file(CONFIG_DIR / 'focalized.yaml')
    for mount in MOUNTS:
        flat[f'mounts.{mount}.position'][2] = -0.074
    return configuration_from_parameters(flat)


def decouple_case(config, specs: list[str]) -> Callable[[bool], tuple[str, int, int]]:
    """Return a runner of one decouple example: batched -> (outcome, designs, calls)."""
    def run(batched: bool) -> tuple[str, int, int]:
        outcome = solve(config, specs, batched=batched)
        residual = float(outcome.residual_after.max())
        verdict = 'decoupled' if outcome.success else 'infeasible'
        return f'{verdict}, residual {residual:.2g}', outcome.points, outcome.calls
    return run


def identify_case(config, specs: list[str], hz: list,
                  kind: str = 'undamped') -> Callable[[bool], tuple[str, int, int]]:
    """Return a runner of one identify example: batched -> (outcome, designs, calls)."""
    def run(batched: bool) -> tuple[str, int, int]:
        document = identify_document(config, specs, hz, frequencies=kind, batched=batched)
        after = document['after']['rms_frequency_error_percent']
        return (f'rms error {after:.2g} %', document['evaluations'],
                document['batched_calls'])
    return run


def examples() -> dict[str, Callable[[bool], tuple[str, int, int]]]:
    """Return the examples by name."""
    hydraulic = configuration_from_parameters(
        load_parameters_file(CONFIG_DIR / 'focalized_hydraulic.yaml'))
    truth = load_parameters_file(CONFIG_DIR / 'focalized_hydraulic.yaml')
    truth['body.inertia'][:3] = [1.65 * 1.05, 2.43 * 0.97, 2.54 * 1.04]
    truth['mounts.m1.orientation_deg'] = [33.0, 0.0, 0.0]
    frequencies = modal_data(configuration_from_parameters(truth).system.design(),
                             'undamped').frequency_hz[0]
    cases = {
        'decouple tied z (focalized)': decouple_case(
            lowered(), ['mounts.m1.position[2]=-0.15:-0.05'] + TIED_Z),
        'decouple m1/m2 dampers (hydraulic)': decouple_case(hydraulic, DAMPERS),
        'decouple default variables (hydraulic)': decouple_case(hydraulic, []),
        'decouple infeasible z (focalized)': decouple_case(
            lowered(), ['mounts.m1.position[2]=-0.03:-0.02'] + TIED_Z),
        'identify inertia + angle (hydraulic)': identify_case(
            hydraulic, [f'body.inertia[{i}]~10%' for i in range(3)]
            + ['mounts.m1.orientation_deg[0]=25:35'], list(frequencies)),
    }
    v6 = CONFIG_DIR / 'v6_diesel.yaml'
    if v6.is_file():
        config = configuration_from_parameters(load_parameters_file(v6))
        specs = [f'body.inertia[{i}]~5%' for i in range(3)] + [
            f'mounts.{name}.orientation_deg[1]~12%' for name in config.system.mount_names]
        for kind in ('undamped', 'damped'):
            name = f'identify V6 Table 2, {kind}'
            cases[name] = identify_case(config, specs, TABLE_2_HZ, kind)
    return cases


def best_time(run: Callable[[bool], tuple[str, int, int]], batched: bool,
              repeat: int) -> tuple[float, tuple[str, int, int]]:
    """Return the best wall time of ``repeat`` runs and the last run's result."""
    times = []
    for _ in range(repeat):
        started = time.perf_counter()
        result = run(batched)
        times.append(time.perf_counter() - started)
    return min(times), result


def main() -> None:
    """Run every example both ways and print a table."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--repeat', type=int, default=5, help='rounds per example (best)')
    args = parser.parse_args()
    bench_run = BenchRun(__file__)
    print(f'{"example":<48} {"result":<32} {"batched":>16} {"scipy 2-point":>18} '
          f'{"speed-up":>8}')
    for name, run in examples().items():
        fast, (verdict, points, calls) = best_time(run, True, args.repeat)
        slow, (_, slow_points, slow_calls) = best_time(run, False, args.repeat)
        print(f'{name:<48} {verdict:<32} {1e3 * fast:7.1f} ms {points:4d}/{calls:<3d} '
              f'{1e3 * slow:7.1f} ms {slow_points:4d}/{slow_calls:<4d} {slow / fast:7.1f}x')
        bench_run.figures[name] = {'result': verdict, 'batched_s': fast, 'scipy_2_point_s': slow,
                                   'designs': points, 'model_calls': calls}
    print('times: best of', args.repeat, 'rounds; n/m: designs evaluated / model calls')
    bench_run.write()


if __name__ == '__main__':
    main()
