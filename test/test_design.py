"""
Design variables: names, bounds, ties, bad input, and their batched application.

The batched application is checked against parameter sets edited by hand and validated by
``configuration_from_parameters`` (the path every other part of the package uses).
"""

from pathlib import Path
import re

from mount_analysis.design.variables import DesignError, DesignProblem, parse_variable
from mount_analysis.params import configuration_from_parameters, load_parameters_file
import numpy as np
import pytest

CONFIG_DIR = Path(__file__).resolve().parents[1] / 'config'


@pytest.fixture
def flat() -> dict:
    """Return the hydraulic focalized engine's flat parameters."""
    return load_parameters_file(CONFIG_DIR / 'focalized_hydraulic.yaml')


@pytest.fixture
def config(flat: dict):
    """Return the hydraulic focalized engine's configuration."""
    return configuration_from_parameters(flat)


def matrices_of(params: dict):
    """Return M, K, C of a flat parameter set, through the validation."""
    return configuration_from_parameters(params).system.matrices()


def assert_same_matrices(first, second) -> None:
    """Check two SystemMatrices agree to round-off."""
    for name in ('M', 'K', 'C'):
        a, b = getattr(first, name), getattr(second, name)
        assert np.allclose(a, b, rtol=1e-13, atol=1e-9 * np.abs(a).max()), name


def test_bounds_forms(config) -> None:
    """Absolute, relative, +-width and default bounds."""
    problem = DesignProblem(config, [
        'mounts.m1.position[2]=-0.12:-0.05',
        'body.inertia[0]=-5%:+5%',
        'body.mass~10%',
        'mounts.m2.orientation_deg[0]~2',
        'mounts.m3.stiffness_ratio',
        'mounts.m4.damper_position[1]',
    ])
    bounds = np.column_stack([problem.lower, problem.upper])
    expected = [[-0.12, -0.05], [1.65 * 0.95, 1.65 * 1.05], [50.5 * 0.9, 50.5 * 1.1],
                [-32.0, -28.0], [1.25, 5.0], [0.148, 0.248]]
    assert np.allclose(bounds, expected)
    assert list(problem.old) == pytest.approx([-0.094, 1.65, 50.5, -30.0, 2.5, 0.198])
    assert [f.variable.unit for f in problem.free] == ['m', 'kg m^2', 'kg', 'deg', '1', 'm']


def test_relative_bounds_of_a_negative_value(config) -> None:
    """-5%:+5% of a negative value still gives LOW < HIGH."""
    problem = DesignProblem(config, ['mounts.m1.position[1]~5%'])
    assert problem.lower[0] == pytest.approx(-0.198 * 1.05)
    assert problem.upper[0] == pytest.approx(-0.198 * 0.95)


@pytest.mark.parametrize('spec, words', [
    ('mounts.m9.position[2]=-0.1:0', "no mount named 'm9'"),
    ('mounts.m1.position[3]=-0.1:0', 'out of range'),
    ('mounts.m1.position=-0.1:0', 'not a design variable'),
    ('body.colour=1:2', 'not a design variable'),
    ('mounts.m1.position[2]=-0.05:-0.1', 'LOW'),
    ('mounts.m1.position[2]=-0.1:-0.1', 'empty'),
    ('mounts.m1.position[2]=a:b', 'not a number'),
    ('body.inertia[3]~5%', 'non-zero current value'),
    ('mounts.m1.stiffness_ratio=-1:3', 'positive'),
    ('mounts.m1.position[2]=mounts.m1.position[2]', 'itself'),
    ('mounts.m1.position[2]=-mounts.m7.position[2]', "no mount named 'm7'"),
    ('mounts.m1.position[2]=mounts.m1.orientation_deg[0]', 'ties m to deg'),
    ('', 'empty'),
])
def test_bad_specs(config, spec: str, words: str) -> None:
    """Every unusable specification is a ValueError naming the problem."""
    with pytest.raises(DesignError, match=re.escape(words)) as info:
        DesignProblem(config, [spec])
    assert isinstance(info.value, ValueError)


def test_bad_combinations(config) -> None:
    """A variable both varied and tied, tie cycles, a ratio with its own b rate."""
    with pytest.raises(DesignError, match='given twice'):
        DesignProblem(config, ['mounts.m1.position[2]=-0.1:0',
                               'mounts.m1.position[2]=mounts.m2.position[2]'])
    with pytest.raises(DesignError, match='cycle'):
        DesignProblem(config, ['mounts.m1.position[2]=mounts.m2.position[2]',
                               'mounts.m2.position[2]=-mounts.m1.position[2]'])
    with pytest.raises(DesignError, match='ratio'):
        DesignProblem(config, ['mounts.m1.stiffness_ratio', 'mounts.m1.stiffness[1]~5%'])


