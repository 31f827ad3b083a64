"""
The dampers of Table 5's C_N design: per-mount damping ratios read from the C_N row.

Table 5 prints where the damping elements of the TRA-decoupled V6 go (the C_N row), not their
rates. This script derives the rates of config/v6_decoupled_cn.yaml in three steps:

1. Per pair, section 3.4's focal condition: a symmetric pair of dampers inclined at 55 deg,
   at (|y|, -z) from the crank axis, adds no lateral force in a pure roll when
   z = |y| (L_c - 1) sin cos / (L_c sin^2 + cos^2), i.e.
   L_c = (|y| sin cos + z cos^2) / (|y| sin cos - z sin^2): for the pair-averaged C_N row,
   about 22 for the front pair (section 3.4's focalized design has 25) and 2.85 for the rear.
2. Per mount, Eq. (30b) C q = lambda_c M q for a pure-roll TRA (Table 3's C_p roll mode is pure
   theta_x, so the table's body has Ixy = Ixz = 0): with the mounts' c_a as before (front pair
   7.39 times the rear's 0.778 ms k) the four L_c = c_a / c_b (c_c = c_b) that satisfy it
   exactly are one linear solve: 23.8, 20.4, 2.55, 3.24.
3. The reconstructed body (docs/paper_data.md section 7) has products of inertia: its TRA
   leans 3.8 deg off the crank axis, and the dampers of step 2 then leave a damping residual
   of 0.64 (focalized, they damp roll little, so the lean dominates). The smallest relative
   change of the eight rates (c_a, c_b of each mount) that satisfies Eq. (30b) exactly for
   this body is a least-norm correction; the rates are then scaled together (the residual does
   not change) to sigma = 1.1 in the paper's normalisation (sigma over that of the C_p design
   with mount 1's damping x10).

Run: ``python docs/scripts/v6_cn_damping.py`` (prints each step and the config's rates).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from mount_analysis.model import element_basis, MountingSystem
from mount_analysis.params import load_configuration
from mount_analysis.tra import eigen_residual, nonproportionality, tra_direction

REPO_ROOT = Path(__file__).resolve().parents[2]
CP_DESIGN = REPO_ROOT / 'config' / 'v6_decoupled.yaml'
# Table 5, row C_N (m, crank = x frame): the damping elements of mounts 1-4.
CN_ROW = np.array([[0.25, -0.181, -0.117], [0.25, 0.180, -0.119],
                   [-0.25, -0.200, -0.091], [-0.25, 0.215, -0.070]])
INCLINATION_DEG = 55.0  # towards the crank axis: + at y < 0, - at y > 0
PROPORTIONAL_S = 0.778e-3  # beta_p of the C_p design (docs/paper_data.md section 7)
FRONT_FACTOR = 7.39  # front pair's c_a over the rear's: the earlier sigma = 1.1 reading
TARGET_SIGMA = 1.1


def damper_angles() -> np.ndarray:
    """Return the dampers' Euler angles (deg), theta = +/-55 leaning towards the crank axis."""
    return np.array([[INCLINATION_DEG * (1.0 if y < 0 else -1.0), 0.0, 0.0]
                     for y in CN_ROW[:, 1]])


def pair_focal_ratio(y: float, z: float) -> float:
    """Return section 3.4's L_c that puts a symmetric pair's focus on the crank axis."""
    s, c = np.sin(np.radians(INCLINATION_DEG)), np.cos(np.radians(INCLINATION_DEG))
    return (y * s * c + z * c * c) / (y * s * c - z * s * s)


