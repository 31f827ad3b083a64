"""
Reconstruct the paper's V6 diesel from all of its evidence, reading by reading.

The paper is Park & Singh, J. Sound Vib. 313(3-5):841-857, 2008. For each open reading of its
garbled tables the unknowns are fitted to all the evidence at once and the residuals printed.

Unknowns: the body (mass, full inertia tensor J, kept positive definite as J = L L^T), one
stiffness-proportional damping coefficient beta_i per Table 1 mount (c = beta_i k), and one
beta_p for the proportionally damped Table 5 C_p design. Evidence, as residual blocks:

(a) Table 2 with Table 1's mounts: the undamped nominal frequencies (relative errors), the
    complex-mode damping ratios and the damped frequencies Im(lambda)/2pi (relative errors);
(b) Table 5's C_p mounts TRA-decoupled: the stiffness residual of Eq. (30a);
(c) Table 3's C_p modes: the roll mode pure theta_x and the bounce mode pure z (the other
    entries of their Table 3 form, target 0) and their damping ratios 2.1 % and 2.5 %;
(d) the C_N row: with the springs at C_p and the dampers at the C_N positions, whether
    Eq. (30b) can hold (printed as a check: the paper gives no damping values for it).

Readings tried: mount 3's height (-229 mm, the lost-sign reading, or +229 mm as printed), the
k_b/k_c order of mounts 3, 4 (as printed or swapped), Table 1's middle angle as phi (about Y)
or as theta (about X), and Table 5's 55 deg as theta (+ at y < 0, leaning towards the crank
axis) or as psi. Run: ``python docs/scripts/v6_reconstruction.py [--starts N]``; it prints one
line per reading, then the best reading's body and residuals per block.
"""

from __future__ import annotations

import argparse
import itertools

import numpy as np
import scipy.linalg
from scipy.optimize import least_squares

from mount_analysis.modal import complex_modes
from mount_analysis.model import element_matrix
from mount_analysis.output.tables import table3_entries
from mount_analysis.tra import eigen_residual, tra_direction

UNDAMPED_HZ = np.array([4.47, 5.97, 7.48, 9.87, 12.27, 16.45])
DAMPED_HZ = np.array([4.43, 5.83, 7.13, 9.00, 10.79, 12.49])
ZETA = np.array([0.16, 0.23, 0.30, 0.41, 0.47, 0.65])
TABLE3_ZETA = {'roll': 0.021, 'bounce': 0.025}
# Table 1 in the crank-x frame (x, y, z) = (-y1, x1, z1), angles (0, a1, psi1 - 90) (mm, deg).
TABLE1_POSITION = np.array([[309, -225, -199], [282, 361, -251], [-141, -195, -229],
                            [-167, 293, -245]]) * 1e-3
TABLE1_MIDDLE_ANGLE = np.array([-45.0, -39.0, -75.0, -45.0])
TABLE1_PSI = np.array([-90.0, 90.0, -90.0, 90.0])
TABLE1_RATES = np.array([[170, 45, 45], [232, 126, 109], [224, 434, 49],
                         [217, 464, 116]]) * 1e3
TABLE5_X = np.array([250, 250, -250, -250]) * 1e-3
TABLE5_CP = (np.array([-348, 324, -286, 340]) * 1e-3, np.array([-55, -141, -143, -118]) * 1e-3)
TABLE5_CN = (np.array([-181, 180, -200, 215]) * 1e-3, np.array([-117, -119, -91, -70]) * 1e-3)
TABLE5_RATES = np.array([250e3, 100e3, 100e3])  # k_a, L_k = 2.5, k_c = k_b
TORQUE = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0])
# Cholesky factor / 4 of the inertia fitted to Table 2's undamped column alone (start point).
PREVIOUS_BODY = np.linalg.cholesky(np.array([[19.26, -2.43, 2.78], [-2.43, 26.53, -3.06],
                                             [2.78, -3.06, 33.0]]))[np.tril_indices(3)] / 4.0


def table1_elements(mount3_up: bool, swap_34: bool, middle_is_theta: bool) -> np.ndarray:
    """Return the four Table 1 mounts' stiffness matrices (4, 6, 6) for one reading."""
    position = TABLE1_POSITION.copy()
    if mount3_up:
        position[2, 2] = -position[2, 2]
    rates = TABLE1_RATES.copy()
    if swap_34:
        rates[2:, [1, 2]] = rates[2:, [2, 1]]
    angles = np.zeros((4, 3))
    angles[:, 0 if middle_is_theta else 1] = TABLE1_MIDDLE_ANGLE
    angles[:, 2] = TABLE1_PSI
    return element_matrix(rates, angles, position)


