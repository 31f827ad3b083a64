"""
Run-up of the hydraulic example at two torque amplitudes: the decouplers close and open.

config/focalized_hydraulic_dynamic.yaml (free decouplers of 0.5 mm half-gap on mounts 1 and 2),
order 2 over 600-3000 rpm at a constant crank torque of 20 N m (idle-like) and 300 N m
(tip-in-like), each speed solved by the harmonic balance at its own force
(mount_analysis.load_documents.config_run_up), against the linear run-up with the tracks always
engaged (dashed, scaled to the same torque). Top: m1's force along its compression axis per
N m of crank torque; bottom: m1's compression amplitude against the half-gap. Writes
docs/runup_amplitude.png.

Run: ``python docs/scripts/amplitude_runup.py``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mount_analysis.load_documents import config_run_up  # noqa: E402
from mount_analysis.params import configuration_from_parameters  # noqa: E402
from mount_analysis.params import load_parameters_file  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
TORQUES_NM = (20.0, 300.0)
ORDER = 2.0


def run_up(params: dict, torque: float, rpm: np.ndarray):
    """Return the order's run-up of ``params`` at a constant crank torque."""
    config = configuration_from_parameters(dict(params, **{
        'excitation.torque_amplitude': [torque]}))
    return config_run_up(config, rpm, [ORDER])


def main() -> None:
    """Draw m1's axial force per N m and its compression amplitude against rpm."""
    params = load_parameters_file(ROOT / 'config' / 'focalized_hydraulic_dynamic.yaml')
    gap = params['mounts.m1.decoupler_gap_m']
    linear_params = {name: value for name, value in params.items()
                     if not name.endswith('.decoupler_gap_m')}
    rpm = np.linspace(600.0, 3000.0, 241)
    linear = run_up(linear_params, 1.0, rpm)
    figure, (force, amplitude) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    force.plot(rpm, np.abs(linear.local_forces[0, :, 0, 2]), 'k--',
               label='linear (tracks always engaged)')
    for torque in TORQUES_NM:
        result = run_up(params, torque, rpm)
        label = f'{torque:g} N m, harmonic balance'
        force.plot(rpm, np.abs(result.local_forces[0, :, 0, 2]) / torque, label=label)
        amplitude.semilogy(rpm, 1e3 * result.mount_amplitude_m[0, :, 0], label=label)
    amplitude.axhline(1e3 * gap, color='k', linestyle=':', label='decoupler half-gap')
    force.set_ylabel('m1 |F_r| per N m (N / N m)')
    amplitude.set_ylabel('m1 compression amplitude (mm)')
    amplitude.set_xlabel(f'engine speed (rpm), order {ORDER:g}')
    force.legend()
    amplitude.legend()
    force.set_title('Run-up of focalized_hydraulic_dynamic at two torque amplitudes')
    for axes in (force, amplitude):
        axes.grid(True, which='both', alpha=0.3)
    figure.tight_layout()
    path = ROOT / 'docs' / 'runup_amplitude.png'
    figure.savefig(path, dpi=100)
    print(f'written {path}')


if __name__ == '__main__':
    main()
