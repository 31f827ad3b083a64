"""
TRA direction, decoupling residuals (Eqs. 30a,b), coupling ratio and non-proportionality.

Decoupled designs are built from symmetry and the focalization condition derived by hand, so
that "decoupled" is known without asking the package.
"""

from dataclasses import replace

from mount_analysis.analysis import analyse
from mount_analysis.model import Body, DesignArrays, Mount, MountingSystem, rotation_matrix
from mount_analysis.modal import complex_modes, mode_alignment, undamped_modes
from mount_analysis.tra import (coupling_ratio, eigen_residual, nonproportionality,
                                rayleigh_quotient, static_response, tra_direction, tra_status)
import numpy as np
import pytest
import scipy.linalg

OMEGA = 2 * np.pi * np.geomspace(1.0, 100.0, 300)
ROLL_GROUP = [1, 3]     # y, theta_x: the group of the roll dof in a doubly symmetric system


def status(system: MountingSystem, omega: np.ndarray = OMEGA, tolerance: float = 0.01):
    """Return the TRA status of one system."""
    return tra_status(system.design().matrices(), system.damping_model, tolerance, omega)


def focalization_height(y: float, rates: np.ndarray, theta_deg: float) -> float:
    """
    Return the mount height z that zeroes K[y, theta_x] of a theta-inclined mount pair.

    For the axes p = x, q = (0, c, -s), r = (0, s, c): K_g[y, y] = k_c c^2 + k_a s^2,
    K_g[y, z] = (k_a - k_c) s c, and K[y, theta_x] = sum(-z K_g[y, y] + y K_g[y, z]).
    """
    k_a, _, k_c = rates
    s, c = np.sin(np.radians(theta_deg)), np.cos(np.radians(theta_deg))
    return y * (k_a - k_c) * s * c / (k_c * c * c + k_a * s * s)


def focalized_system(height: float, damping: str = 'mount') -> MountingSystem:
    """Return the paper's four-mount focalized engine (section 3.4) at mount height z."""
    rates = np.array([8.4e5, 3.36e5, 3.36e5])
    mounts = []
    for i, (x, y) in enumerate([(0.318, -0.198), (0.318, 0.198), (-0.318, -0.198),
                                (-0.318, 0.198)]):
        mounts.append(Mount(f'm{i + 1}', np.array([x, y, height]),
                            np.array([30.0 if y < 0 else -30.0, 0.0, 0.0]), rates,
                            rates * 300.0 / 8.4e5))
    body = Body(50.5, np.diag([1.65, 2.43, 2.54]))
    return MountingSystem(body, tuple(mounts), np.array([1.0, 0.0, 0.0]), damping)


def roll_coupling(mounts, rates_of, position_of, angles_of) -> tuple[float, float]:
    """Return K[y, theta_x] and sum K_g[y, y] of elements from their strain energy."""
    coupling, direct = 0.0, 0.0
    for mount in mounts:
        theta = rotation_matrix(angles_of(mount))
        k_a, k_b, k_c = rates_of(mount)
        k_g = theta @ np.diag([k_b, k_c, k_a]) @ theta.T
        _, y, z = position_of(mount)
        coupling += -z * k_g[1, 1] + y * k_g[1, 2]
        direct += k_g[1, 1]
    return coupling, direct


def doubly_symmetric_system(random_system, mirrored) -> MountingSystem:
    """Return a random pattern mirrored in y and in x, with principal inertia and dampers."""
    base = random_system(mounts=2, separate_dampers=True)
    base = replace(base, body=Body(90.0, np.diag([2.1, 2.8, 2.6])))
    return mirrored(mirrored(base, 1), 0)


