"""Exactness of the modal ZOH step against the augmented-matrix expm, for any step length."""

from pathlib import Path
from types import SimpleNamespace

from mount_analysis.params import load_configuration
from mount_analysis.response import state_space
from mount_analysis.simulation import Simulation
from mount_analysis.zoh import MODAL_MAX_CONDITION, ModalZoh, modal_zoh, TransitionCache
import numpy as np
import pytest
from scipy.linalg import expm

CONFIG = Path(__file__).resolve().parents[1] / 'config'
RTOL = 1e-12


def augmented_step(system, inputs, dt):
    """Return (Phi, Gamma) from expm([[A, B], [0, 0]] dt), written out independently."""
    n, m = inputs.shape
    augmented = np.zeros((n + m, n + m))
    augmented[:n, :n] = system
    augmented[:n, n:] = inputs
    exponential = expm(augmented * dt)
    return exponential[:n, :n], exponential[:n, n:]


def relative(actual, expected):
    """Return the norm-wise relative difference."""
    return np.linalg.norm(actual - expected) / np.linalg.norm(expected)


def random_system(rng, size=6):
    """Return (M, K, C): SPD mass and stiffness, PSD damping, scales spanning decades."""
    x = rng.normal(size=(size, size))
    mass = x @ x.T + size * np.eye(size)
    x = rng.normal(size=(size, size))
    stiffness = (x @ x.T + 0.1 * np.eye(size)) * 10 ** rng.uniform(2, 6)
    x = rng.normal(size=(size, size))
    damping = (x @ x.T) * 10 ** rng.uniform(-1, 3)
    return mass, stiffness, damping


def random_steps(rng, count):
    """Return step lengths log-uniform from 1 ns to 10 s, whole nanoseconds."""
    return np.round(10 ** rng.uniform(-9, 1, count) * 1e9).astype(np.int64)


def config_systems():
    """Return (A, B) of every shipped engine."""
    systems = []
    for path in sorted(CONFIG.glob('*.yaml')):
        m = load_configuration(path).system.design().matrices().single()
        systems.append(state_space(m.M, m.K, m.C))
    return systems


def test_modal_transition_equals_expm_for_random_systems_and_steps():
    rng = np.random.default_rng(11)
    systems = config_systems() + [state_space(*random_system(rng)) for _ in range(20)]
    for system, inputs in systems:
        modal = modal_zoh(system, inputs)
        assert modal is not None and modal.condition < MODAL_MAX_CONDITION
        for dt_ns in random_steps(rng, 20):
            dt = dt_ns / 1e9
            if dt > modal.max_step:
                continue
            phi, gamma = modal.transition(dt)
            expected_phi, expected_gamma = augmented_step(system, inputs, dt)
            assert relative(phi, expected_phi) < RTOL, dt
            assert relative(gamma, expected_gamma) < RTOL, dt


def simulation_of(mass, stiffness, damping):
    """Return a Simulation of plain matrices: a stand-in design with one mount holding K, C."""
    matrices = SimpleNamespace(M=mass, K=stiffness, C=damping)
    design = SimpleNamespace(
        size=1, mount_names=('all',), branch_counts=(), track_mounts=(),
        orientation_deg=np.zeros((1, 1, 3)), position=np.zeros((1, 1, 3)),
        matrices=lambda: SimpleNamespace(single=lambda: matrices),
        mount_stiffness_matrices=lambda: stiffness[None, None],
        mount_damping_matrices=lambda: damping[None, None])
    return Simulation(design, 'powertrain')


def check_steps(simulation, system, inputs, mounts, rng, count=40):
    """Every accepted step, from a random state and force, equals the augmented expm."""
    mount_stiffness, mount_damping = mounts
    stamp = 1_700_000_000_000_000_000
    for dt_ns in random_steps(rng, count):
        state = rng.normal(size=12) * np.repeat([1e-3, 1e-1], 6)
        force = rng.normal(size=6) * 100.0
        simulation.restore(state, force, stamp)
        result = simulation.accept(stamp + int(dt_ns), '', rng.normal(size=6))
        phi, gamma = augmented_step(system, inputs, dt_ns / 1e9)
        expected = phi @ state + gamma @ force
        actual = np.concatenate([result.position, result.velocity])
        assert relative(actual, expected) < RTOL, dt_ns
        wrenches = mount_stiffness @ expected[:6] + mount_damping @ expected[6:]
        np.testing.assert_allclose(result.mount_wrenches, wrenches, rtol=1e-9,
                                   atol=1e-9 * np.abs(wrenches).max())
        stamp += int(dt_ns)


def test_simulation_steps_equal_expm_from_1ns_to_10s():
    rng = np.random.default_rng(5)
    for _ in range(6):
        mass, stiffness, damping = random_system(rng)
        simulation = simulation_of(mass, stiffness, damping)
        assert simulation.stepping == 'modal'
        check_steps(simulation, *state_space(mass, stiffness, damping),
                    (stiffness[None], damping[None]), rng)


def test_shipped_engines_step_modally_and_exactly():
    rng = np.random.default_rng(8)
    for path in sorted(CONFIG.glob('*.yaml')):
        config = load_configuration(path)
        simulation = Simulation(config.system.design(), config.node.frame_id)
        assert simulation.stepping == 'modal', path
        design = config.system.design()
        if design.has_internal_states:  # augmented by mount branches: test_mount_dynamics.py
            continue
        m = design.matrices().single()
        mounts = (design.mount_stiffness_matrices()[0], design.mount_damping_matrices()[0])
        check_steps(simulation, *state_space(m.M, m.K, m.C), mounts, rng, count=20)


