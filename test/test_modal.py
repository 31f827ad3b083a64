"""
Undamped and complex modes: orthogonality, invariance, symmetry and limiting cases.

Reference eigen-solutions come from scipy.linalg.eigh / eig of the textbook forms, not from the
package.
"""

from dataclasses import replace

from mount_analysis.model import Body, DesignArrays, MountingSystem
from mount_analysis.modal import complex_modes, mode_alignment, undamped_modes
import numpy as np
import pytest
import scipy.linalg

EVEN_Y = [0, 2, 4]      # x, z, theta_y: unchanged by the mirror y -> -y
ODD_Y = [1, 3, 5]       # y, theta_x, theta_z: change sign


def batch(*matrices: np.ndarray) -> list[np.ndarray]:
    """Add a design axis to (6, 6) matrices."""
    return [np.asarray(m)[None] for m in matrices]


def mac(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Return the modal assurance criterion matrix |a_r^H b_s|^2 / (|a_r|^2 |b_s|^2)."""
    cross = np.abs(a.conj().T @ b) ** 2
    return cross / np.outer(np.sum(np.abs(a) ** 2, axis=0), np.sum(np.abs(b) ** 2, axis=0))


def test_undamped_modes_are_mass_orthonormal(random_system) -> None:
    """u^T M u = I, u^T K u = diag(w^2), eigenvalues as scipy's generalised eigh."""
    matrices = random_system(mounts=4).matrices()
    modes = undamped_modes(*batch(matrices.M, matrices.K))
    shapes = modes.shapes[0]
    np.testing.assert_allclose(shapes.T @ matrices.M @ shapes, np.eye(6), atol=1e-12)
    expected = scipy.linalg.eigh(matrices.K, matrices.M, eigvals_only=True)
    np.testing.assert_allclose(modes.eigenvalues[0], expected, rtol=1e-11)
    np.testing.assert_allclose(shapes.T @ matrices.K @ shapes, np.diag(expected),
                               atol=1e-10 * expected.max())
    np.testing.assert_allclose(modes.frequency_hz[0], np.sqrt(expected) / (2 * np.pi),
                               rtol=1e-11)
    assert np.all(np.diff(modes.frequency_hz[0]) > 0.0)


def test_kinetic_energy_distribution(random_system) -> None:
    """KED columns sum to 100 (products of inertia included) and follow E = u (M u) * 100."""
    matrices = random_system(mounts=4).matrices()
    assert abs(matrices.M[3, 4]) > 1e-3        # the random body has products of inertia
    modes = undamped_modes(*batch(matrices.M, matrices.K))
    ked = modes.ked_percent[0]
    np.testing.assert_allclose(ked.sum(axis=0), 100.0, rtol=1e-12)
    u = modes.shapes[0]
    np.testing.assert_allclose(ked, 100.0 * u * (matrices.M @ u), atol=1e-10)
    np.testing.assert_array_equal(modes.dominant_dof[0], np.argmax(ked, axis=0))
    dominant = np.take_along_axis(u, modes.dominant_dof[0][None], axis=0)
    assert np.all(dominant > 0.0)


def test_uncoupled_system_has_pure_modes() -> None:
    """Diagonal M and K: each mode is one dof with 100 % of the kinetic energy."""
    mass = np.diag([50.0, 50.0, 50.0, 1.6, 2.4, 2.5])
    stiffness = np.diag([3.0e6, 1.0e6, 2.0e6, 4.0e4, 9.0e4, 1.0e4])
    modes = undamped_modes(*batch(mass, stiffness))
    order = np.argsort(np.diag(stiffness) / np.diag(mass))
    np.testing.assert_array_equal(modes.dominant_dof[0], order)
    expected = np.zeros((6, 6))
    expected[order, np.arange(6)] = 100.0
    np.testing.assert_allclose(modes.ked_percent[0], expected, atol=1e-10)
    np.testing.assert_allclose(modes.frequency_hz[0],
                               np.sqrt(np.sort(np.diag(stiffness) / np.diag(mass))) / 2 / np.pi,
                               rtol=1e-13)


def test_negative_stiffness_mode_has_negative_frequency() -> None:
    """An unstable direction cannot pass as a mode: its frequency comes out negative."""
    stiffness = np.diag([-4.0e5, 1.0e6, 2.0e6, 4.0e4, 9.0e4, 1.0e4])
    modes = undamped_modes(*batch(np.diag([50.0] * 3 + [2.0] * 3), stiffness))
    assert modes.frequency_hz[0, 0] == pytest.approx(-np.sqrt(4.0e5 / 50.0) / 2 / np.pi)
    assert np.all(modes.frequency_hz[0, 1:] > 0.0)


def test_complex_modes_solve_the_quadratic_eigenproblem(random_system) -> None:
    """(s^2 M + s C + K) u = 0 for every kept pole; u^H M u = 1; sorted; one per mode."""
    matrices = random_system(mounts=4, separate_dampers=True).matrices()
    modes = complex_modes(*batch(matrices.M, matrices.K, matrices.C))
    poles, shapes = modes.poles[0], modes.shapes[0]
    reference = scipy.linalg.eigvals(
        np.block([[np.zeros((6, 6)), np.eye(6)],
                  [-np.linalg.solve(matrices.M, matrices.K),
                   -np.linalg.solve(matrices.M, matrices.C)]]))
    upper = np.sort_complex(reference[reference.imag > 0.0])
    np.testing.assert_allclose(np.sort_complex(poles), upper, rtol=1e-10)
    for s, u in zip(poles, shapes.T):
        residual = (s * s * matrices.M + s * matrices.C + matrices.K) @ u
        assert np.linalg.norm(residual) < 1e-9 * np.linalg.norm(matrices.K) * np.linalg.norm(u)
        assert (u.conj() @ matrices.M @ u).real == pytest.approx(1.0, rel=1e-12)
    assert np.all(np.diff(np.abs(poles)) >= 0.0)
    np.testing.assert_allclose(modes.natural_frequency_hz[0], np.abs(poles) / 2 / np.pi)
    np.testing.assert_allclose(modes.damped_frequency_hz[0], poles.imag / 2 / np.pi)
    np.testing.assert_allclose(modes.damping_ratio[0], -poles.real / np.abs(poles))
    assert modes.stable[0]
    assert np.all((modes.complexity >= 0.0) & (modes.complexity <= 1.0))
    assert modes.complexity.max() > 1e-6       # random dampers: non-proportional


def test_complex_modes_tend_to_the_undamped_ones(random_system) -> None:
    """As C -> 0 the poles tend to j w_r, the shapes to u_r, zeta to u^T C u / (2 w)."""
    matrices = random_system(mounts=4, separate_dampers=True).matrices()
    undamped = undamped_modes(*batch(matrices.M, matrices.K))
    omega = 2 * np.pi * undamped.frequency_hz[0]
    u = undamped.shapes[0]
    first_order = np.einsum('ir,ij,jr->r', u, matrices.C, u) / (2 * omega)
    errors = []
    for scale in (1e-2, 1e-4, 1e-6):
        damped = complex_modes(*batch(matrices.M, matrices.K, scale * matrices.C))
        frequency_error = np.abs(damped.natural_frequency_hz[0] / undamped.frequency_hz[0] - 1)
        shape_error = 1.0 - np.diag(mac(damped.shapes[0], u))
        zeta_error = np.abs(damped.damping_ratio[0] / (scale * first_order) - 1)
        errors.append((frequency_error.max(), shape_error.max(), zeta_error.max()))
    frequency, shape, zeta = errors[-1]
    assert frequency < 1e-10 and shape < 1e-9 and zeta < 1e-5
    # The errors do shrink with C (they are of second, second and first order).
    assert errors[0][0] > 1e3 * errors[1][0] and errors[0][2] > 50 * errors[1][2]


def test_rayleigh_damping_gives_real_modes(random_system) -> None:
    """
    Rayleigh damping gives real modes: the undamped frequencies and shapes.

    C = alpha M + beta K: real shapes (phase 0/180) and zeta_r = (alpha / w_r + beta w_r) / 2.
    """
    alpha, beta = 4.0, 3e-4
    matrices = random_system(mounts=4, damping_model='rayleigh',
                             rayleigh=(alpha, beta)).matrices()
    damped = complex_modes(*batch(matrices.M, matrices.K, matrices.C))
    eigenvalues, vectors = scipy.linalg.eigh(matrices.K, matrices.M)
    omega = np.sqrt(eigenvalues)
    np.testing.assert_allclose(damped.damping_ratio[0], (alpha / omega + beta * omega) / 2,
                               rtol=1e-9)
    np.testing.assert_allclose(2 * np.pi * damped.natural_frequency_hz[0], omega, rtol=1e-10)
    shapes = damped.shapes[0]
    np.testing.assert_allclose(damped.complexity[0], 0.0, atol=1e-10)
    assert np.abs(shapes.imag).max() < 1e-8 * np.abs(shapes).max()
    phase = np.degrees(np.angle(shapes[np.abs(shapes) > 1e-6 * np.abs(shapes).max()]))
    np.testing.assert_allclose(np.minimum(np.abs(phase), np.abs(np.abs(phase) - 180.0)), 0.0,
                               atol=1e-6)
    np.testing.assert_allclose(np.diag(mac(shapes, vectors)), 1.0, atol=1e-12)


def test_overdamped_mode_keeps_the_slower_real_pole() -> None:
    """A mode with zeta = 2 keeps s = -w (zeta - sqrt(zeta^2 - 1)); the others are untouched."""
    mass = np.diag([50.0, 50.0, 50.0, 1.6, 2.4, 2.5])
    stiffness = np.diag([3.0e6, 1.0e6, 2.0e6, 4.0e4, 9.0e4, 1.0e4])
    omega = np.sqrt(np.diag(stiffness) / np.diag(mass))
    zeta = np.array([0.05, 0.1, 2.0, 0.2, 0.02, 0.3])
    damping = np.diag(2 * zeta * omega * np.diag(mass))
    modes = complex_modes(*batch(mass, stiffness, damping))
    slow = -omega[2] * (zeta[2] - np.sqrt(zeta[2] ** 2 - 1))
    poles = modes.poles[0]
    assert np.sum(np.isclose(poles, slow, rtol=1e-10)) == 1
    under = np.delete(np.arange(6), 2)
    expected = -zeta[under] * omega[under] + 1j * omega[under] * np.sqrt(1 - zeta[under] ** 2)
    np.testing.assert_allclose(np.sort_complex(poles[~np.isclose(poles, slow)]),
                               np.sort_complex(expected), rtol=1e-10)
    assert modes.damping_ratio[0][np.isclose(poles, slow)] == pytest.approx(1.0)


def test_two_overdamped_modes_keep_one_pole_each() -> None:
    """
    Two overdamped modes: each keeps its own slower pole.

    Even when the second mode's slow pole is faster than both poles of the first (w = 10,
    zeta = 1.01; w = 50, zeta = 1.5: poles -8.7, -11.5 and -19.1, -130.9 rad/s).
    """
    omega = np.array([10.0, 50.0, 100.0, 200.0, 300.0, 400.0])
    zeta = np.array([1.01, 1.5, 0.1, 0.1, 0.1, 0.1])
    rotation = np.linalg.qr(np.random.default_rng(3).normal(size=(6, 6)))[0]
    mass = np.eye(6)
    stiffness = rotation @ np.diag(omega ** 2) @ rotation.T
    damping = rotation @ np.diag(2 * zeta * omega) @ rotation.T
    modes = complex_modes(*batch(mass, stiffness, damping))
    slow = -omega[:2] * (zeta[:2] - np.sqrt(zeta[:2] ** 2 - 1))
    np.testing.assert_allclose(modes.poles[0, :2], slow, rtol=1e-9)
    np.testing.assert_allclose(modes.natural_frequency_hz[0, 2:], omega[2:] / 2 / np.pi,
                               rtol=1e-10)
    np.testing.assert_allclose(np.diag(mac(modes.shapes[0], rotation)), 1.0, atol=1e-9)


def test_modes_unchanged_by_a_rigid_rotation_or_mirror(random_system, rotation,
                                                       transformed) -> None:
    """Rotating (or mirroring) body, mounts, dampers and torque axis changes no mode."""
    system = random_system(mounts=4, separate_dampers=True)
    reference = system.matrices()
    undamped = undamped_modes(*batch(reference.M, reference.K))
    damped = complex_modes(*batch(reference.M, reference.K, reference.C))
    for transform in (rotation(), rotation(), np.diag([1.0, -1.0, 1.0]) @ rotation()):
        moved = transformed(system, transform).matrices()
        assert np.abs(moved.K - reference.K).max() > 1e-2 * np.abs(reference.K).max()
        moved_undamped = undamped_modes(*batch(moved.M, moved.K))
        moved_damped = complex_modes(*batch(moved.M, moved.K, moved.C))
        np.testing.assert_allclose(moved_undamped.frequency_hz, undamped.frequency_hz,
                                   rtol=1e-11)
        np.testing.assert_allclose(moved_damped.poles, damped.poles, rtol=1e-10)
        np.testing.assert_allclose(moved_damped.complexity, damped.complexity, atol=1e-10)


@pytest.mark.parametrize('length, mass', [(1e3, 1e-3), (1e3, 1.0), (1e-2, 1e3)],
                         ids=['t-mm-s-N', 'kg-mm-s-mN', 'Mg-cm'])
def test_modes_unchanged_by_units(random_system, rescaled, length: float,
                                  mass: float) -> None:
    """
    The same modes in other consistent units.

    Millimetres with tonnes (N/mm, t mm^2), or with kg (mN/mm, kg mm^2).
    (Lengths in mm with kg and N/mm together are not a consistent set: it would scale w^2 by
    1/1000.)
    """
    system = random_system(mounts=4, separate_dampers=True)
    reference = system.matrices()
    scaled = rescaled(system, length, mass).matrices()
    assert scaled.K[0, 0] == pytest.approx(mass * reference.K[0, 0])
    assert scaled.M[3, 3] == pytest.approx(mass * length ** 2 * reference.M[3, 3])
    undamped = undamped_modes(*batch(reference.M, reference.K))
    scaled_undamped = undamped_modes(*batch(scaled.M, scaled.K))
    np.testing.assert_allclose(scaled_undamped.frequency_hz, undamped.frequency_hz, rtol=1e-10)
    np.testing.assert_allclose(scaled_undamped.ked_percent, undamped.ked_percent, atol=1e-8)
    damped = complex_modes(*batch(reference.M, reference.K, reference.C))
    scaled_damped = complex_modes(*batch(scaled.M, scaled.K, scaled.C))
    np.testing.assert_allclose(scaled_damped.poles, damped.poles, rtol=1e-9)
    np.testing.assert_allclose(scaled_damped.complexity, damped.complexity, atol=1e-9)


def y_symmetric_system(random_system, mirrored) -> MountingSystem:
    """Return a random system symmetric about the x-z plane (Ixy = Iyz = 0)."""
    base = random_system(mounts=2, separate_dampers=True)
    inertia = np.array([[2.2, 0.0, -0.3], [0.0, 2.9, 0.0], [-0.3, 0.0, 2.6]])
    return mirrored(replace(base, body=Body(80.0, inertia)), 1)


def test_mirror_symmetric_system_splits_into_symmetric_and_antisymmetric_modes(
        random_system, mirrored) -> None:
    """
    A y-mirror symmetric system: no coupling of (x, z, theta_y) with (y, theta_x, theta_z).

    Every mode, undamped or complex, lives in one of the two groups only.
    """
    matrices = y_symmetric_system(random_system, mirrored).matrices()
    for name in ('M', 'K', 'C'):
        matrix = getattr(matrices, name)
        assert np.abs(matrix[np.ix_(EVEN_Y, ODD_Y)]).max() < 1e-12 * np.abs(matrix).max()
        assert np.abs(matrix[np.ix_(EVEN_Y, EVEN_Y)]).max() > 1e-3 * np.abs(matrix).max()
    undamped = undamped_modes(*batch(matrices.M, matrices.K)).shapes[0]
    damped = complex_modes(*batch(matrices.M, matrices.K, matrices.C)).shapes[0]
    for shapes in (undamped, damped):
        even = np.linalg.norm(shapes[EVEN_Y], axis=0)
        odd = np.linalg.norm(shapes[ODD_Y], axis=0)
        pure = np.minimum(even, odd) / np.maximum(even, odd)
        assert pure.max() < 1e-9
        assert np.sum(even > odd) == 3


def test_mode_alignment() -> None:
    """The M-weighted cosine is 1 for a mode with itself, 0 with another mode, in [0, 1]."""
    mass = np.diag([50.0, 50.0, 50.0, 1.6, 2.4, 2.5])
    mass[3, 4] = mass[4, 3] = 0.2
    rng = np.random.default_rng(7)
    stiffness = rng.normal(size=(6, 6))
    stiffness = stiffness @ stiffness.T + 6 * np.eye(6)
    shapes = undamped_modes(*batch(mass, stiffness)).shapes
    for r in range(6):
        alignment = mode_alignment(mass[None], shapes, 3.7 * shapes[:, :, r])[0]
        np.testing.assert_allclose(alignment, np.eye(6)[r], atol=1e-12)
    direction = rng.normal(size=(1, 6))
    alignment = mode_alignment(mass[None], shapes, direction)[0]
    assert np.all((alignment >= 0.0) & (alignment <= 1.0))
    # The squared cosines with an M-orthonormal basis sum to one (Parseval).
    assert np.sum(alignment ** 2) == pytest.approx(1.0, rel=1e-12)


def test_batched_modes_equal_one_at_a_time(random_system) -> None:
    """Stacked designs give, per design, the results of the design alone."""
    systems = [random_system(mounts=4, separate_dampers=True) for _ in range(5)]
    stacked = DesignArrays.from_systems(systems).matrices()
    undamped = undamped_modes(stacked.M, stacked.K)
    damped = complex_modes(stacked.M, stacked.K, stacked.C)
    for n, system in enumerate(systems):
        single = system.design().matrices()
        alone = undamped_modes(single.M, single.K)
        alone_damped = complex_modes(single.M, single.K, single.C)
        np.testing.assert_allclose(undamped.frequency_hz[n], alone.frequency_hz[0], rtol=1e-12)
        np.testing.assert_allclose(undamped.ked_percent[n], alone.ked_percent[0], atol=1e-9)
        np.testing.assert_allclose(np.abs(np.diag(mac(undamped.shapes[n], alone.shapes[0]))),
                                   1.0, atol=1e-10)
        np.testing.assert_allclose(damped.poles[n], alone_damped.poles[0], rtol=1e-10)
        np.testing.assert_allclose(damped.complexity[n], alone_damped.complexity[0],
                                   atol=1e-10)