def test_tra_of_a_body_with_products_of_inertia() -> None:
    """A worked example: q_TRA rotation direction (0.992113, 0.0347851, 0.120426)."""
    inertia = Body.tensor_from_components([2.519, 4.458, 4.409, -0.1678, -0.5385, 0.0947])
    mass = np.zeros((1, 6, 6))
    mass[0, :3, :3] = 70.0 * np.eye(3)
    mass[0, 3:, 3:] = inertia
    direction = tra_direction(mass, np.array([[0.0, 0.0, 0.0, 1.0, 0.0, 0.0]]))[0]
    np.testing.assert_allclose(direction[:3], 0.0, atol=1e-15)
    rotation = direction[3:] / np.linalg.norm(direction[3:])
    np.testing.assert_allclose(rotation, [0.992113, 0.0347851, 0.120426], atol=1e-6)
    assert direction @ mass[0] @ direction == pytest.approx(1.0, rel=1e-14)


def test_tra_direction_is_m_inverse_t(random_system, rng) -> None:
    """M q is parallel to T, q^T M q = 1, for any torque axis (batched)."""
    systems = [replace(random_system(), torque_axis=axis / np.linalg.norm(axis))
               for axis in rng.normal(size=(4, 3))]
    matrices = DesignArrays.from_systems(systems).matrices()
    direction = tra_direction(matrices.M, matrices.T)
    momentum = np.einsum('nij,nj->ni', matrices.M, direction)
    for n in range(4):
        cosine = momentum[n] @ matrices.T[n] / np.linalg.norm(momentum[n])
        assert cosine == pytest.approx(1.0, abs=1e-14)
        assert direction[n] @ momentum[n] == pytest.approx(1.0, rel=1e-13)


def test_static_response_from_the_modes_is_the_solve(random_system, rng) -> None:
    """sum_r u_r u_r^T f / w_r^2 equals K^-1 f, and the static coupling ratio uses it."""
    matrices = DesignArrays.from_systems([random_system() for _ in range(5)]).matrices()
    force = rng.normal(size=(5, 6))
    expected = np.linalg.solve(matrices.K, force[..., None])[..., 0]
    actual = static_response(undamped_modes(matrices.M, matrices.K), force)
    np.testing.assert_allclose(actual, expected, rtol=1e-10, atol=1e-12 * np.abs(expected).max())
    status = tra_status(matrices, 'mount', 0.01, np.zeros(1))
    direction = tra_direction(matrices.M, matrices.T)
    static = np.linalg.solve(matrices.K, matrices.T[..., None])[..., 0][:, None, :]
    np.testing.assert_allclose(status.coupling_ratio,
                               coupling_ratio(matrices.M, direction, static + 0j), rtol=1e-9)


def test_eigen_residual_is_the_sine_of_the_angle(random_system, rng) -> None:
    """The residual equals sin angle(M^-1/2 X q, M^1/2 q) with the symmetric square root."""
    matrices = random_system().matrices()
    root = np.real(scipy.linalg.sqrtm(matrices.M))
    for _ in range(5):
        q = rng.normal(size=6)
        a = np.linalg.solve(root, matrices.K @ q)
        b = root @ q
        sine = np.sqrt(1.0 - (a @ b) ** 2 / ((a @ a) * (b @ b)))
        residual = eigen_residual(matrices.M[None], matrices.K[None], q[None])[0]
        assert residual == pytest.approx(sine, rel=1e-9)
        assert 0.0 < residual <= 1.0


def test_eigen_residual_vanishes_for_eigenvectors_and_is_unit_invariant(
        random_system, rng) -> None:
    """Zero for each mode (with lambda = w^2); unchanged when units or dof scales change."""
    matrices = random_system().matrices()
    mass, stiffness = matrices.M[None], matrices.K[None]
    modes = undamped_modes(mass, stiffness)
    for r in range(6):
        shape = modes.shapes[:, :, r]
        assert eigen_residual(mass, stiffness, shape)[0] < 1e-12
        assert rayleigh_quotient(mass, stiffness, shape)[0] == pytest.approx(
            modes.eigenvalues[0, r], rel=1e-12)
    q = rng.normal(size=(1, 6))
    residual = eigen_residual(mass, stiffness, q)[0]
    scale = np.diag([1e3, 1e3, 1e3, 1.0, 1.0, 1.0])       # translations in mm
    for factor_m, factor_k in ((1.0, 1.0), (1e-3, 5.0), (7.0, 1e-6)):
        scaled_mass = factor_m * np.linalg.inv(scale) @ mass @ np.linalg.inv(scale)
        scaled_stiffness = factor_k * np.linalg.inv(scale) @ stiffness @ np.linalg.inv(scale)
        moved = (scale @ q[0])[None]
        assert eigen_residual(scaled_mass, scaled_stiffness, moved)[0] == pytest.approx(
            residual, rel=1e-10)
    assert eigen_residual(mass, np.zeros_like(stiffness), q)[0] == 0.0


