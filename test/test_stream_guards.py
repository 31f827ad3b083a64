"""The stream's guards without ROS: stamp checks, time jumps and sequence gaps."""

from __future__ import annotations

from mount_analysis.params import load_configuration
from mount_analysis.ros.transport import SequenceGaps
from mount_analysis.simulation import Simulation, stamp_drop_reason, StepResult
import numpy as np
import pytest
from rostest_utils import CONFIG_DIR

SECOND = 1_000_000_000
TORQUE = (0.0, 0.0, 0.0, 10.0, 0.0, 0.0)


@pytest.fixture
def simulation():
    config = load_configuration(CONFIG_DIR / 'focalized_hydraulic.yaml')
    return Simulation(config.system.design(), config.node.frame_id, time_jump_reset_ns=SECOND)


@pytest.mark.parametrize('sec, nanosec, reason', [
    (-1, 0, 'negative_stamp'), (-2 ** 31, 999, 'negative_stamp'),
    (0, SECOND, 'invalid_nanosec'), (5, 2 ** 32 - 1, 'invalid_nanosec'),
    (0, SECOND - 1, None), (2 ** 31 - 1, 0, None)])
def test_stamp_fields(sec, nanosec, reason):
    assert stamp_drop_reason(sec, nanosec) == reason


def test_a_negative_stamp_is_dropped_by_the_simulation_too(simulation):
    assert simulation.accept(-5, '', TORQUE) == 'negative_stamp'
    assert simulation.dropped['negative_stamp'] == 1 and simulation.previous_stamp_ns is None


def test_a_jump_back_beyond_the_threshold_restarts_from_rest(simulation):
    for k in range(1, 50):
        simulation.accept(k * 1_000_000, '', TORQUE)
    rogue = 2_000_000_000 * SECOND
    assert isinstance(simulation.accept(rogue, '', TORQUE), StepResult)
    assert simulation.accept(rogue - 500_000_000, '', TORQUE) == 'not_later'
    result = simulation.accept(50_000_000, '', TORQUE)
    assert isinstance(result, StepResult) and simulation.time_jumps == 1
    assert simulation.last_time_jump_ns == rogue - 50_000_000
    # From rest at the new stamp: the state is zero, the new torque is held.
    assert not result.position.any() and not result.velocity.any()
    assert np.array_equal(result.effort, TORQUE)
    assert isinstance(simulation.accept(51_000_000, '', TORQUE), StepResult)


def test_without_a_threshold_every_backward_step_is_dropped(simulation):
    simulation.time_jump_reset_ns = None
    simulation.accept(100 * SECOND, '', TORQUE)
    assert simulation.accept(SECOND, '', TORQUE) == 'not_later'
    assert simulation.time_jumps == 0


def _numbers(gaps: SequenceGaps, numbers, publishers=1):
    return [gaps.observe({'publication_sequence_number': n}, publishers) for n in numbers]


def test_gaps_of_one_publisher_are_exact():
    gaps = SequenceGaps()
    assert _numbers(gaps, [1, 2, 5, 6, 10]) == [0, 0, 2, 0, 3] and gaps.lost == 5


def test_a_late_joiner_or_a_restarted_publisher_counts_nothing():
    gaps = SequenceGaps()
    assert _numbers(gaps, [500, 501, 1, 2, 4], publishers=2) == [0, 0, 0, 0, 1]
    assert gaps.lost == 1


def test_two_interleaved_publishers_are_told_apart():
    gaps = SequenceGaps()
    sequence = [1, 1, 2, 2, 3, 4, 3, 5, 6, 4]  # one publisher sends 1..6, the other 1..4
    assert sum(_numbers(gaps, sequence, publishers=2)) == 0
    assert _numbers(gaps, [9, 5], publishers=2) == [2, 0]


def test_missing_sequence_numbers_count_nothing():
    gaps = SequenceGaps()
    for info in ({}, {'publication_sequence_number': None},
                 {'publication_sequence_number': 0}):
        assert gaps.observe(info) == 0
    assert gaps.lost == 0


@pytest.mark.parametrize('torque', [1e160, 1e200, -1e300, 1e16])
def test_a_force_beyond_the_model_limit_is_dropped_out_of_range(simulation, torque):
    """A finite torque of 1e160 made the state huge (and the markers' rotation NaN)."""
    first = simulation.accept(SECOND, '', TORQUE)
    state = simulation.state
    assert simulation.accept(2 * SECOND, '', (0.0, 0.0, 0.0, torque, 0.0, 0.0)) == \
        'out_of_range'
    assert simulation.dropped['out_of_range'] == 1
    assert np.array_equal(simulation.state, state) and simulation.simulated == 1
    at_limit = (0.0, 0.0, 0.0, simulation.force_limit, 0.0, 0.0)
    result = simulation.accept(3 * SECOND, '', at_limit)
    assert isinstance(first, StepResult) and isinstance(result, StepResult)
    later = simulation.accept(4 * SECOND, '', TORQUE)
    assert np.isfinite(later.position).all() and np.isfinite(later.mount_wrenches).all()


def test_a_step_whose_result_is_not_finite_restarts_from_rest(simulation):
    """Should a step overflow after all, it is dropped and the state stays finite."""
    simulation.accept(SECOND, '', TORQUE)
    simulation.restore(np.full(simulation.state.size, 1e308), TORQUE, SECOND)
    assert simulation.accept(SECOND + 1_000_000, '', TORQUE) == 'out_of_range'
    assert np.array_equal(simulation.state, np.zeros(simulation.state.size))
    assert simulation.previous_stamp_ns is None


def test_the_force_limit_derives_from_the_model_and_bounds_the_static_response():
    """out_of_range: 1000 x the largest stiffness eigenvalue, capped at 1e12."""
    from mount_analysis.simulation import force_limit

    config = load_configuration(CONFIG_DIR / 'focalized.yaml')
    stiffness = config.system.matrices().K
    limit = force_limit(stiffness)
    assert limit == pytest.approx(1e3 * np.max(np.linalg.eigvalsh(stiffness)))
    assert 1e160 > limit > 1e4  # the engine's torques pass, the hostile ones not
    assert force_limit(np.zeros((6, 6))) == 1e12
    assert force_limit(1e20 * np.eye(6)) == 1e12