def test_parse_variable_kinds(config) -> None:
    """Names map to kinds, mounts and element indices."""
    variable = parse_variable('mounts.m3.damper_orientation_deg[1]', config)
    assert (variable.kind, variable.mount, variable.index, variable.unit) == (
        'damper_orientation_deg', 2, 1, 'deg')
    assert parse_variable('damping.rayleigh[1]', config).unit == 's'


def test_ties_follow_exactly(config) -> None:
    """Tied values are equal or negated to the bit, through the flat parameters too."""
    problem = DesignProblem(config, [
        'mounts.m1.damper_position[1]=-0.3:0',
        'mounts.m2.damper_position[1]=-mounts.m1.damper_position[1]',
        'mounts.m3.position[2]=mounts.m4.position[2]',     # tie to a variable not varied
        'mounts.m4.position[2]~0.01',
    ])
    x = np.array([-0.123456789012345, -0.0987654321])
    params = problem.parameters(x)
    assert params['mounts.m2.damper_position'][1] == -params['mounts.m1.damper_position'][1]
    assert params['mounts.m1.damper_position'][1] == x[0]
    assert params['mounts.m3.position'][2] == params['mounts.m4.position'][2] == x[1]
    chained = DesignProblem(config, [
        'mounts.m1.position[2]~0.02',
        'mounts.m2.position[2]=-mounts.m3.position[2]',
        'mounts.m3.position[2]=-mounts.m1.position[2]',
    ])
    values = chained.all_values(np.array([[-0.0812345]]))[0]
    assert values[1] == values[0] and values[2] == -values[0]


def test_tie_to_a_fixed_variable_uses_its_value(config) -> None:
    """A tie to a variable that is not varied copies its current value."""
    problem = DesignProblem(config, ['mounts.m1.position[1]~0.01',
                                     'mounts.m2.position[0]=-mounts.m3.position[0]'])
    params = problem.parameters(problem.old)
    assert params['mounts.m2.position'][0] == 0.318


def test_application_matches_hand_edited_parameters(flat: dict, config) -> None:
    """Positions, angles, dampers, ratios, scales, inertia, mass: batch vs hand-edited files."""
    specs = ['mounts.m1.position[2]~0.02', 'mounts.m2.orientation_deg[0]~3',
             'mounts.m1.damper_position[1]~0.1', 'mounts.m3.stiffness_ratio',
             'mounts.m4.damping_ratio', 'mounts.m2.stiffness_scale', 'mounts.m3.damping_scale',
             'body.inertia[4]=-0.1:0.1', 'body.mass~5%']
    problem = DesignProblem(config, specs)
    x = np.array([-0.1, -27.0, -0.12, 3.0, 4.0, 1.1, 0.7, 0.05, 52.0])
    edited = {key: (list(value) if isinstance(value, list) else value)
              for key, value in flat.items()}
    edited['mounts.m1.position'][2] = -0.1
    # The m1 damper becomes separate at the spring's old position; its own y changes.
    edited['mounts.m1.damper_position'] = [0.318, -0.12, -0.094]
    edited['mounts.m2.orientation_deg'][0] = -27.0
    edited['mounts.m3.stiffness'] = [840000.0, 840000.0 / 3.0, 840000.0 / 3.0]
    edited['mounts.m4.damping'] = [300.0, 75.0, 75.0]
    edited['mounts.m2.stiffness'] = [1.1 * v for v in edited['mounts.m2.stiffness']]
    edited['mounts.m3.damping'] = [0.7 * v for v in edited['mounts.m3.damping']]
    edited['body.inertia'][4] = 0.05
    edited['body.mass'] = 52.0
    batch = problem.designs(np.stack([problem.old, x])).matrices()
    assert_same_matrices(batch.single(0), config.system.matrices())
    assert_same_matrices(batch.single(1), matrices_of(edited))
    assert_same_matrices(batch.single(1), matrices_of(problem.parameters(x)))


def test_spring_position_moves_a_following_damper(flat: dict, config) -> None:
    """A mount without damper_position keeps its damper at the (moved) spring."""
    problem = DesignProblem(config, ['mounts.m3.position[1]~0.05'])
    design = problem.designs(np.array([[-0.22]]))
    assert design.damper_position[0, 2, 1] == -0.22
    assert problem.parameter_changes(np.array([-0.22])) == {
        'mounts.m3.position': [-0.318, -0.22, -0.094]}
