"""Assembly of M, K and C (Eqs. 2-10) against hand-derived and independent results."""

from dataclasses import replace

from mount_analysis.model import (Body, DesignArrays, element_matrix, lever_matrix,
                                  Mount, MountingSystem, point_transfer_matrix, rotation_matrix)
import numpy as np
import pytest
from reference_model import body_frame_rates, with_mount


def standard_rotation(axis: int, angle_deg: float) -> np.ndarray:
    """Return the active right-handed rotation by ``angle_deg`` about body axis ``axis``."""
    c, s = np.cos(np.radians(angle_deg)), np.sin(np.radians(angle_deg))
    i, j = (axis + 1) % 3, (axis + 2) % 3
    matrix = np.eye(3)
    matrix[i, i] = matrix[j, j] = c
    matrix[i, j], matrix[j, i] = -s, s
    return matrix


def test_rotation_matrix_is_orthonormal_with_det_one(rng: np.random.Generator) -> None:
    """Theta of any angles is a proper rotation (batched evaluation)."""
    angles = rng.uniform(-180.0, 180.0, (200, 3))
    theta = rotation_matrix(angles)
    assert theta.shape == (200, 3, 3)
    np.testing.assert_allclose(np.swapaxes(theta, -1, -2) @ theta,
                               np.broadcast_to(np.eye(3), theta.shape), atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(theta), 1.0, atol=1e-14)


def test_rotation_matrix_is_eq4(rng: np.random.Generator) -> None:
    """Eq. (4) is the transpose of the X-Y-Z product of elementary rotations."""
    for axis in range(3):
        e = np.eye(3)
        np.testing.assert_allclose(standard_rotation(axis, 90.0) @ e[(axis + 1) % 3],
                                   e[(axis + 2) % 3], atol=1e-15)
    for theta, phi, psi in rng.uniform(-90.0, 90.0, (20, 3)):
        expected = (standard_rotation(0, theta) @ standard_rotation(1, phi)
                    @ standard_rotation(2, psi)).T
        np.testing.assert_allclose(rotation_matrix([theta, phi, psi]), expected, atol=1e-14)
    # Entries of Eq. (4) at theta = 30, phi = 45, psi = 60 deg, evaluated by hand.
    s3, s2 = np.sqrt(3.0), np.sqrt(2.0)
    hand = np.array([
        [s2 / 4, s3 / 4 * s3 + 0.5 * s2 / 2 * 0.5, 0.5 * s3 / 2 - s3 / 2 * s2 / 2 * 0.5],
        [-s2 / 2 * s3 / 2, s3 / 2 * 0.5 - 0.5 * s2 / 2 * s3 / 2,
         0.5 * 0.5 + s3 / 2 * s2 / 2 * s3 / 2],
        [s2 / 2, -0.5 * s2 / 2, s3 / 2 * s2 / 2]])
    np.testing.assert_allclose(rotation_matrix([30.0, 45.0, 60.0]), hand, atol=1e-14)


