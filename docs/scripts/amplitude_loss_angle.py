"""
Dynamic stiffness and loss angle of the example's hydraulic mount at two amplitudes.

Mount m1 of config/focalized_hydraulic_dynamic.yaml (a free decoupler of 0.5 mm half-gap in
front of its inertia track) as K*(w, X) of mount_analysis.amplitude_models: at an idle-like
compression amplitude of 0.2 mm the decoupler bypasses the track, at 5 mm the track's damping
peak is back (the linear K*(w) drawn dashed). Writes docs/hydraulic_mount_amplitude.png.

Run: ``python docs/scripts/amplitude_loss_angle.py``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mount_analysis.amplitude_models import AmplitudeModels  # noqa: E402
from mount_analysis.mount_dynamics import axial_dynamic_stiffness, branch_stiffness  # noqa: E402
from mount_analysis.params import load_configuration  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
AMPLITUDES_M = (2e-4, 5e-3)


def main() -> None:
    """Draw |K*| and the loss angle of m1 against frequency at each amplitude."""
    mount = load_configuration(ROOT / 'config' / 'focalized_hydraulic_dynamic.yaml').system \
        .mounts[0]
    frequency = np.geomspace(1.0, 50.0, 300)
    omega = 2.0 * np.pi * frequency
    linear = axial_dynamic_stiffness(mount.stiffness[0], mount.damping[0],
                                     mount.maxwell_stiffness, mount.maxwell_damping,
                                     mount.track, omega)
    k, c, m = mount.track
    track = branch_stiffness(k, 1j * omega * c - omega ** 2 * m)[:, None]
    models = AmplitudeModels.of_mounts([mount])
    figure, (magnitude, angle) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    magnitude.semilogx(frequency, np.abs(linear) / 1e3, 'k--', label='linear K*(w)')
    angle.semilogx(frequency, np.degrees(np.angle(linear)), 'k--')
    for amplitude in AMPLITUDES_M:
        stiffness = linear + models.stiffness_change(np.full((omega.size, 1), amplitude),
                                                     track)[:, 0]
        label = f'X = {amplitude * 1e3:g} mm'
        magnitude.semilogx(frequency, np.abs(stiffness) / 1e3, label=label)
        angle.semilogx(frequency, np.degrees(np.angle(stiffness)))
    magnitude.set_ylabel('|K*| (kN/m)')
    angle.set_ylabel('loss angle (deg)')
    angle.set_xlabel('frequency (Hz)')
    magnitude.legend()
    magnitude.set_title(f'Mount m1, decoupler half-gap {mount.decoupler_gap_m * 1e3:g} mm')
    for axes in (magnitude, angle):
        axes.grid(True, which='both', alpha=0.3)
    figure.tight_layout()
    path = ROOT / 'docs' / 'hydraulic_mount_amplitude.png'
    figure.savefig(path, dpi=100)
    print(f'written {path}')


if __name__ == '__main__':
    main()