def table5_elements(row: tuple[np.ndarray, np.ndarray], angle_index: int) -> np.ndarray:
    """Return Table 5's four mounts (4, 6, 6) at a row's positions, 55 deg per side."""
    y, z = row
    angles = np.zeros((4, 3))
    angles[:, angle_index] = np.where(y < 0.0, 55.0, -55.0)
    position = np.stack([TABLE5_X, y, z], axis=-1)
    return element_matrix(np.repeat(TABLE5_RATES[None], 4, axis=0), angles, position)


def mass_matrix(x: np.ndarray) -> np.ndarray:
    """Return M from x = [m/100, L11, L21, L22, L31, L32, L33, ...] (J = L L^T, kg m^2)."""
    lower = np.zeros((3, 3))
    lower[np.tril_indices(3)] = x[1:7] * 4.0
    mass = np.zeros((6, 6))
    mass[:3, :3] = 100.0 * x[0] * np.eye(3)
    mass[3:, 3:] = lower @ lower.T
    return mass


def cp_modes(mass: np.ndarray, stiffness: np.ndarray) -> dict[str, tuple[np.ndarray, float]]:
    """Return the C_p design's roll and bounce modes: (Table 3 entries, omega)."""
    eigenvalues, shapes = scipy.linalg.eigh(stiffness, mass)
    entries = np.array([table3_entries(shapes[:, r]) for r in range(6)])
    roll = int(np.argmax(entries[:, 3] - entries[:, [0, 1, 2, 4, 5]].max(axis=1)))
    bounce = int(np.argmax(entries[:, 2] - entries[:, [0, 1, 3, 4, 5]].max(axis=1)))
    omega = np.sqrt(np.clip(eigenvalues, 0.0, None))
    return {'roll': (entries[roll], omega[roll]), 'bounce': (entries[bounce], omega[bounce])}


def residual_blocks(x: np.ndarray, table1: np.ndarray,
                    table5: np.ndarray) -> dict[str, np.ndarray]:
    """Return the residuals of evidence (a)-(c) for unknowns x."""
    mass = mass_matrix(x)
    stiffness = table1.sum(axis=0)
    betas = x[7:11] * 0.01
    damping = np.einsum('i,ijk->jk', betas, table1)
    undamped = np.sqrt(np.clip(np.linalg.eigvals(np.linalg.solve(mass, stiffness)).real,
                               0.0, None))
    undamped_hz = np.sort(undamped) / (2.0 * np.pi)
    modes = complex_modes(mass[None], stiffness[None], damping[None])
    stiffness_p = table5.sum(axis=0)
    direction = tra_direction(mass[None], TORQUE[None])
    modes_p = cp_modes(mass, stiffness_p)
    beta_p = x[11] * 0.01
    table3 = []
    for name, dominant in (('roll', 3), ('bounce', 2)):
        entries, omega = modes_p[name]
        table3 += list(np.delete(entries, dominant))
        table3.append((0.5 * beta_p * omega - TABLE3_ZETA[name]) / TABLE3_ZETA[name])
    return {
        'a_undamped': undamped_hz / UNDAMPED_HZ - 1.0,
        'a_zeta': modes.damping_ratio[0] / ZETA - 1.0,
        'a_damped': modes.damped_frequency_hz[0] / DAMPED_HZ - 1.0,
        'b_stiffness': eigen_residual(mass[None], stiffness_p[None], direction),
        'c_table3': np.array(table3),
    }


def fit(table1: np.ndarray, table5: np.ndarray, starts: int, undamped_weight: float,
        seed: int = 0):
    """Fit the unknowns to all blocks from several random starts; return the best."""
    rng = np.random.default_rng(seed)
    lower = np.array([1.0, 0.5, -0.6, 0.5, -0.6, -0.6, 0.5, 0.1, 0.1, 0.1, 0.1, 0.05])
    upper = np.array([3.0, 1.6, 0.6, 1.6, 0.6, 0.6, 1.6, 3.0, 3.0, 3.0, 3.0, 3.0])

    def residuals(x: np.ndarray) -> np.ndarray:
        blocks = residual_blocks(x, table1, table5)
        blocks['a_undamped'] = undamped_weight * blocks['a_undamped']
        return np.concatenate(list(blocks.values()))

    best = None
    for k in range(starts):
        start = rng.uniform(lower, upper)
        start[2], start[4], start[5] = rng.uniform(-0.2, 0.2, 3)
        if k == 0:  # the body fitted to Table 2 alone (167.2 kg), betas 12.4 ms
            start = np.clip(np.concatenate([[1.672], PREVIOUS_BODY, [1.24] * 4, [1.0]]),
                            lower, upper)
        result = least_squares(residuals, start, bounds=(lower, upper), x_scale='jac',
                               max_nfev=400)
        if best is None or result.cost < best.cost:
            best = result
    return best