def critically_damped():
    """Return (M, K, C) with the z dof critically damped: a repeated pole, a Jordan block."""
    mass = np.diag([50.0, 50.0, 50.0, 1.6, 2.4, 2.5])
    stiffness = np.diag([2e5, 3e5, 4e5, 1e4, 2e4, 3e4])
    damping = np.diag([100.0, 100.0, 2 * np.sqrt(4e5 * 50.0), 5.0, 5.0, 5.0])
    return mass, stiffness, damping


def rigid_undamped():
    """Return (M, K, C) free along x with no damping there: a double zero pole, defective."""
    mass, stiffness, damping = critically_damped()
    stiffness[0, 0] = 0.0
    damping[0, 0] = 0.0
    damping[2, 2] = 300.0
    return mass, stiffness, damping


def rigid_damped():
    """Return (M, K, C) free along x but damped there: a simple zero pole, diagonalisable."""
    mass, stiffness, damping = rigid_undamped()
    damping[0, 0] = 80.0
    return mass, stiffness, damping


@pytest.mark.parametrize('case', [critically_damped, rigid_undamped])
def test_defective_models_fall_back_to_expm(case):
    mass, stiffness, damping = case()
    system, inputs = state_space(mass, stiffness, damping)
    assert ModalZoh(system, inputs).condition > MODAL_MAX_CONDITION
    assert modal_zoh(system, inputs) is None
    simulation = simulation_of(mass, stiffness, damping)
    assert simulation.stepping == 'expm' and simulation.modal_form is None
    check_steps(simulation, system, inputs, (stiffness[None], damping[None]),
                np.random.default_rng(3))


def test_rigid_damped_mode_steps_modally_with_the_zero_pole_limit():
    mass, stiffness, damping = rigid_damped()
    system, inputs = state_space(mass, stiffness, damping)
    simulation = simulation_of(mass, stiffness, damping)
    assert simulation.stepping == 'modal'
    poles = simulation.modal_form.poles
    assert np.min(np.abs(poles)) < 1e-9 * np.max(np.abs(poles))
    check_steps(simulation, system, inputs, (stiffness[None], damping[None]),
                np.random.default_rng(4))


def test_exact_zero_pole_uses_the_limit_h():
    system = np.array([[0.0, 0.0], [0.0, -2.0]])
    inputs = np.array([[1.0], [1.0]])
    modal = ModalZoh(system, inputs)
    assert np.any(modal.poles == 0.0)
    for dt in (1e-9, 1e-3, 0.5):
        phi, gamma = modal.transition(dt)
        expected_phi, expected_gamma = augmented_step(system, inputs, dt)
        assert relative(phi, expected_phi) < RTOL
        assert relative(gamma, expected_gamma) < RTOL


def test_transition_cache_is_least_recently_used():
    system, inputs = state_space(*critically_damped())
    cache = TransitionCache(system, inputs, cache_size=2)
    first = cache.matrix(1, 1e-3)
    cache.matrix(2, 2e-3)
    assert cache.matrix(1, 1e-3) is first
    cache.matrix(3, 3e-3)          # evicts 2, the least recently used
    assert len(cache) == 2 and cache.matrix(1, 1e-3) is first
    phi, gamma = augmented_step(system, inputs, 1e-3)
    np.testing.assert_array_equal(first, np.concatenate([phi, gamma], axis=1))


def test_expm_stepping_can_be_chosen_and_agrees_with_modal():
    config = load_configuration(CONFIG / 'focalized_hydraulic.yaml')
    design = config.system.design()
    modal = Simulation(design, 'powertrain')
    exact = Simulation(design, 'powertrain', stepping='expm')
    assert (modal.stepping, exact.stepping) == ('modal', 'expm')
    rng = np.random.default_rng(9)
    stamp, positions = 10**18, []
    for _ in range(200):
        stamp += int(rng.integers(1_000_000, 1_050_000))
        force = rng.normal(size=6) * 50.0
        positions.append([modal.accept(stamp, '', force).position,
                          exact.accept(stamp, '', force).position])
    positions = np.array(positions)
    assert relative(positions[:, 0], positions[:, 1]) < 1e-10
    with pytest.raises(ValueError):
        Simulation(design, 'powertrain', stepping='fast')


def test_a_free_decay_never_leaves_subnormal_modal_components():
    """Fast modes left to decay alone are flushed to zero before they become subnormal."""
    config = load_configuration(CONFIG / 'focalized_hydraulic.yaml')
    simulation = Simulation(config.system.design(), 'powertrain')
    stamp = 10**18
    simulation.accept(stamp, '', [0.0, 0.0, 0.0, 10.0, 0.0, 0.0])
    for _ in range(40000):
        stamp += 500_000
        result = simulation.accept(stamp, '', [0.0] * 6)
        magnitude = np.abs(simulation._modal_state)
        assert not np.any((magnitude > 0.0) & (magnitude < 1e-300))
    assert np.all(np.isfinite(result.position)) and np.abs(result.position).max() < 1e-10
