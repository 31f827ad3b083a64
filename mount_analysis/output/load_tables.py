"""
Tables of the static load cases (``mount_analysis/static/1``) and of run-ups (``runup/1``).

Like :mod:`mount_analysis.output.tables`: built from the JSON documents, so the text and the
JSON show the same numbers.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mount_analysis.output.tables import number, Table, vector


def displacement_text(displacement: list[float]) -> str:
    """Return q as ``x, y, z`` in mm and ``theta_x, theta_y, theta_z`` in deg."""
    return (f'translation {vector(displacement[:3], 4, 1e3)} mm, rotation '
            f'{vector(np.degrees(displacement[3:]), 4)} deg')


def load_case_table(case: dict[str, Any]) -> Table:
    """Return one load case: each mount's deflection and force along p, q, r, its share."""
    rows = []
    for name, mount in case['mounts'].items():
        rows.append([name, *(number(1e3 * v, 4) for v in mount['deflection_local']),
                     *(number(v, 4) for v in mount['force_local']),
                     number(100.0 * mount['weight_share'], 4)])
    total = np.sum([m['weight_share'] for m in case['mounts'].values()])
    rows.append(['sum', '', '', '', '', '', '', number(100.0 * total, 4)])
    return Table.build(['mount', 'd_p (mm)', 'd_q (mm)', 'd_r (mm)', 'F_p (N)', 'F_q (N)',
                        'F_r (N)', 'weight share (%)'], rows)


def runup_peaks_table(runup: dict[str, Any]) -> Table:
    """Return, per order and mount, the largest local force of the run-up and its rpm."""
    rpm = np.asarray(runup['rpm'])
    rows = []
    for order, mounts in runup['mount_forces_local'].items():
        for name, values in mounts.items():
            force = np.asarray(values, dtype=float)
            cells = [f'{order} / {name}']
            for axis in range(3):
                peak = int(np.argmax(force[:, axis]))
                cells.append(f'{force[peak, axis]:.4g} @ {rpm[peak]:.0f}')
            rows.append(cells)
    return Table.build(['order / mount', 'F_p (N) @ rpm', 'F_q (N) @ rpm', 'F_r (N) @ rpm'],
                       rows)


def crossings_table(runup: dict[str, Any]) -> Table:
    """Return the Campbell crossings: order, mode, its damped frequency and the rpm."""
    frequencies = runup['campbell']['damped_frequencies_hz']
    rows = [[f'{crossing["order"]:g}', str(crossing['mode']),
             number(frequencies[crossing['mode'] - 1], 4), number(crossing['rpm'], 5)]
            for crossing in runup['campbell']['crossings']]
    return Table.build(['order', 'mode', 'f_d (Hz)', 'rpm'], rows)