def test_analytic_focalized_design_is_decoupled() -> None:
    """At the focalization height derived by hand the TRA is exactly a mode; off it, not."""
    rates = np.array([8.4e5, 3.36e5, 3.36e5])
    height = focalization_height(-0.198, rates, 30.0)
    assert height == pytest.approx(-0.0935, abs=5e-5)       # the value quoted in the config
    exact = status(focalized_system(height))
    assert exact.stiffness_residual[0] < 1e-12
    assert exact.damping_residual[0] < 1e-12
    assert exact.coupling_ratio[0] < 1e-10
    assert exact.mode_alignment[0] == pytest.approx(1.0, abs=1e-12)
    assert exact.decoupled[0]
    low = status(focalized_system(height - 0.03))
    assert low.stiffness_residual[0] > 0.02 and low.coupling_ratio[0] > 0.1
    assert not low.decoupled[0]
    rounded = status(focalized_system(-0.094))               # Table 4's rounding
    assert 1e-4 < rounded.stiffness_residual[0] < 0.01 and rounded.decoupled[0]


def test_lambda_k_and_lambda_c_of_a_decoupled_design() -> None:
    """K q = lambda_k M q and C q = lambda_c M q hold with the reported lambdas."""
    system = focalized_system(focalization_height(-0.198, np.array([8.4e5, 3.36e5, 3.36e5]),
                                                  30.0))
    matrices = system.matrices()
    result = status(system)
    q = result.direction[0]
    np.testing.assert_allclose(matrices.K @ q, result.lambda_k[0] * matrices.M @ q,
                               atol=1e-9 * np.abs(matrices.K @ q).max())
    np.testing.assert_allclose(matrices.C @ q, result.lambda_c[0] * matrices.M @ q,
                               atol=1e-9 * np.abs(matrices.C @ q).max())
    frequency = undamped_modes(matrices.M[None], matrices.K[None]).frequency_hz[0]
    assert np.sqrt(result.lambda_k[0]) / (2 * np.pi) == pytest.approx(
        frequency[result.mode_index[0]], rel=1e-12)


def test_mirror_symmetry_keeps_the_tra_in_the_antisymmetric_group(
        random_system, mirrored) -> None:
    """
    Mirror symmetry in y alone does not decouple the TRA.

    q_TRA, K q_TRA and C q_TRA all lie in the antisymmetric group (y, theta_x, theta_z), yet
    the TRA is in general not a mode.
    """
    base = random_system(mounts=3, separate_dampers=True)
    inertia = np.array([[2.2, 0.0, -0.3], [0.0, 2.9, 0.0], [-0.3, 0.0, 2.6]])
    system = mirrored(replace(base, body=Body(80.0, inertia)), 1)
    matrices = system.matrices()
    result = status(system)
    q = result.direction[0]
    for vector in (q, matrices.K @ q, matrices.C @ q):
        assert np.abs(vector[[0, 2, 4]]).max() < 1e-12 * np.abs(vector).max()
    assert abs(q[5]) > 1e-3 * abs(q[3])       # Ixz tilts the TRA towards theta_z
    assert result.stiffness_residual[0] > 1e-3 and not result.decoupled[0]


