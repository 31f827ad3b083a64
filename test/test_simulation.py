"""Tests of the event-driven ZOH simulation against an independent matrix exponential."""

import json
from pathlib import Path
from types import SimpleNamespace

from mount_analysis.params import load_configuration
from mount_analysis.simulation import DROP_REASONS, DropReason, header_stamp_ns, Simulation
import numpy as np
import pytest
from reference_model import with_mount
from scipy.integrate import solve_ivp
from scipy.linalg import expm

CONFIG = Path(__file__).resolve().parents[1] / 'config'


@pytest.fixture(scope='module')
def config():
    """Return the focalized engine (non-proportional variant when present)."""
    path = CONFIG / 'focalized_hydraulic.yaml'
    return load_configuration(path if path.is_file() else CONFIG / 'focalized.yaml')


def independent_states(M, K, C, stamps_ns, forces):
    """Simulate x' = A x + B f with f piecewise constant, from rest at stamps_ns[0]."""
    n = 6
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -np.linalg.solve(M, K)
    A[n:, n:] = -np.linalg.solve(M, C)
    B = np.vstack([np.zeros((n, n)), np.linalg.inv(M)])
    augmented = np.zeros((18, 18))
    augmented[:12, :12] = A
    augmented[:12, 12:] = B
    states = [np.zeros(12)]
    for k in range(1, len(stamps_ns)):
        dt = (stamps_ns[k] - stamps_ns[k - 1]) * 1e-9
        step = expm(augmented * dt)
        states.append(step[:12, :12] @ states[-1] + step[:12, 12:] @ forces[k - 1])
    return np.array(states)


def random_inputs(count, seed=1):
    """Return increasing stamps with irregular steps and random wrenches."""
    rng = np.random.default_rng(seed)
    steps = rng.choice([1_000_000, 1_000_000, 500_000, 2_500_000, 1_234_567], size=count - 1)
    stamps = 1_700_000_000_000_000_000 + np.concatenate([[0], np.cumsum(steps)])
    forces = rng.normal(scale=[50.0, 50.0, 50.0, 20.0, 20.0, 20.0], size=(count, 6))
    return [int(s) for s in stamps], forces


def test_matches_independent_expm(config):
    design = config.system.design()
    matrices = design.matrices().single()
    stamps, forces = random_inputs(300)
    simulation = Simulation(design, config.node.frame_id)
    results = [simulation.accept(s, 'powertrain', f) for s, f in zip(stamps, forces)]
    expected = independent_states(matrices.M, matrices.K, matrices.C, stamps, forces)
    position = np.array([r.position for r in results])
    velocity = np.array([r.velocity for r in results])
    scale = np.abs(expected).max(axis=0)
    assert np.all(np.abs(position - expected[:, :6]) <= 1e-9 * scale[:6])
    assert np.all(np.abs(velocity - expected[:, 6:]) <= 1e-9 * scale[6:])
    np.testing.assert_array_equal(np.array([r.effort for r in results]), forces)
    assert [r.stamp_ns for r in results] == stamps
    assert simulation.simulated == 300 and simulation.dropped_total == 0


def test_matches_ode_integration(config):
    """A harmonic torque held per sample agrees with a tight ODE solution."""
    design = config.system.design()
    m = design.matrices().single()
    dt_ns = 1_000_000
    stamps = [dt_ns * (k + 1) for k in range(101)]
    forces = np.outer(np.sin(2 * np.pi * 30.0 * np.arange(101) * 1e-3), m.T) * 100.0
    simulation = Simulation(design, 'powertrain')
    last = [simulation.accept(s, '', f) for s, f in zip(stamps, forces)][-1]

    def rhs(t, x):
        k = min(int(t / 1e-3), 99)
        acc = np.linalg.solve(m.M, forces[k] - m.K @ x[:6] - m.C @ x[6:])
        return np.concatenate([x[6:], acc])

    solution = solve_ivp(rhs, (0.0, 0.1), np.zeros(12), method='DOP853', rtol=1e-12,
                         atol=1e-15, max_step=1e-4, t_eval=[0.1])
    expected = solution.y[:, -1]
    np.testing.assert_allclose(last.position, expected[:6], rtol=0,
                               atol=1e-7 * np.abs(expected[:6]).max())


def test_mount_wrenches_sum_to_body_reaction(config):
    design = config.system.design()
    m = design.matrices().single()
    stamps, forces = random_inputs(50, seed=3)
    simulation = Simulation(design, 'powertrain')
    for stamp, force in zip(stamps, forces):
        result = simulation.accept(stamp, 'powertrain', force)
    total = result.mount_wrenches.sum(axis=0)
    reaction = m.K @ result.position + m.C @ result.velocity
    np.testing.assert_allclose(total, reaction, rtol=1e-12, atol=1e-12 * np.abs(reaction).max())
    assert result.mount_wrenches.shape == (len(design.mount_names), 6)


def test_first_message_starts_from_rest(config):
    simulation = Simulation(config.system.design(), 'powertrain')
    first = simulation.accept(5, '', [0.0, 0.0, 0.0, 100.0, 0.0, 0.0])
    assert np.all(first.position == 0.0) and np.all(first.velocity == 0.0)
    assert first.effort[3] == 100.0 and first.stamp_ns == 5
    second = simulation.accept(1_000_005, '', [0.0] * 6)
    assert second.velocity[3] > 0.0


