"""
Batched analyses agree with the single-design ones and with independent per-design solvers.

A batch of random designs is analysed at once; every design is then analysed alone (N = 1)
and with a straightforward scipy implementation, and the results must agree to round-off.
"""

from dataclasses import replace

from mount_analysis.modal import complex_modes, undamped_modes
from mount_analysis.model import DesignArrays, MountingSystem
from mount_analysis.response import frequency_response
from mount_analysis.tra import tra_status
import numpy as np
import pytest
import scipy.linalg

BATCH = 12
RTOL = 1e-9


@pytest.fixture(params=['mount', 'rayleigh', 'none'])
def systems(request, random_system, rng) -> list[MountingSystem]:
    """Return a batch of random systems with random torque axes (one damping model)."""
    out = []
    for _ in range(BATCH):
        axis = rng.normal(size=3)
        system = random_system(4, request.param, rayleigh=(0.5, 2e-4),
                               separate_dampers=request.param == 'mount')
        out.append(replace(system, torque_axis=axis / np.linalg.norm(axis)))
    return out


def close(actual: np.ndarray, expected: np.ndarray, rtol: float = RTOL) -> None:
    """Assert agreement relative to the largest entry of ``expected``."""
    expected = np.asarray(expected)
    scale = max(float(np.max(np.abs(expected))), 1e-300)
    np.testing.assert_allclose(actual, expected, rtol=0.0, atol=rtol * scale)


def test_matrices_batched_equal_single(systems):
    """Assembling a batch gives each design's own matrices."""
    batch = DesignArrays.from_systems(systems).matrices()
    for i, system in enumerate(systems):
        single = system.matrices()
        for name in 'MKCT':
            close(getattr(batch, name)[i], getattr(single, name))


def test_undamped_modes_batched_equal_single_and_scipy(systems):
    """Frequencies, shapes and KED of a batch equal N = 1 and scipy.linalg.eigh(K, M)."""
    batch = DesignArrays.from_systems(systems).matrices()
    modes = undamped_modes(batch.M, batch.K)
    for i, system in enumerate(systems):
        single_matrices = system.design().matrices()
        single = undamped_modes(single_matrices.M, single_matrices.K)
        close(modes.frequency_hz[i], single.frequency_hz[0])
        close(modes.shapes[i], single.shapes[0])
        close(modes.ked_percent[i], single.ked_percent[0])
        m, k = batch.M[i], batch.K[i]
        eigenvalues, vectors = scipy.linalg.eigh(k, m)
        close(modes.eigenvalues[i], eigenvalues)
        energy = vectors * (m @ vectors)
        ked = 100.0 * energy / energy.sum(axis=0)
        close(modes.ked_percent[i], ked, 1e-7)
        # Shapes equal scipy's up to the sign of each column.
        signs = np.sign(np.sum(modes.shapes[i] * (m @ vectors), axis=0))
        close(modes.shapes[i], vectors * signs, 1e-7)


def test_complex_modes_batched_equal_single_and_scipy(systems):
    """Poles and shapes of a batch equal N = 1; poles equal scipy.linalg.eig of the pencil."""
    batch = DesignArrays.from_systems(systems).matrices()
    modes = complex_modes(batch.M, batch.K, batch.C)
    for i, system in enumerate(systems):
        single_matrices = system.design().matrices()
        single = complex_modes(single_matrices.M, single_matrices.K, single_matrices.C)
        close(modes.poles[i], single.poles[0])
        close(modes.shapes[i], single.shapes[0])
        close(modes.damping_ratio[i], single.damping_ratio[0])
        close(modes.complexity[i], single.complexity[0], 1e-7)
        m, k, c = batch.M[i], batch.K[i], batch.C[i]
        # The quadratic pencil as a generalised linear one: [[0, I], [-K, -C]] z = s [[I, 0],
        # [0, M]] z, with no inverse of M.
        zero, eye = np.zeros((6, 6)), np.eye(6)
        poles = scipy.linalg.eig(np.block([[zero, eye], [-k, -c]]),
                                 np.block([[eye, zero], [zero, m]]), right=False)
        upper = poles[poles.imag >= -1e-9 * np.abs(poles)]
        if upper.size == 6:  # underdamped: one pole per mode in the upper half plane
            close(modes.poles[i], upper[np.argsort(np.abs(upper))], 1e-7)
        # Every kept pole is a pole of the pencil.
        distance = np.min(np.abs(modes.poles[i][:, None] - poles[None, :]), axis=1)
        assert np.all(distance <= 1e-7 * np.abs(poles).max())


def reference_residual(m: np.ndarray, x: np.ndarray, q: np.ndarray) -> float:
    """Return the sine of the angle between M^-1/2 X q and M^1/2 q (scipy's sqrtm)."""
    root = np.real(scipy.linalg.sqrtm(m))
    a = np.linalg.solve(root, x @ q)
    b = root @ q
    cosine = abs(a @ b) / (np.linalg.norm(a) * np.linalg.norm(b))
    return float(np.sqrt(max(0.0, 1.0 - cosine * cosine)))


def test_tra_status_batched_equal_single_and_reference(systems):
    """TRA residuals, lambdas and flags of a batch equal N = 1 and a direct computation."""
    model = systems[0].damping_model
    omega = 2.0 * np.pi * np.geomspace(1.0, 80.0, 50)
    batch = DesignArrays.from_systems(systems).matrices()
    status = tra_status(batch, model, 0.01, omega)
    for i, system in enumerate(systems):
        single = tra_status(system.design().matrices(), model, 0.01, omega)
        for name in ('direction', 'stiffness_residual', 'damping_residual', 'lambda_k',
                     'lambda_c', 'mode_alignment', 'coupling_ratio'):
            close(getattr(status, name)[i], getattr(single, name)[0])
        assert status.mode_index[i] == single.mode_index[0]
        assert status.decoupled[i] == single.decoupled[0]
        m, k, c, t = batch.M[i], batch.K[i], batch.C[i], batch.T[i]
        q = np.linalg.solve(m, t)
        q = q / np.sqrt(q @ m @ q)
        close(np.abs(status.direction[i]), np.abs(q))
        assert status.stiffness_residual[i] == pytest.approx(reference_residual(m, k, q),
                                                             rel=1e-6, abs=1e-12)
        if model == 'mount':
            assert status.damping_residual[i] == pytest.approx(reference_residual(m, c, q),
                                                               rel=1e-6, abs=1e-12)


def test_frf_batched_equal_single_and_solve_loop(systems):
    """The FRF of a batch over many frequencies equals a loop of np.linalg.solve."""
    omega = 2.0 * np.pi * np.geomspace(0.5, 200.0, 301)
    batch = DesignArrays.from_systems(systems).matrices()
    response = frequency_response(batch.M, batch.K, batch.C, batch.T, omega)
    assert response.shape == (BATCH, omega.size, 6)
    for i, system in enumerate(systems):
        single = system.design().matrices()
        alone = frequency_response(single.M, single.K, single.C, single.T, omega)
        close(response[i], alone[0])
        m, k, c, t = batch.M[i], batch.K[i], batch.C[i], batch.T[i]
        loop = np.array([np.linalg.solve(k - w * w * m + 1j * w * c, t) for w in omega])
        close(response[i], loop, 1e-8)
