"""
Frequency and time responses against modal sums, ODE solutions, energy and equilibrium.

The references are independent: scipy's eigh for the modal sum, solve_ivp (rtol 1e-10) for
the time response, scipy.signal.cont2discrete and a Taylor series for the ZOH step.
"""

from dataclasses import replace

from mount_analysis.model import DesignArrays, SystemMatrices
from mount_analysis.response import (frequency_response, impulse_response,
                                     modal_frequency_response, mount_wrench_response,
                                     sampled_response, state_space, ZohStepper)
from mount_analysis.tra import tra_direction
from mount_analysis.zoh import zoh_discretise
import numpy as np
import pytest
from reference_model import body_frame_rates
import scipy.integrate
import scipy.linalg
import scipy.signal

OMEGA = 2 * np.pi * np.geomspace(0.5, 150.0, 200)


def ode_solution(matrices: SystemMatrices, state: np.ndarray, force: np.ndarray,
                 times: np.ndarray) -> np.ndarray:
    """Integrate M q'' + C q' + K q = f (constant f) with solve_ivp to rtol 1e-10."""
    inverse_mass = np.linalg.inv(matrices.M)

    def rate(_, x):
        q, v = x[:6], x[6:]
        return np.concatenate([v, inverse_mass @ (force - matrices.K @ q - matrices.C @ v)])

    scale = np.abs(state).max()
    solution = scipy.integrate.solve_ivp(rate, (times[0], times[-1]), state, method='DOP853',
                                         t_eval=times, rtol=1e-10, atol=1e-13 * scale)
    assert solution.success
    return solution.y.T


