"""The time budget of a model change: estimated from the model's size, refused above it."""

import math

from mount_analysis.analysis_budget import ANALYSIS_BUDGET_S, change_cost, check_change_budget
from mount_analysis.analysis_budget import SWITCH_BUDGET_S
from mount_analysis.params import configuration_from_parameters, load_parameters_file
from mount_analysis.parameter_specs import ParameterError
from mount_analysis.state_bounds import check_state_space
import pytest
from rostest_utils import CONFIG_DIR


def _mounts(count, points):
    """Return the focalized engine with ``count`` mounts, a branch each, every other a track."""
    flat = {name: value for name, value in
            load_parameters_file(CONFIG_DIR / 'focalized.yaml').items()
            if not name.startswith('mounts.')}
    flat.update({'mount_names': [f'b{i}' for i in range(count)], 'analysis.points': points})
    for i in range(count):
        angle = 2.0 * math.pi * i / count
        prefix = f'mounts.b{i}.'
        flat.update({
            prefix + 'position': [0.3 * math.cos(angle), 0.2 * math.sin(angle), -0.1],
            prefix + 'stiffness': [20000.0, 10000.0, 10000.0],
            prefix + 'damping': [20.0, 10.0, 10.0],
            prefix + 'maxwell_stiffness': [1000.0], prefix + 'maxwell_damping': [10.0],
            prefix + 'track': [4000.0, 40.0, 1.0] if i % 2 else []})
    return configuration_from_parameters(flat)


def test_the_estimate_counts_the_states_of_the_augmented_state_space():
    """12 rigid-body states, one per Maxwell branch, two per track with fluid mass."""
    config = _mounts(8, 400)
    cost = change_cost(config.system, 400)
    assert (cost.states, cost.mounts, cost.branches) == (12 + 8 + 2 * 4, 8, 12)
    assert change_cost(config.system, 800).analysis_s > cost.analysis_s
    assert change_cost(config.system, 800).switch_s == cost.switch_s


def test_every_model_within_the_state_bound_switches_within_the_switch_budget():
    """The largest model the state bound allows (128 internal states) is within 0.5 s."""
    config = _mounts(64, 400)
    check_state_space(config.system)
    cost = check_change_budget(config.system, 400)
    assert cost.states == 140
    assert cost.switch_s <= SWITCH_BUDGET_S and cost.analysis_s <= ANALYSIS_BUDGET_S


def test_an_analysis_over_the_budget_is_refused_naming_analysis_points_and_the_estimate():
    """64 mounts at 10,000 points: refused; the reason gives the estimate and the sizes."""
    config = _mounts(64, 10000)
    with pytest.raises(ParameterError) as refused:
        check_change_budget(config.system, 10000)
    text = str(refused.value)
    assert 'analysis.points' in text and 'over the budget' in text
    estimate = change_cost(config.system, 10000).analysis_s
    assert f'about {estimate:.3g} s' in text and '140 states' in text


def test_the_shipped_engines_are_within_the_budget_at_their_points():
    """Every shipped configuration passes (the budget refuses no file the node starts with)."""
    for path in sorted(CONFIG_DIR.glob('*.yaml')):
        config = configuration_from_parameters(load_parameters_file(path))
        check_change_budget(config.system, config.settings.points)