def test_double_symmetry_decouples_iff_the_roll_coupling_vanishes(random_system,
                                                                  mirrored) -> None:
    """
    Mirrored in x and y with principal inertia: q_TRA is a mode iff K[y, theta_x] = 0.

    Zeroing K[y, theta_x] by moving the springs in z, and C[y, theta_x] by moving the
    dampers, decouples the TRA for a strongly non-proportional C (Eqs. 30a,b).
    """
    system = doubly_symmetric_system(random_system, mirrored)
    matrices = system.matrices()
    groups = [[2], [5], [0, 4], [1, 3]]
    for name in ('K', 'C'):
        matrix = getattr(matrices, name)
        block = np.zeros((6, 6), dtype=bool)
        for group in groups:
            block[np.ix_(group, group)] = True
        assert np.abs(matrix[~block]).max() < 1e-12 * np.abs(matrix).max()
    before = status(system)
    assert before.stiffness_residual[0] > 1e-3 and before.damping_residual[0] > 1e-3

    spring_coupling, spring_direct = roll_coupling(
        system.mounts, lambda m: m.stiffness, lambda m: m.position, lambda m: m.orientation_deg)
    assert spring_coupling == pytest.approx(matrices.K[1, 3], rel=1e-10)
    damper_coupling, damper_direct = roll_coupling(
        system.mounts, lambda m: m.damping, lambda m: m.damper_position,
        lambda m: m.damper_orientation_deg)
    assert damper_coupling == pytest.approx(matrices.C[1, 3], rel=1e-10)
    shift_k = np.array([0.0, 0.0, spring_coupling / spring_direct])
    shift_c = np.array([0.0, 0.0, damper_coupling / damper_direct])
    focalized = replace(system, mounts=tuple(
        replace(m, position=m.position + shift_k, damper_position=m.damper_position + shift_c)
        for m in system.mounts))
    after = status(focalized)
    assert after.stiffness_residual[0] < 1e-12
    assert after.damping_residual[0] < 1e-12
    assert after.coupling_ratio[0] < 1e-10 and after.decoupled[0]
    matrices = focalized.matrices()
    assert nonproportionality(matrices.M[None], matrices.K[None],
                              matrices.C[None]).normalised[0] > 0.01
    damped = complex_modes(matrices.M[None], matrices.K[None], matrices.C[None])
    alignment = mode_alignment(matrices.M[None], damped.shapes, after.direction)
    assert alignment.max() == pytest.approx(1.0, abs=1e-10)
    # Only one of the two conditions: still coupled.
    springs_only = replace(system, mounts=tuple(
        replace(m, position=m.position + shift_k) for m in system.mounts))
    coupled = status(springs_only)
    assert coupled.stiffness_residual[0] < 1e-12 and coupled.damping_residual[0] > 1e-3
    assert coupled.coupling_ratio[0] > 1e-3 and not coupled.decoupled[0]


def test_rayleigh_damping_residual_is_zero(random_system) -> None:
    """Proportional damping adds no condition: damping residual 0, sigma 0."""
    system = replace(focalized_system(-0.07), damping_model='rayleigh', rayleigh=(2.0, 4e-4))
    result = status(system)
    assert result.damping_residual[0] == 0.0
    assert result.stiffness_residual[0] > 1e-3
    matrices = system.matrices()
    index = nonproportionality(matrices.M[None], matrices.K[None], matrices.C[None])
    scale = np.abs(matrices.C @ np.linalg.solve(matrices.M, matrices.K)).sum()
    assert index.sigma[0] < 1e-13 * scale
    assert index.normalised[0] < 1e-13
    # With a decoupled K, C = alpha M + beta K satisfies Eq. (30b) by itself.
    exact = replace(focalized_system(focalization_height(
        -0.198, np.array([8.4e5, 3.36e5, 3.36e5]), 30.0)), damping_model='rayleigh',
        rayleigh=(2.0, 4e-4))
    matrices = exact.matrices()
    direction = status(exact).direction
    assert eigen_residual(matrices.M[None], matrices.C[None], direction)[0] < 1e-12
    assert status(exact).coupling_ratio[0] < 1e-10
    undamped = status(replace(exact, damping_model='none'))
    assert undamped.damping_residual[0] == 0.0 and undamped.decoupled[0]
    random = random_system(damping_model='rayleigh', rayleigh=(1.0, 1e-4))
    assert status(random).damping_residual[0] == 0.0


