"""
Synthetic multi-amplitude data of the example's hydraulic mount, and the fit-mount fit of it.

Mount m1 of config/focalized_hydraulic_dynamic.yaml (rubber k_a = 369.15 kN/m, c_a = 163 N s/m,
inertia track [400 kN/m, 4000 N s/m, 100 kg], free decoupler of 0.5 mm half-gap) given an
illustrative Payne softening of its rubber, payne = [0.6, 0.5 mm, 0.6] (the example config has
none), as K*(w, X) of mount_analysis.design.mount_fit.amplitude_dynamic_stiffness at four
compression amplitudes (0.2, 0.8, 2 and 5 mm; 20 frequencies of 1-50 Hz each), with a
measurement-like noise of 0.5 % on the real and on the imaginary part (seed 2008). These are
synthetic data, not a measurement. Writes docs/hydraulic_mount_m1_amplitudes.csv, then fits it
as ``mount-analysis fit-mount docs/hydraulic_mount_m1_amplitudes.csv --maxwell 0 --track
--plot docs/hydraulic_mount_amplitude_fit.png`` does and writes that figure.

Run from the repository root: ``python docs/scripts/hydraulic_mount_amplitudes.py``.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from mount_analysis.cli import main as cli
from mount_analysis.design.mount_fit import amplitude_dynamic_stiffness, mount_csv_text
from mount_analysis.params import load_configuration

ROOT = Path(__file__).resolve().parents[2]
CSV = 'docs/hydraulic_mount_m1_amplitudes.csv'
FIGURE = 'docs/hydraulic_mount_amplitude_fit.png'
PAYNE = (0.6, 5e-4, 0.6)
AMPLITUDES_M = (2e-4, 8e-4, 2e-3, 5e-3)
FREQUENCY_HZ = np.geomspace(1.0, 50.0, 20)
NOISE = 0.005
SEED = 2008


def main() -> None:
    """Write the synthetic curves, then fit them and draw data against fit."""
    os.chdir(ROOT)
    mount = load_configuration('config/focalized_hydraulic_dynamic.yaml').system.mounts[0]
    frequency, amplitude = (grid.ravel() for grid in np.meshgrid(FREQUENCY_HZ, AMPLITUDES_M))
    stiffness = amplitude_dynamic_stiffness(
        mount.stiffness[0], mount.damping[0], mount.maxwell_stiffness, mount.maxwell_damping,
        mount.track, mount.decoupler_gap_m, PAYNE, 2 * np.pi * frequency, amplitude)
    rng = np.random.default_rng(SEED)
    noise = 1 + NOISE * rng.standard_normal((2, stiffness.size))
    stiffness = stiffness.real * noise[0] + 1j * stiffness.imag * noise[1]
    header = ('# synthetic: mount m1 of config/focalized_hydraulic_dynamic.yaml with payne '
              f'{list(PAYNE)}, 0.5 % noise (docs/scripts/{Path(__file__).name})\n')
    Path(CSV).write_text(header + mount_csv_text(frequency, stiffness, amplitude),
                         encoding='utf-8')
    print(f'written {CSV}')
    cli.main(['fit-mount', CSV, '--maxwell', '0', '--track', '--quiet', '--plot', FIGURE])


if __name__ == '__main__':
    main()