@pytest.mark.parametrize('stamp, frame, wrench, reason', [
    (2_000_000, 'powertrain', [0.0, float('nan'), 0, 0, 0, 0], 'non_finite'),
    (2_000_000, 'powertrain', [0.0, 0, 0, float('inf'), 0, 0], 'non_finite'),
    (1_000_000, 'powertrain', [0.0] * 6, 'not_later'),
    (500_000, 'powertrain', [0.0] * 6, 'not_later'),
    (2_000_000, 'chassis', [0.0] * 6, 'wrong_frame'),
    (0, 'powertrain', [0.0] * 6, 'zero_stamp'),
])
def test_drops_leave_state_untouched(config, stamp, frame, wrench, reason):
    simulation = Simulation(config.system.design(), 'powertrain')
    simulation.accept(1, '', [0.0, 0.0, 0.0, 10.0, 0.0, 0.0])
    simulation.accept(1_000_000, '', [0.0, 0.0, 0.0, 10.0, 0.0, 0.0])
    before = simulation.state, simulation.held_force, simulation.previous_stamp_ns
    assert simulation.accept(stamp, frame, wrench) == reason
    after = simulation.state, simulation.held_force, simulation.previous_stamp_ns
    np.testing.assert_array_equal(before[0], after[0])
    np.testing.assert_array_equal(before[1], after[1])
    assert before[2] == after[2]
    assert simulation.dropped[reason] == 1 and simulation.dropped_total == 1
    assert simulation.simulated == 2
    assert set(simulation.dropped) == set(DROP_REASONS)


def test_reset_returns_to_rest_and_forgets_stamp(config):
    simulation = Simulation(config.system.design(), 'powertrain')
    simulation.accept(10_000_000, '', [0.0, 0.0, 0.0, 10.0, 0.0, 0.0])
    simulation.accept(20_000_000, '', [0.0] * 6)
    assert np.any(simulation.state != 0.0)
    simulation.reset()
    assert np.all(simulation.state == 0.0) and simulation.previous_stamp_ns is None
    earlier = simulation.accept(1_000, '', [0.0] * 6)
    assert np.all(earlier.position == 0.0)


def test_rebuild_keeps_state_and_uses_new_model(config):
    design = config.system.design()
    stiffer = with_mount(config.system, 0, stiffness=config.system.mounts[0].stiffness * 2.0)
    stamps, forces = random_inputs(40, seed=5)
    simulation = Simulation(design, 'powertrain')
    for stamp, force in zip(stamps[:20], forces[:20]):
        simulation.accept(stamp, '', force)
    state = simulation.state
    simulation.rebuild(stiffer.design(), 'powertrain')
    np.testing.assert_array_equal(simulation.state, state)
    result = simulation.accept(stamps[20], '', forces[20])
    m = stiffer.matrices()
    augmented = np.zeros((18, 18))
    augmented[:12, :12] = np.block([[np.zeros((6, 6)), np.eye(6)],
                                    [-np.linalg.solve(m.M, m.K), -np.linalg.solve(m.M, m.C)]])
    augmented[6:12, 12:] = np.linalg.inv(m.M)
    step = expm(augmented * (stamps[20] - stamps[19]) * 1e-9)
    expected = step[:12, :12] @ state + step[:12, 12:] @ forces[19]
    np.testing.assert_allclose(result.position, expected[:6], rtol=1e-9,
                               atol=1e-12 * np.abs(expected[:6]).max())


def test_transition_cache_is_bounded(config):
    simulation = Simulation(config.system.design(), 'powertrain', cache_size=3)
    for dt in (1, 2, 3, 4, 5):
        simulation.transition(dt * 1000)
    assert len(simulation._transitions) == 3


def test_rejects_batches(config):
    with pytest.raises(ValueError):
        Simulation(config.system.design().repeat(2), 'powertrain')


def test_a_drop_reason_is_typed_and_still_its_documented_name(config):
    """accept() returns a DropReason member; documents and diagnostics see the plain name."""
    simulation = Simulation(config.system.design(), 'powertrain')
    reason = simulation.accept(0, '', [0.0] * 6)
    assert isinstance(reason, DropReason) and reason is DropReason.ZERO_STAMP
    assert reason == 'zero_stamp' and f'{reason}' == 'zero_stamp' and str(reason) == 'zero_stamp'
    assert json.loads(json.dumps({'dropped': dict(simulation.dropped)}))['dropped'] == {
        'wrong_frame': 0, 'non_finite': 0, 'zero_stamp': 1, 'not_later': 0,
        'negative_stamp': 0, 'invalid_nanosec': 0, 'failed': 0, 'out_of_range': 0}
    assert [r.value for r in DROP_REASONS] == ['wrong_frame', 'non_finite', 'zero_stamp',
                                               'not_later', 'negative_stamp',
                                               'invalid_nanosec', 'failed', 'out_of_range']


def test_header_stamp_ns_counts_whole_nanoseconds():
    """The stamp's sec and nanosec make one exact integer (float is exact only to 2^53 ns)."""
    stamp = SimpleNamespace(sec=1_800_000_000, nanosec=999_999_999)
    message = SimpleNamespace(header=SimpleNamespace(stamp=stamp))
    assert header_stamp_ns(message) == 1_800_000_000_999_999_999
    assert isinstance(header_stamp_ns(message), int)