def test_nonproportionality_index(random_system, rng) -> None:
    """Normalised index in [0, 1]: 0 for proportional damping or C = 0, > 0 otherwise."""
    for _ in range(20):
        matrices = random_system(separate_dampers=True).matrices()
        index = nonproportionality(matrices.M[None], matrices.K[None], matrices.C[None])
        assert 0.0 < index.normalised[0] <= 1.0
        commutator = (matrices.C @ np.linalg.inv(matrices.M) @ matrices.K
                      - matrices.K @ np.linalg.inv(matrices.M) @ matrices.C)
        assert index.sigma[0] == pytest.approx(np.abs(commutator).sum(), rel=1e-9)
    for _ in range(20):
        a, b = rng.normal(size=(2, 6, 6))
        mass = np.eye(6)[None]
        index = nonproportionality(mass, (a @ a.T)[None], (b @ b.T)[None])
        assert 0.0 <= index.normalised[0] <= 1.0
    zero = nonproportionality(matrices.M[None], matrices.K[None], np.zeros((1, 6, 6)))
    assert zero.normalised[0] == 0.0 and zero.sigma[0] == 0.0


def test_nonproportionality_index_hand_values() -> None:
    """
    Hand values: the Boettcher-Wenzel bound is reached; a small coupling term.

    X = [[0, 1], [1, 0]], Y = [[1, 0], [0, -1]]: |XY - YX| = 2 sqrt 2 = sqrt 2 |X| |Y|.
    K = diag(1..6), C = K + e (E12 + E21): C K - K C = e (E12 - E21), norm sqrt(2) e.
    """
    mass = 3.0 * np.eye(6)[None]
    x, y = np.zeros((6, 6)), np.zeros((6, 6))
    x[0, 1] = x[1, 0] = 1.0
    y[0, 0], y[1, 1] = 1.0, -1.0
    bound = nonproportionality(mass, x[None], y[None])
    assert bound.normalised[0] == pytest.approx(1.0, rel=1e-14)
    assert bound.sigma[0] == pytest.approx(4.0 / 3.0, rel=1e-14)
    stiffness = np.diag(np.arange(1.0, 7.0))
    damping = stiffness + 1e-3 * x
    index = nonproportionality(mass, stiffness[None], damping[None])
    expected = 1e-3 / (np.linalg.norm(damping) * np.linalg.norm(stiffness))
    assert index.normalised[0] == pytest.approx(expected, rel=1e-10)
    assert index.sigma[0] == pytest.approx(2e-3 / 3.0, rel=1e-10)


def test_nonproportionality_invariant_to_units_and_rotation(random_system, rescaled,
                                                            rotation, transformed) -> None:
    """The dimensionless index does not depend on units or on the body frame; sigma does."""
    system = random_system(separate_dampers=True)

    def index(other: MountingSystem):
        matrices = other.matrices()
        return nonproportionality(matrices.M[None], matrices.K[None], matrices.C[None])

    reference = index(system)
    for other in (rescaled(system, 1e3, 1e-3), transformed(system, rotation())):
        assert index(other).normalised[0] == pytest.approx(reference.normalised[0], rel=1e-9)
    assert index(rescaled(system, 1e3, 1e-3)).sigma[0] != pytest.approx(reference.sigma[0])


