"""
Time response: the exact zero-order-hold path vs scipy's solve_ivp, at matching accuracy.

The response of the focalized hydraulic engine to a 1 N m s torque impulse (the paper's
Figs. 4-5: free vibration from dq/dt(0+) = M^-1 T), sampled every ``--dt`` for ``--duration``.

- candidate: ``response.impulse_response`` (``sampled_response``: one matrix exponential, then
  x_(k+1) = Phi x_k at every sample), exact for piecewise-constant input;
- baseline: ``scipy.integrate.solve_ivp`` (RK45 and DOP853 with dense output at the samples)
  at several tolerances.

Both are compared with a reference from the eigen-decomposition of the state matrix,
x(t) = V exp(S t) V^-1 x0 (no matrix exponential, no time stepping). The error is the largest
|q - q_ref| over all samples and dofs, relative to the largest |q_ref|. "Matching accuracy":
the time ratio is reported against the solve_ivp run whose error comes closest to the ZOH
error (they never reach it), and against every other run.

Usage: ``python bench/bench_time_response.py [--duration S] [--dt S] [--repeat R]``
"""

import argparse
from pathlib import Path
import statistics

from benchtools import BenchRun, elapsed, format_time, machine
from mount_analysis.params import load_configuration
from mount_analysis.response import impulse_response, state_space
import numpy as np
from scipy.integrate import solve_ivp

REPO_ROOT = Path(__file__).resolve().parents[1]
SETTINGS = (('RK45', 1e-6), ('RK45', 1e-9), ('DOP853', 1e-9), ('DOP853', 1e-12),
            ('DOP853', 1e-13))


def main() -> None:
    """Print the errors and the time ratios."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--config', default=str(REPO_ROOT / 'config' / 'focalized_hydraulic.yaml'))
    parser.add_argument('--duration', type=float, default=0.5)
    parser.add_argument('--dt', type=float, default=1e-4)
    parser.add_argument('--repeat', type=int, default=5)
    args = parser.parse_args()
    bench_run = BenchRun(__file__)
    matrices = load_configuration(args.config).system.matrices()
    system, _ = state_space(matrices.M, matrices.K, matrices.C)
    steps = int(round(args.duration / args.dt))
    t = args.dt * np.arange(steps + 1)
    initial = np.zeros(12)
    initial[6:] = np.linalg.solve(matrices.M, matrices.T)
    poles, vectors = np.linalg.eig(system)
    modal = np.linalg.solve(vectors, initial.astype(complex))
    reference = ((vectors[:6] * modal) @ np.exp(poles[:, None] * t[None, :])).real.T
    scale = np.max(np.abs(reference))

    def zoh() -> np.ndarray:
        return impulse_response(matrices, args.duration, args.dt).q

    def integrate(method: str, rtol: float):
        def run() -> np.ndarray:
            solution = solve_ivp(lambda _, x: system @ x, (0.0, t[-1]), initial, method=method,
                                 t_eval=t, rtol=rtol, atol=rtol * np.abs(initial).max() * 1e-3)
            return solution.y[:6].T
        return run

    def error(q: np.ndarray) -> float:
        return float(np.max(np.abs(q - reference)) / scale)

    zoh_error = error(zoh())
    runs = [(method, rtol, integrate(method, rtol)) for method, rtol in SETTINGS]
    errors = [error(run()) for _, _, run in runs]
    zoh_times, ivp_times = [], [[] for _ in runs]
    for _ in range(args.repeat):
        for times, (_, _, run) in zip(ivp_times, runs):
            zoh_times.append(elapsed(zoh))
            times.append(elapsed(run))
    zoh_time = statistics.median(zoh_times)
    print(f'# bench_time_response ({machine()})')
    print(f'impulse response, {steps} samples of {args.dt:g} s; reference: eigen-decomposition '
          f'of the state matrix; median of {args.repeat} alternating rounds')
    print(f'exact ZOH (sampled_response): {format_time(zoh_time)}, error {zoh_error:.1e}')
    closest = min(range(len(runs)), key=lambda i: abs(np.log10(errors[i] / zoh_error)))
    for i, (method, rtol, _) in enumerate(runs):
        time_i = statistics.median(ivp_times[i])
        mark = '  <- closest accuracy' if i == closest else ''
        print(f'solve_ivp {method} rtol {rtol:.0e}: {format_time(time_i)}, error '
              f'{errors[i]:.1e}: time ratio solve_ivp/ZOH {time_i / zoh_time:.1f}x{mark}')
        key = f'solve_ivp {method} rtol {rtol:.0e}'
        bench_run.figures[key] = {'seconds': time_i, 'error': errors[i]}
    bench_run.figures['zoh'] = {'seconds': zoh_time, 'error': zoh_error, 'samples': steps}
    bench_run.write()


if __name__ == '__main__':
    main()