def test_compression_axis_convention() -> None:
    """
    docs/conventions.md's check: theta = +30 deg at y, z < 0 tilts the compression axis to +y.

    That is towards the crank (x) axis above the mount: the compression axis r turns from
    +z by 30 deg towards the vector from the mount to the axis.
    """
    theta = rotation_matrix([30.0, 0.0, 0.0])
    p, q, r = theta.T
    np.testing.assert_allclose(p, [1.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(r, [0.0, 0.5, np.sqrt(3.0) / 2], atol=1e-15)
    np.testing.assert_allclose(np.cross(p, q), r, atol=1e-15)
    position = np.array([0.3, -0.2, -0.1])
    to_axis = np.array([0.0, -position[1], -position[2]])
    cosine = r @ to_axis / np.linalg.norm(to_axis)
    assert cosine > to_axis[2] / np.linalg.norm(to_axis)
    # k_a (largest) along r: the y-z coupling of K_g is positive.
    k_g = body_frame_rates([8.0, 2.0, 1.0], [30.0, 0.0, 0.0])
    assert k_g[1, 2] == pytest.approx((8.0 - 1.0) * 0.5 * np.sqrt(3.0) / 2, rel=1e-14)


def test_lever_matrix_is_the_cross_product(rng: np.random.Generator) -> None:
    """L q_theta = q_theta x r (Eq. 5-7), and [I L] q is the displacement of the point."""
    position = rng.normal(size=(10, 3))
    rotation = rng.normal(size=(10, 3))
    translation = rng.normal(size=(10, 3))
    levers = lever_matrix(position)
    np.testing.assert_allclose(np.einsum('nij,nj->ni', levers, rotation),
                               np.cross(rotation, position), atol=1e-14)
    q = np.concatenate([translation, rotation], axis=1)
    np.testing.assert_allclose(np.einsum('nij,nj->ni', point_transfer_matrix(position), q),
                               translation + np.cross(rotation, position), atol=1e-14)


def test_single_vertical_mount_below_cg_by_hand() -> None:
    """
    A mount at (0, 0, -h) with theta = 0: K written out from its stretches.

    The mount point moves by u = x_t + theta x r = (x - h theta_y, y + h theta_x, z), so the
    strain energy is (k_b (x - h theta_y)^2 + k_c (y + h theta_x)^2 + k_a z^2) / 2.
    """
    h, k_a, k_b, k_c = 0.15, 9.0e5, 3.0e5, 2.0e5
    c_a, c_b, c_c = 400.0, 150.0, 90.0
    expected_k = np.zeros((6, 6))
    expected_k[2, 2] = k_a
    expected_k[0, 0], expected_k[0, 4], expected_k[4, 0], expected_k[4, 4] = (
        k_b, -h * k_b, -h * k_b, h * h * k_b)
    expected_k[1, 1], expected_k[1, 3], expected_k[3, 1], expected_k[3, 3] = (
        k_c, h * k_c, h * k_c, h * h * k_c)
    expected_c = np.zeros((6, 6))
    expected_c[2, 2] = c_a
    expected_c[0, 0], expected_c[0, 4], expected_c[4, 0], expected_c[4, 4] = (
        c_b, -h * c_b, -h * c_b, h * h * c_b)
    expected_c[1, 1], expected_c[1, 3], expected_c[3, 1], expected_c[3, 3] = (
        c_c, h * c_c, h * c_c, h * h * c_c)
    inertia = Body.tensor_from_components([1.5, 2.5, 3.0, 0.1, -0.2, 0.05])
    system = MountingSystem(
        Body(60.0, inertia),
        (Mount('m1', np.array([0.0, 0.0, -h]), np.zeros(3), np.array([k_a, k_b, k_c]),
               np.array([c_a, c_b, c_c])),),
        damping_model='mount')
    matrices = system.matrices()
    np.testing.assert_allclose(matrices.K, expected_k, rtol=1e-14, atol=1e-9)
    np.testing.assert_allclose(matrices.C, expected_c, rtol=1e-14, atol=1e-12)
    expected_m = np.zeros((6, 6))
    expected_m[:3, :3] = 60.0 * np.eye(3)
    expected_m[3:, 3:] = [[1.5, 0.1, -0.2], [0.1, 2.5, 0.05], [-0.2, 0.05, 3.0]]
    np.testing.assert_array_equal(matrices.M, expected_m)
    np.testing.assert_array_equal(matrices.T, [0.0, 0.0, 0.0, 1.0, 0.0, 0.0])


def test_inclined_mount_by_hand() -> None:
    """
    A mount at (a, -b, -h), theta = 30 deg: K_g and the 6x6 K from the stretches by hand.

    Local axes: p = (1, 0, 0), q = (0, c, -s), r = (0, s, c) with s = sin 30, c = cos 30.
    """
    s, c = 0.5, np.sqrt(3.0) / 2
    k_a, k_b, k_c = 8.4e5, 3.36e5, 2.0e5
    a, b, h = 0.318, 0.198, 0.094
    expected_kg = np.array([[k_b, 0.0, 0.0],
                            [0.0, k_c * c * c + k_a * s * s, (k_a - k_c) * s * c],
                            [0.0, (k_a - k_c) * s * c, k_c * s * s + k_a * c * c]])
    np.testing.assert_allclose(body_frame_rates([k_a, k_b, k_c], [30.0, 0.0, 0.0]), expected_kg,
                               rtol=1e-14, atol=1e-9)
    # Stretch along each axis e: e . x_t + (r x e) . theta.
    r = np.array([a, -b, -h])
    rows = [
        (k_b, [1.0, 0.0, 0.0, 0.0, -h, b]),
        (k_c, [0.0, c, -s, b * s + h * c, a * s, a * c]),
        (k_a, [0.0, s, c, -b * c + h * s, -a * c, a * s]),
    ]
    for axis, (_, row) in zip(rotation_matrix([30.0, 0.0, 0.0]).T, rows):
        np.testing.assert_allclose(row[:3], axis, atol=1e-15)
        np.testing.assert_allclose(row[3:], np.cross(r, axis), atol=1e-15)
    expected_k = sum(rate * np.outer(row, row) for rate, row in rows)
    actual = element_matrix([k_a, k_b, k_c], [30.0, 0.0, 0.0], r)
    np.testing.assert_allclose(actual, expected_k, rtol=1e-13, atol=1e-8)


def test_random_assembly_equals_strain_energy_form(random_system, reference_element) -> None:
    """K and C of random designs (separate dampers) equal the strain-energy assembly."""
    system = random_system(mounts=5, separate_dampers=True)
    matrices = system.matrices()
    k = sum(reference_element(m.stiffness, rotation_matrix(m.orientation_deg), m.position)
            for m in system.mounts)
    c = sum(reference_element(m.damping, rotation_matrix(m.damper_orientation_deg),
                              m.damper_position) for m in system.mounts)
    np.testing.assert_allclose(matrices.K, k, rtol=1e-12, atol=1e-12 * np.abs(k).max())
    np.testing.assert_allclose(matrices.C, c, rtol=1e-12, atol=1e-12 * np.abs(c).max())
    for matrix in (matrices.K, matrices.C):
        np.testing.assert_array_equal(matrix, matrix.T)
        assert np.linalg.eigvalsh(matrix).min() > 0.0


def test_mount_matrices_give_the_wrench_on_the_chassis(random_system, rng) -> None:
    """K_i q + C_i v = [f; r x f] with f = K_g (x + theta x r) + C_g (v + omega x r_d)."""
    system = random_system(mounts=3, separate_dampers=True)
    design = system.design()
    q, v = rng.normal(size=6), rng.normal(size=6)
    springs = design.mount_stiffness_matrices()[0]
    dampers = design.mount_damping_matrices()[0]
    for i, mount in enumerate(system.mounts):
        k_g = body_frame_rates(mount.stiffness, mount.orientation_deg)
        c_g = body_frame_rates(mount.damping, mount.damper_orientation_deg)
        spring_force = k_g @ (q[:3] + np.cross(q[3:], mount.position))
        damper_force = c_g @ (v[:3] + np.cross(v[3:], mount.damper_position))
        expected = np.concatenate([
            spring_force + damper_force,
            np.cross(mount.position, spring_force)
            + np.cross(mount.damper_position, damper_force)])
        np.testing.assert_allclose(springs[i] @ q + dampers[i] @ v, expected, rtol=1e-12,
                                   atol=1e-9)
    matrices = design.matrices()
    np.testing.assert_allclose(springs.sum(axis=0), matrices.K[0], rtol=1e-14)
    np.testing.assert_allclose(dampers.sum(axis=0), matrices.C[0], rtol=1e-14)


def test_separate_damper_changes_c_only(random_system, reference_element) -> None:
    """Moving and turning a damping element changes C, never M, K or T."""
    system = random_system(mounts=4)
    moved = with_mount(system, 1,
                       damper_position=system.mounts[1].position + [0.0, 0.1, -0.05],
                       damper_orientation_deg=np.array([10.0, -20.0, 5.0]))
    before, after = system.matrices(), moved.matrices()
    np.testing.assert_array_equal(after.M, before.M)
    np.testing.assert_array_equal(after.K, before.K)
    np.testing.assert_array_equal(after.T, before.T)
    mount = moved.mounts[1]
    delta = (reference_element(mount.damping, rotation_matrix(mount.damper_orientation_deg),
                               mount.damper_position)
             - reference_element(mount.damping, rotation_matrix(mount.orientation_deg),
                                 mount.position))
    assert np.abs(delta).max() > 1e-3 * np.abs(before.C).max()
    np.testing.assert_allclose(after.C - before.C, delta, atol=1e-10 * np.abs(before.C).max())


def test_rayleigh_and_no_damping(random_system) -> None:
    """'rayleigh' gives C = alpha M + beta K (mounts carry beta K_i); 'none' gives C = 0."""
    alpha, beta = 3.0, 2e-4
    system = random_system(damping_model='rayleigh', rayleigh=(alpha, beta))
    matrices = system.matrices()
    np.testing.assert_allclose(matrices.C, alpha * matrices.M + beta * matrices.K, rtol=1e-13)
    mount_damping = system.design().mount_damping_matrices()[0].sum(axis=0)
    np.testing.assert_allclose(mount_damping, beta * matrices.K, rtol=1e-13)
    silent = replace(system, damping_model='none').matrices()
    np.testing.assert_array_equal(silent.C, np.zeros((6, 6)))
    with pytest.raises(ValueError, match='damping model'):
        replace(system, damping_model='viscous').matrices()


def test_rigid_rotation_of_the_system_rotates_the_matrices(random_system, rotation,
                                                           transformed, q_transform,
                                                           euler_angles) -> None:
    """Rotating everything by R gives M' = G M G^T etc. with G = blockdiag(R, R)."""
    system = random_system(mounts=4, separate_dampers=True)
    for _ in range(5):
        r = rotation()
        for angles in (m.orientation_deg for m in system.mounts):
            axes = r @ rotation_matrix(angles)
            np.testing.assert_allclose(rotation_matrix(euler_angles(axes)), axes, atol=1e-13)
        g = q_transform(r)
        before, after = system.matrices(), transformed(system, r).matrices()
        for name in ('M', 'K', 'C'):
            expected = g @ getattr(before, name) @ g.T
            np.testing.assert_allclose(getattr(after, name), expected,
                                       atol=1e-12 * np.abs(expected).max())
        np.testing.assert_allclose(after.T, g @ before.T, atol=1e-15)


def test_inertia_components_are_the_tensor_entries() -> None:
    """[Ixx, Iyy, Izz, Ixy, Ixz, Iyz] are J[0,0], J[1,1], J[2,2], J[0,1], J[0,2], J[1,2]."""
    components = [2.519, 4.458, 4.409, -0.1678, -0.5385, 0.0947]
    tensor = Body.tensor_from_components(components)
    assert tensor[0, 1] == tensor[1, 0] == -0.1678
    assert tensor[0, 2] == tensor[2, 0] == -0.5385
    assert tensor[1, 2] == tensor[2, 1] == 0.0947
    assert Body(1.0, tensor).components() == components


def test_design_batches(random_system) -> None:
    """Batches need one mount set and damping model; repeat copies design 0."""
    first, second = random_system(), random_system()
    design = DesignArrays.from_systems([first, second])
    assert design.size == 2
    np.testing.assert_array_equal(design.matrices().K[1], second.matrices().K)
    copies = design.repeat(3)
    assert copies.size == 3
    np.testing.assert_array_equal(copies.matrices().K, np.stack([first.matrices().K] * 3))
    with pytest.raises(ValueError, match='mount names'):
        DesignArrays.from_systems([first, random_system(mounts=3)])
    with pytest.raises(ValueError, match='damping model'):
        DesignArrays.from_systems([first, replace(second, damping_model='none')])