def test_coupling_ratio_of_constructed_responses(rng) -> None:
    """Ratio of the M-norms of the parts orthogonal to and along q_TRA, worst frequency."""
    mass = np.diag([50.0, 50.0, 50.0, 1.6, 2.4, 2.5])[None]
    direction = np.array([[0.0, 0.0, 0.0, 1.0 / np.sqrt(1.6), 0.0, 0.0]])
    other = np.array([0.0, 1.0 / np.sqrt(50.0), 0.0, 0.0, 0.0, 0.0])      # M-unit, orthogonal
    amplitude = rng.normal(size=4) + 1j * rng.normal(size=4)
    parts = np.array([0.0, 0.3, 0.05, 0.1])
    response = (amplitude[:, None] * direction
                + (parts * amplitude)[:, None] * (1j * other))[None]
    assert coupling_ratio(mass, direction, response)[0] == pytest.approx(0.3, rel=1e-12)
    pure = amplitude[None, :, None] * direction[:, None, :]
    assert coupling_ratio(mass, direction, pure)[0] < 1e-15


@pytest.mark.parametrize('stem, decoupled', [
    ('focalized', True), ('focalized_hydraulic', False), ('focalized_decoupled', True)])
def test_focalized_configs(load_config, stem: str, decoupled: bool) -> None:
    """The paper's section 3.4 designs: decoupled / coupled / decoupled."""
    analysis = analyse(load_config(stem))
    result = analysis.tra
    assert bool(result.decoupled[0]) is decoupled
    assert result.stiffness_residual[0] < 0.01
    if decoupled:
        assert result.damping_residual[0] < 0.01 and result.coupling_ratio[0] < 0.05
        assert result.mode_alignment[0] > 0.99
    else:
        assert result.damping_residual[0] > 0.1 and result.coupling_ratio[0] > 0.5
    index = analysis.nonproportionality.normalised[0]
    if stem == 'focalized':
        assert index < 1e-12       # c proportional to k, mount by mount
    else:
        assert index > 0.05        # high-damped mounts: non-proportional


def test_v6_diesel_config_analyses(load_config) -> None:
    """The default engine: stable, positive frequencies, residuals in range."""
    analysis = analyse(load_config('v6_diesel'))
    assert np.all(analysis.undamped.frequency_hz > 0.0)
    assert analysis.damped.stable[0]
    for value in (analysis.tra.stiffness_residual, analysis.tra.damping_residual):
        assert 0.0 <= value[0] <= 1.0


def test_tra_status_invariant_to_rotation_and_units(random_system, rotation, transformed,
                                                    rescaled) -> None:
    """Residuals, lambdas, aligned mode and coupling ratio survive frame and unit changes."""
    system = replace(random_system(separate_dampers=True),
                     torque_axis=np.array([0.8, 0.36, -0.48]))
    reference = status(system)
    for other in (transformed(system, rotation()), rescaled(system, 1e3, 1e-3)):
        result = status(other)
        for name in ('stiffness_residual', 'damping_residual', 'lambda_k', 'lambda_c',
                     'mode_alignment', 'coupling_ratio'):
            np.testing.assert_allclose(getattr(result, name), getattr(reference, name),
                                       rtol=1e-8, err_msg=name)
        np.testing.assert_array_equal(result.mode_index, reference.mode_index)


def test_batched_tra_status_equals_one_at_a_time(random_system) -> None:
    """Five stacked random designs: per-design results as alone, to round-off."""
    systems = [random_system(separate_dampers=True) for _ in range(5)]
    stacked = tra_status(DesignArrays.from_systems(systems).matrices(), 'mount', 0.01, OMEGA)
    stacked_index = nonproportionality(*(getattr(DesignArrays.from_systems(systems).matrices(),
                                                 name) for name in 'MKC'))
    for n, system in enumerate(systems):
        alone = status(system)
        for name in ('direction', 'stiffness_residual', 'damping_residual', 'lambda_k',
                     'lambda_c', 'mode_alignment', 'coupling_ratio'):
            np.testing.assert_allclose(getattr(stacked, name)[n], getattr(alone, name)[0],
                                       rtol=1e-10, atol=1e-14, err_msg=name)
        assert stacked.mode_index[n] == alone.mode_index[0]
        matrices = system.matrices()
        index = nonproportionality(matrices.M[None], matrices.K[None], matrices.C[None])
        assert stacked_index.normalised[n] == pytest.approx(index.normalised[0], rel=1e-10)