def projected_columns(mass: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """
    Return A (6, 8) with A c = the part of C(c) q not along M q, in the M^-1 metric.

    c = [c_a of mounts 1-4, c_b (= c_c) of mounts 1-4]: C is linear in them, so Eq. (30b)
    C q = lambda_c M q is A c = 0.
    """
    basis = element_basis(damper_angles(), CN_ROW)  # (4, 3, 6, 6): p, q, r
    inverse = np.linalg.inv(mass)
    weight = np.linalg.cholesky(inverse).T
    target = mass @ direction

    def projected(vector: np.ndarray) -> np.ndarray:
        along = (vector @ inverse @ target) / (target @ inverse @ target)
        return weight @ (vector - along * target)

    columns = [projected(basis[i, 2] @ direction) for i in range(4)]
    columns += [projected((basis[i, 0] + basis[i, 1]) @ direction) for i in range(4)]
    return np.column_stack(columns)


def damping_matrix(rates: np.ndarray) -> np.ndarray:
    """Return C of the dampers at the C_N row with rates c = [c_a (4), c_b = c_c (4)]."""
    basis = element_basis(damper_angles(), CN_ROW)
    return sum(rates[i] * basis[i, 2] + rates[4 + i] * (basis[i, 0] + basis[i, 1])
               for i in range(4))


def with_mount(system: MountingSystem, index: int, **changes) -> MountingSystem:
    """Return ``system`` with mount ``index`` changed (``dataclasses.replace`` of it)."""
    mounts = list(system.mounts)
    mounts[index] = replace(mounts[index], **changes)
    return replace(system, mounts=tuple(mounts))


def sigma_reference(config) -> float:
    """Return sigma of the C_p design with mount 1's damping x10 (Fig. 9's largest)."""
    mount = config.system.mounts[0]
    system = with_mount(config.system, 0, damping=10.0 * np.asarray(mount.damping))
    matrices = system.design().matrices()
    return float(nonproportionality(matrices.M, matrices.K, matrices.C).sigma[0])


def main() -> None:
    """Print the three steps and the rates of config/v6_decoupled_cn.yaml."""
    config = load_configuration(CP_DESIGN)
    matrices = config.system.design().matrices()
    mass = matrices.M[0]
    k_a = np.array([mount.stiffness[0] for mount in config.system.mounts])
    c_a = PROPORTIONAL_S * k_a * np.array([FRONT_FACTOR, FRONT_FACTOR, 1.0, 1.0])

    print('1. per pair, section 3.4\'s focal condition (pair-averaged C_N row):')
    for label, rows in (('front (1, 2)', [0, 1]), ('rear (3, 4)', [2, 3])):
        y, z = np.abs(CN_ROW[rows, 1]).mean(), -CN_ROW[rows, 2].mean()
        print(f'   {label}: L_c = {pair_focal_ratio(y, z):.3g}')

    pure_mass = mass.copy()
    pure_mass[3:, 3:] = np.diag(np.diag(mass[3:, 3:]))
    roll = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0])
    columns = projected_columns(pure_mass, roll)
    shear = np.linalg.lstsq(columns[:, 4:], -columns[:, :4] @ c_a, rcond=None)[0]
    start = np.concatenate([c_a, shear])
    exact = eigen_residual(pure_mass[None], damping_matrix(start)[None], roll[None])[0]
    print('2. per mount, Eq. (30b) for a pure-roll TRA: L_c =',
          ', '.join(f'{v:.3g}' for v in c_a / shear), f'(damping residual {exact:.1e})')

    direction = tra_direction(matrices.M, matrices.T)[0]
    before = eigen_residual(matrices.M, damping_matrix(start)[None], direction[None])[0]
    theta = direction[3:]
    lean = np.degrees(np.arccos(abs(theta[0]) / np.linalg.norm(theta)))
    columns = projected_columns(mass, direction)
    scale = np.diag(start)
    scaled = columns @ scale
    rates = start - scale @ scaled.T @ np.linalg.solve(scaled @ scaled.T, columns @ start)
    system = config.system
    for index in range(4):
        shear_rate = rates[4 + index]
        system = with_mount(system, index,
                            damping=np.array([rates[index], shear_rate, shear_rate]),
                            damper_position=CN_ROW[index],
                            damper_orientation_deg=damper_angles()[index])
    final = system.design().matrices()
    sigma = float(nonproportionality(final.M, final.K, final.C).sigma[0])
    factor = TARGET_SIGMA * sigma_reference(config) / sigma
    rates = factor * rates
    after = eigen_residual(matrices.M, damping_matrix(rates)[None], direction[None])[0]
    print(f'3. the reconstructed body (TRA {lean:.2g} deg off the crank axis): the step-2 '
          f'dampers leave a damping residual of {before:.2g}; the smallest relative change '
          f'that satisfies Eq. (30b), scaled by {factor:.4g} to sigma = {TARGET_SIGMA}:')
    print('   relative change of each rate:',
          ', '.join(f'{v:+.2f}' for v in rates / (factor * start) - 1.0))
    print(f'   damping residual {after:.1e}; L_c =', ', '.join(
        f'{v:.3g}' for v in rates[:4] / rates[4:]))
    for index in range(4):
        print(f'   m{index + 1}: damping: [{rates[index]:.6g}, {rates[4 + index]:.6g}, '
              f'{rates[4 + index]:.6g}]')


if __name__ == '__main__':
    main()