def energy(matrices: SystemMatrices, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Return the kinetic plus potential energy of each sample."""
    return 0.5 * (np.einsum('si,ij,sj->s', v, matrices.M, v)
                  + np.einsum('si,ij,sj->s', q, matrices.K, q))


def taylor_exponential(matrix: np.ndarray) -> np.ndarray:
    """Return exp(matrix) by scaling and squaring of a 30-term Taylor series."""
    squarings = max(0, int(np.ceil(np.log2(max(np.abs(matrix).sum(axis=1).max(), 1e-300)))) + 4)
    scaled = matrix / 2.0 ** squarings
    result, term = np.eye(matrix.shape[0]), np.eye(matrix.shape[0])
    for k in range(1, 30):
        term = term @ scaled / k
        result = result + term
    for _ in range(squarings):
        result = result @ result
    return result


def test_frf_equals_the_modal_sum_for_proportional_damping(random_system) -> None:
    """Q = sum_r u_r u_r^T T / (w_r^2 - w^2 + j w (alpha + beta w_r^2)) for Rayleigh."""
    alpha, beta = 3.0, 2e-4
    system = replace(random_system(), damping_model='rayleigh', rayleigh=(alpha, beta),
                     torque_axis=np.array([0.6, 0.0, 0.8]))
    matrices = system.matrices()
    eigenvalues, shapes = scipy.linalg.eigh(matrices.K, matrices.M)
    w = OMEGA[:, None]
    participation = shapes.T @ matrices.T
    modal = np.einsum('ir,r,fr->fi', shapes, participation,
                      1.0 / (eigenvalues - w * w + 1j * w * (alpha + beta * eigenvalues)))
    batched = matrices.batch()
    direct = frequency_response(batched.M, batched.K, batched.C, batched.T, OMEGA)[0]
    np.testing.assert_allclose(direct, modal, rtol=1e-9, atol=1e-12 * np.abs(modal).max())


def test_frf_equals_the_state_space_modal_sum_for_nonproportional_damping(
        random_system) -> None:
    """The direct solve and the 12-pole expansion agree for a non-proportional C."""
    matrices = random_system(separate_dampers=True).design().matrices()
    direct = frequency_response(matrices.M, matrices.K, matrices.C, matrices.T, OMEGA)
    modal = modal_frequency_response(matrices, OMEGA)
    np.testing.assert_allclose(modal, direct, rtol=1e-8, atol=1e-10 * np.abs(direct).max())
    # And it solves the equation of motion at every frequency.
    dynamic = (matrices.K[0] - OMEGA[:, None, None] ** 2 * matrices.M[0]
               + 1j * OMEGA[:, None, None] * matrices.C[0])
    np.testing.assert_allclose(np.einsum('fij,fj->fi', dynamic, direct[0]),
                               np.broadcast_to(matrices.T[0], (OMEGA.size, 6)), atol=1e-9)


def test_mount_forces_balance_the_body(random_system) -> None:
    """Sum of mount wrenches = K Q + j w C Q = T + w^2 M Q; each is [f; r x f]."""
    system = random_system(mounts=4, separate_dampers=True)
    design = system.design()
    matrices = design.matrices()
    response = frequency_response(matrices.M, matrices.K, matrices.C, matrices.T, OMEGA)
    wrenches = mount_wrench_response(design.mount_stiffness_matrices(),
                                     design.mount_damping_matrices(), response, OMEGA)
    assert wrenches.shape == (1, OMEGA.size, 4, 6)
    total = wrenches.sum(axis=2)[0]
    q = response[0]
    elastic = np.einsum('ij,fj->fi', matrices.K[0], q)
    viscous = 1j * OMEGA[:, None] * np.einsum('ij,fj->fi', matrices.C[0], q)
    scale = np.abs(total).max()
    np.testing.assert_allclose(total, elastic + viscous, atol=1e-12 * scale)
    inertial = OMEGA[:, None] ** 2 * np.einsum('ij,fj->fi', matrices.M[0], q)
    np.testing.assert_allclose(total, matrices.T[0] + inertial, atol=1e-9 * scale)
    for i, mount in enumerate(system.mounts):
        k_g = body_frame_rates(mount.stiffness, mount.orientation_deg)
        c_g = body_frame_rates(mount.damping, mount.damper_orientation_deg)
        spring = (q[:, :3] + np.cross(q[:, 3:], mount.position)) @ k_g.T
        damper = 1j * OMEGA[:, None] * (
            (q[:, :3] + np.cross(q[:, 3:], mount.damper_position)) @ c_g.T)
        expected = np.concatenate([spring + damper, np.cross(mount.position, spring)
                                   + np.cross(mount.damper_position, damper)], axis=1)
        np.testing.assert_allclose(wrenches[0, :, i], expected, atol=1e-12 * scale)


def test_rayleigh_mount_forces_carry_beta_k_only(random_system) -> None:
    """Rayleigh: the mounts transmit (1 + j w beta) K Q; alpha M acts on the body directly."""
    alpha, beta = 5.0, 3e-4
    design = random_system(damping_model='rayleigh', rayleigh=(alpha, beta)).design()
    matrices = design.matrices()
    response = frequency_response(matrices.M, matrices.K, matrices.C, matrices.T, OMEGA)
    total = mount_wrench_response(design.mount_stiffness_matrices(),
                                  design.mount_damping_matrices(), response,
                                  OMEGA).sum(axis=2)[0]
    expected = (1 + 1j * OMEGA[:, None] * beta) * np.einsum('ij,fj->fi', matrices.K[0],
                                                            response[0])
    np.testing.assert_allclose(total, expected, atol=1e-12 * np.abs(expected).max())


def test_mount_forces_in_the_time_domain(random_system, rng) -> None:
    """
    Sampled response: mount wrenches plus inertia balance the held force on every step.

    Over step k: M (v+ - v) + sum_i [C_i (q+ - q) + K_i int q dt] = f_k dt, with int q dt by
    the trapezoid rule (error (w dt)^2 / 12).
    """
    design = random_system(separate_dampers=True).design()
    matrices = design.matrices().single()
    dt, steps = 2e-5, 400
    forces = np.repeat(rng.normal(size=(8, 6)) * [100, 100, 100, 10, 10, 10], steps // 8,
                       axis=0)
    response = sampled_response(matrices, forces, dt)
    springs = design.mount_stiffness_matrices()[0]
    dampers = design.mount_damping_matrices()[0]
    integral = 0.5 * (response.q[1:] + response.q[:-1]) * dt
    mounts = (np.einsum('mij,sj->si', springs, integral)
              + np.einsum('mij,sj->si', dampers, np.diff(response.q, axis=0)))
    inertia = np.diff(response.velocity, axis=0) @ matrices.M.T
    np.testing.assert_allclose(mounts + inertia, forces * dt, rtol=0,
                               atol=2e-5 * np.abs(forces * dt).max())


def test_impulse_response_equals_an_ode_solution(load_config) -> None:
    """ZOH impulse response = solve_ivp from dq/dt(0+) = M^-1 T, at every sample."""
    matrices = load_config('focalized_hydraulic').system.matrices()
    response = impulse_response(matrices, duration=0.2, dt=1e-3, impulse=2.0)
    assert response.t.shape == (201,) and response.t[-1] == pytest.approx(0.2)
    start = np.concatenate([np.zeros(6), 2.0 * np.linalg.solve(matrices.M, matrices.T)])
    reference = ode_solution(matrices, start, np.zeros(6), response.t)
    states = np.concatenate([response.q, response.velocity], axis=1)
    scale = np.abs(reference).max(axis=0)
    assert np.all(np.abs(states - reference) <= 1e-8 * scale)
    assert np.abs(response.q[0]).max() == 0.0


def test_sampled_response_equals_a_piecewise_ode_solution(random_system, rng) -> None:
    """Arbitrary sampled force held over each step: ZOH = solve_ivp interval by interval."""
    matrices = random_system(separate_dampers=True).matrices()
    dt, steps = 2e-3, 30
    forces = rng.normal(size=(steps, 6)) * [100, 100, 100, 10, 10, 10]
    start = np.concatenate([rng.normal(size=6) * 1e-3, rng.normal(size=6) * 1e-2])
    response = sampled_response(matrices, forces, dt, initial_state=start)
    states = [start]
    for k in range(steps):
        states.append(ode_solution(matrices, states[-1], forces[k],
                                   np.array([k * dt, (k + 1) * dt]))[-1])
    reference = np.array(states)
    computed = np.concatenate([response.q, response.velocity], axis=1)
    scale = np.abs(reference).max(axis=0)
    assert np.all(np.abs(computed - reference) <= 1e-8 * scale)
    np.testing.assert_allclose(response.t, dt * np.arange(steps + 1))


def test_zoh_step_equals_independent_exponentials(random_system) -> None:
    """(Phi, Gamma) = cont2discrete's ZOH = (Taylor expm(A dt), A^-1 (Phi - I) B)."""
    matrices = random_system(separate_dampers=True).matrices()
    system, inputs = state_space(matrices.M, matrices.K, matrices.C)
    for dt in (1e-4, 2e-3, 2e-2):
        phi, gamma = zoh_discretise(system, inputs, dt)
        reference_phi, reference_gamma, *_ = scipy.signal.cont2discrete(
            (system, inputs, np.eye(12), np.zeros((12, 6))), dt, method='zoh')
        np.testing.assert_allclose(phi, reference_phi, atol=1e-10 * np.abs(phi).max())
        np.testing.assert_allclose(gamma, reference_gamma, atol=1e-10 * np.abs(gamma).max())
        taylor = taylor_exponential(system * dt)
        np.testing.assert_allclose(phi, taylor, atol=1e-10 * np.abs(phi).max())
        closed = np.linalg.solve(system, (taylor - np.eye(12)) @ inputs)
        np.testing.assert_allclose(gamma, closed, atol=1e-8 * np.abs(gamma).max())


def test_state_space_form(random_system) -> None:
    """A = [[0, I], [-M^-1 K, -M^-1 C]], B = [0; M^-1], batched like one at a time."""
    systems = [random_system(separate_dampers=True) for _ in range(3)]
    stacked = DesignArrays.from_systems(systems).matrices()
    system, inputs = state_space(stacked.M, stacked.K, stacked.C)
    assert system.shape == (3, 12, 12) and inputs.shape == (3, 12, 6)
    for n in range(3):
        m, k, c = stacked.M[n], stacked.K[n], stacked.C[n]
        q, v, f = np.arange(6.0), np.arange(6.0)[::-1], np.ones(6)
        rate = system[n] @ np.concatenate([q, v]) + inputs[n] @ f
        np.testing.assert_allclose(rate[:6], v)
        np.testing.assert_allclose(m @ rate[6:] + c @ v + k @ q, f, atol=1e-9 * np.abs(k).max())


def test_zoh_stepper(random_system) -> None:
    """Transitions are cont2discrete's ZOH of the state space, cached per dt (LRU)."""
    matrices = random_system(separate_dampers=True).matrices()
    stepper = ZohStepper(matrices, cache_size=2)
    system, inputs = state_space(matrices.M, matrices.K, matrices.C)
    reference_phi, reference_gamma, *_ = scipy.signal.cont2discrete(
        (system, inputs, np.eye(12), np.zeros((12, 6))), 1e-3, method='zoh')
    first = stepper.transition(1e-3)
    np.testing.assert_allclose(first[0], reference_phi, atol=1e-10 * np.abs(reference_phi).max())
    np.testing.assert_allclose(first[1], reference_gamma,
                               atol=1e-10 * np.abs(reference_gamma).max())
    assert np.shares_memory(stepper.transition(1e-3)[0], first[0])
    stepper.transition(2e-3)
    stepper.transition(3e-3)             # evicts 1e-3 (cache of two)
    assert not np.shares_memory(stepper.transition(1e-3)[0], first[0])
    np.testing.assert_array_equal(stepper.transition(1e-3)[0], first[0])


def test_energy_balance_of_the_free_response(random_system) -> None:
    """Free damped response: E(0) - E(t) = int_0^t v^T C v; undamped: E constant."""
    system = random_system(separate_dampers=True)
    matrices = system.matrices()
    dt = 1e-4
    response = impulse_response(matrices, duration=0.3, dt=dt)
    total = energy(matrices, response.q, response.velocity)
    dissipation = np.einsum('si,ij,sj->s', response.velocity, matrices.C, response.velocity)
    lost = total[0] - total
    assert lost[-1] > 0.3 * total[0]                 # the test sees real damping
    dissipated = scipy.integrate.cumulative_simpson(dissipation, dx=dt, initial=0.0)
    np.testing.assert_allclose(lost, dissipated, rtol=0, atol=1e-6 * total[0])
    assert np.all(np.diff(total) <= 1e-12 * total[0])

    undamped = replace(system, damping_model='none').matrices()
    free = impulse_response(undamped, duration=0.3, dt=dt)
    constant = energy(undamped, free.q, free.velocity)
    np.testing.assert_allclose(constant, constant[0], rtol=1e-10)
    assert constant[0] == pytest.approx(
        0.5 * matrices.T @ np.linalg.solve(matrices.M, matrices.T), rel=1e-12)


@pytest.mark.parametrize('stem, decoupled', [
    ('focalized_decoupled', True), ('focalized_hydraulic', False)])
def test_impulse_response_stays_on_the_tra_when_decoupled(
        load_config, stem: str, decoupled: bool) -> None:
    """Figs. 4-5: a decoupled design rolls about the TRA only; a coupled one does not."""
    matrices = load_config(stem).system.matrices().batch()
    direction = tra_direction(matrices.M, matrices.T)[0]
    response = impulse_response(matrices.single(), duration=0.3, dt=1e-3)
    mass = matrices.M[0]
    along = response.q @ mass @ direction
    rest = response.q - along[:, None] * direction
    ratio = (np.sqrt(np.einsum('si,ij,sj->s', rest, mass, rest)).max()
             / np.abs(along).max())
    if decoupled:
        assert ratio < 0.01
    else:
        assert ratio > 0.1


def test_batched_frf_equals_one_at_a_time(random_system) -> None:
    """Stacked designs give the single-design FRF and mount wrenches."""
    systems = [random_system(separate_dampers=True) for _ in range(4)]
    design = DesignArrays.from_systems(systems)
    stacked = design.matrices()
    response = frequency_response(stacked.M, stacked.K, stacked.C, stacked.T, OMEGA)
    wrenches = mount_wrench_response(design.mount_stiffness_matrices(),
                                     design.mount_damping_matrices(), response, OMEGA)
    for n, system in enumerate(systems):
        single = system.design()
        matrices = single.matrices()
        alone = frequency_response(matrices.M, matrices.K, matrices.C, matrices.T, OMEGA)
        np.testing.assert_allclose(response[n], alone[0], rtol=1e-12,
                                   atol=1e-15 * np.abs(alone).max())
        alone_wrenches = mount_wrench_response(single.mount_stiffness_matrices(),
                                               single.mount_damping_matrices(), alone, OMEGA)
        np.testing.assert_allclose(wrenches[n], alone_wrenches[0], rtol=1e-11,
                                   atol=1e-14 * np.abs(alone_wrenches).max())


def test_frf_modal_route_for_many_frequencies_equals_the_direct_solve(random_system) -> None:
    """With many frequencies 'auto' takes the modal sum, which agrees with per-point solves."""
    systems = [random_system(separate_dampers=True) for _ in range(3)]
    matrices = DesignArrays.from_systems(systems).matrices()
    omega = 2.0 * np.pi * np.geomspace(0.1, 300.0, 2000)
    fast = frequency_response(matrices.M, matrices.K, matrices.C, matrices.T, omega)
    for n in range(3):
        for f in (0, 777, 1999):
            direct = np.linalg.solve(
                matrices.K[n] - omega[f] ** 2 * matrices.M[n] + 1j * omega[f] * matrices.C[n],
                matrices.T[n])
            np.testing.assert_allclose(fast[n, f], direct, rtol=0, atol=1e-11 * np.abs(
                fast[n]).max())


def test_frf_falls_back_to_the_solve_for_a_defective_system() -> None:
    """A critically damped (defective) mode makes 'auto' use the direct solve, exactly."""
    mass = np.eye(6)[None]
    stiffness = np.diag([1.0, 4.0, 9.0, 16.0, 25.0, 36.0])[None]
    damping = np.diag(2.0 * np.sqrt(np.diag(stiffness[0])))[None]
    torque = np.array([[0.0, 0.0, 0.0, 1.0, 0.0, 0.0]])
    omega = np.linspace(0.1, 10.0, 300)
    auto = frequency_response(mass, stiffness, damping, torque, omega)
    solve = frequency_response(mass, stiffness, damping, torque, omega, method='solve')
    np.testing.assert_array_equal(auto, solve)
    exact = 1.0 / (16.0 - omega ** 2 + 8j * omega)
    np.testing.assert_allclose(auto[0, :, 3], exact, rtol=1e-12)