def rms(values: np.ndarray) -> float:
    """Return the root mean square."""
    return float(np.sqrt(np.mean(np.square(values))))


def damping_check(mass: np.ndarray, table5_cn: np.ndarray) -> float:
    """Return the best Eq. (30b) residual of dampers at the C_N row (any per-mount rates)."""
    direction = tra_direction(mass[None], TORQUE[None])

    def residual(log_scales: np.ndarray) -> np.ndarray:
        damping = np.einsum('i,ijk->jk', np.exp(log_scales), table5_cn)
        return eigen_residual(mass[None], damping[None], direction)

    return float(least_squares(residual, np.zeros(4), bounds=(-3.0, 3.0)).fun[0])


def main() -> None:
    """Fit every reading and print the residuals."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--starts', type=int, default=4, help='random starts per reading')
    parser.add_argument('--undamped-weight', type=float, default=30.0,
                        help='weight of the undamped frequencies of Table 2 (default 30: the '
                             'body must reproduce them; 1: all residuals alike)')
    parser.add_argument('--table5-psi', action='store_true',
                        help='also try Table 5\'s angle as psi (worse in every reading)')
    args = parser.parse_args()
    print('mount3  k_b/k_c 3,4  Table1 angle  Table5 angle  rms(a)_f  rms(a)_zeta  '
          'rms(a)_fd  (b)      rms(c)   (d) best')
    rows = []
    for mount3_up, swap, middle_theta, t5_psi in itertools.product(
            (False, True), (False, True), (False, True), (False, True) if args.table5_psi
            else (False,)):
        table1 = table1_elements(mount3_up, swap, middle_theta)
        table5 = table5_elements(TABLE5_CP, 2 if t5_psi else 0)
        best = fit(table1, table5, args.starts, args.undamped_weight)
        blocks = residual_blocks(best.x, table1, table5)
        check = damping_check(mass_matrix(best.x), table5_elements(TABLE5_CN, 2 if t5_psi else 0))
        rows.append((best.cost, (mount3_up, swap, middle_theta, t5_psi), best.x, blocks))
        print(f'{"+229" if mount3_up else "-229":>6}  {"swapped" if swap else "printed":>12}  '
              f'{"theta" if middle_theta else "phi":>12}  {"psi" if t5_psi else "theta":>12}  '
              f'{rms(blocks["a_undamped"]):8.4f}  {rms(blocks["a_zeta"]):11.4f}  '
              f'{rms(blocks["a_damped"]):9.4f}  {blocks["b_stiffness"][0]:.4f}  '
              f'{rms(blocks["c_table3"]):.4f}   {check:.4f}')
    cost, reading, x, blocks = min(rows, key=lambda row: row[0])
    mass = mass_matrix(x)
    names = ('mount 3 at +229 mm', 'k_b/k_c of mounts 3, 4 swapped',
             'Table 1 middle angle as theta', 'Table 5 angle as psi')
    print(f'\nmost consistent reading (cost {cost:.4g}): '
          + '; '.join(f'{name}: {"yes" if flag else "no"}' for name, flag in zip(names, reading)))
    j = mass[3:, 3:]
    print(f'mass {mass[0, 0]:.2f} kg; inertia [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] = '
          f'{np.round([j[0, 0], j[1, 1], j[2, 2], j[0, 1], j[0, 2], j[1, 2]], 3).tolist()}')
    print(f'betas (ms) {np.round(x[7:11] * 10.0, 3).tolist()}; beta_p {x[11] * 10.0:.3f} ms')
    undamped = UNDAMPED_HZ * (1.0 + blocks['a_undamped'])
    print(f'undamped Hz {np.round(undamped, 3).tolist()} (Table 2: {UNDAMPED_HZ.tolist()})')
    np.set_printoptions(precision=4, suppress=True, linewidth=120)
    for name, values in blocks.items():
        print(f'  {name:12} {values}')


if __name__ == '__main__':
    main()
