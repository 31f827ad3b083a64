"""
Along which column of Eq. (4) does k_a act? The focalized engine of Table 4 answers it.

Eqs. (2a) and (3a) as printed put k_a first in diag(k_a, k_b, k_c), i.e. along the first column
of Theta; the package puts it along the third. This script builds the Table 4 C_p design both
ways, with the printed inclination of 30 deg taken in turn as each of the three Euler angles and
with either sign per side, and prints the stiffness residual of Eq. (30a) of each reading.

Run: ``python docs/scripts/ka_column.py``.
"""

from __future__ import annotations

import itertools

import numpy as np

from mount_analysis.model import point_transfer_matrix, rotation_matrix
from mount_analysis.params import load_configuration
from mount_analysis.tra import eigen_residual, tra_direction

CONFIG = 'config/focalized.yaml'
ANGLE_NAMES = ('theta', 'phi', 'psi')


def stiffness(config, axis_of_ka: int, angle_index: int, sign: float) -> np.ndarray:
    """Return K of the focalized engine with k_a along column ``axis_of_ka`` of Theta."""
    total = np.zeros((6, 6))
    for mount in config.system.mounts:
        angles = np.zeros(3)
        angles[angle_index] = sign * 30.0 * (1.0 if mount.position[1] < 0 else -1.0)
        theta = rotation_matrix(angles)
        shear = [column for column in range(3) if column != axis_of_ka]
        rates = np.zeros(3)
        rates[axis_of_ka] = mount.stiffness[0]
        rates[shear[0]], rates[shear[1]] = mount.stiffness[1], mount.stiffness[2]
        k_g = theta @ np.diag(rates) @ theta.T
        transfer = point_transfer_matrix(mount.position)
        total += transfer.T @ k_g @ transfer
    return total


def main() -> None:
    """Print the residual of every reading."""
    config = load_configuration(CONFIG)
    matrices = config.system.design().matrices()
    direction = tra_direction(matrices.M, matrices.T)
    print('k_a along   inclination   sign at y<0   stiffness residual (30a)')
    for axis_of_ka, angle_index, sign in itertools.product(range(3), range(3), (1.0, -1.0)):
        k = stiffness(config, axis_of_ka, angle_index, sign)[None]
        residual = eigen_residual(matrices.M, k, direction)[0]
        print(f'column {axis_of_ka + 1}    {ANGLE_NAMES[angle_index]:>11}   {sign * 30:+11.0f}'
              f'   {residual:.3g}')


if __name__ == '__main__':
    main()
