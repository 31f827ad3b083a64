"""
The parameter table's rules: bounds that refuse the unphysical, safe files, strict JSON.

Every rule of one parameter is stated once in the table (``params.GLOBAL_PARAMETERS``,
``params.MOUNT_FIELDS``); these tests check that the validation, the command line's number
types and the design variables all follow it, that finite but absurd values are refused with
the parameter named, and that no file can crash, hang or exhaust the reader.
"""

from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path
import time
from typing import Any

from mount_analysis.cli import main as cli
from mount_analysis.cli.common import band_frequency, parameter_type, point_count
from mount_analysis.design.variables import DesignError, DesignProblem
from mount_analysis.documents import json_text
from mount_analysis.model import Body, Mount, MountingSystem
from mount_analysis.parameter_files import load_yaml, MAX_DEPTH, MAX_FILE_BYTES
from mount_analysis.params import check_model, configuration_from_parameters
from mount_analysis.params import GLOBAL_PARAMETERS, load_configuration, load_parameters_file
from mount_analysis.params import MAX_MOUNTS, MOUNT_FIELDS, mount_specs, ParameterError
from mount_analysis.params import parameters_from_configuration, parameters_from_yaml
import numpy as np
import pytest

CONFIG_DIR = Path(__file__).resolve().parents[1] / 'config'
FOCALIZED = CONFIG_DIR / 'focalized.yaml'


def flat() -> dict[str, Any]:
    """Return the focalized engine's flat parameters."""
    return load_parameters_file(FOCALIZED)


def refused(changes: dict[str, Any]) -> ParameterError:
    """Return the error of the focalized engine with ``changes``."""
    with pytest.raises(ParameterError) as caught:
        configuration_from_parameters({**flat(), **changes})
    assert '\n' not in str(caught.value)
    return caught.value


@pytest.mark.parametrize('name, value', [
    ('body.mass', 5e-324),
    ('body.mass', 1e7),
    ('mounts.m1.damping', [1e308, 0.0, 0.0]),
    ('mounts.m1.stiffness', [1e11, 1e5, 1e5]),
    ('mounts.m1.position', [1e308, 0.0, 0.0]),
    ('mounts.m1.damper_position', [0.0, -150.0, 0.0]),
    ('mounts.m1.orientation_deg', [0.0, 1e9, 0.0]),
    ('body.inertia', [1e300, 1e300, 1e300, 0.0, 0.0, 0.0]),
    ('damping.rayleigh', [0.0, 1e3]),
    ('analysis.band_hz', [1e-9, 50.0]),
    ('tra.tolerance', 1e-300),
    ('analysis.points', 10 ** 5000),
], ids=lambda item: item if isinstance(item, str) else '')
def test_finite_but_unphysical_values_are_refused_naming_the_parameter(name, value):
    """Absurd finite values break a bound of the table; the error names the parameter."""
    error = refused({name: value})
    assert error.parameter == name, str(error)


def test_every_bound_of_the_table_is_enforced_at_its_edges():
    """Each bounded number is accepted at its bounds and refused just outside them."""
    specs = [spec for spec in GLOBAL_PARAMETERS + MOUNT_FIELDS if spec.bounds is not None]
    assert {spec.name for spec in specs} >= {'body.mass', 'body.inertia', 'tra.tolerance',
                                             'damping.rayleigh', 'analysis.band_hz',
                                             'analysis.points', 'position', 'stiffness',
                                             'damping', 'orientation_deg'}
    for spec in specs:
        count = spec.length or 1
        for index in range(count):
            low, high = spec.element_bounds(index)
            for edge, outside in ((low, low - max(abs(low), 1.0)),
                                  (high, high + max(abs(high), 1.0))):
                if spec.kind == 'integer':
                    edge, outside = int(edge), int(outside)

                def value(number: float) -> Any:
                    if spec.kind.endswith('array'):
                        return [number if i == index else spec.element_bounds(i)[0]
                                for i in range(count)]
                    return number

                spec.check(value(edge))
                with pytest.raises(ParameterError) as caught:
                    spec.check(value(outside))
                assert caught.value.parameter == spec.name


def test_a_torque_axis_of_huge_components_is_normalised_without_overflow():
    """[1e308, 1e308, 0] is a direction: its norm overflows naively, not here."""
    config = configuration_from_parameters({**flat(),
                                            'excitation.torque_axis': [1e308, 1e308, 0.0]})
    np.testing.assert_allclose(config.system.torque_axis, [0.5 ** 0.5, 0.5 ** 0.5, 0.0])
    tiny = configuration_from_parameters({**flat(),
                                          'excitation.torque_axis': [0.0, 5e-324, 0.0]})
    np.testing.assert_array_equal(tiny.system.torque_axis, [0.0, 1.0, 0.0])


def test_mount_count_and_name_rules_make_valid_topic_names():
    """More than MAX_MOUNTS mounts and names of 300 characters are refused, quickly."""
    names = [f'm{i}' for i in range(10000)]
    started = time.perf_counter()
    assert refused({'mount_names': names}).parameter == 'mount_names'
    assert time.perf_counter() - started < 1.0
    long_name = 'm' * 300
    params = {**flat(), 'mount_names': ['m1', 'm2', 'm3', long_name]}
    for spec in mount_specs('m4'):
        params[spec.name.replace('m4', long_name)] = params.pop(spec.name, spec.default)
    with pytest.raises(ParameterError) as caught:
        configuration_from_parameters(params)
    assert caught.value.parameter == 'mount_names'
    assert refused({f'mounts.{long_name}.position': [0.0, 0.0, 0.0]}).parameter == \
        f'mounts.{long_name}.position'
    assert MAX_MOUNTS == 64


def test_a_model_with_non_finite_matrices_is_refused_not_a_linalg_error():
    """check_model names the mounts instead of letting LinAlgError or NaN through."""
    body = Body(50.0, np.diag([1.6, 2.4, 2.5]))
    mounts = tuple(Mount(name=f'm{i}', position=np.array([1e300 * (i + 1), 0.0, 0.0]),
                         orientation_deg=np.zeros(3), stiffness=np.full(3, 1e6),
                         damping=np.zeros(3)) for i in range(4))
    with pytest.raises(ParameterError) as caught:
        check_model(MountingSystem(body, mounts), allow_rigid=False)
    assert caught.value.parameter == 'mounts'


def test_the_command_line_number_types_come_from_the_table():
    """--points and --f-min/--f-max follow analysis.points and analysis.band_hz."""
    assert point_count('10000') == 10000
    for text in ('1', '10001', '2.5', 'many'):
        with pytest.raises(argparse.ArgumentTypeError):
            point_count(text)
    with pytest.raises(argparse.ArgumentTypeError) as caught:
        parameter_type('body.mass')('1e9')
    assert 'kg' in str(caught.value)
    assert band_frequency('1e5') == 1e5
    with pytest.raises(argparse.ArgumentTypeError, match='0.001 to 100000 Hz'):
        band_frequency('1e9')


@pytest.mark.parametrize('variable', ['mounts.m1.position[2]=-1e308:1e308',
                                      'mounts.m1.position[2]=-1e8:1e8',
                                      'body.mass=1:1e9'])
def test_design_bounds_outside_the_parameter_range_name_the_variable(variable):
    """decouple/identify bounds beyond the parameter's range: an error naming the variable."""
    with pytest.raises(DesignError) as caught:
        DesignProblem(load_configuration(FOCALIZED), [variable])
    assert caught.value.parameter == variable


def test_documents_are_strict_json_with_null_for_non_finite():
    """json_text writes null for NaN and infinities, never bare NaN tokens."""
    text = json_text({'a': math.nan, 'b': [math.inf, -math.inf, 1.5], 'c': (2, 'x')})
    assert json.loads(text, parse_constant=lambda token: pytest.fail(token)) == \
        {'a': None, 'b': [None, None, 1.5], 'c': [2, 'x']}


def test_node_settings_read_from_the_table():
    """Node-only settings are a settings object keyed by parameter name, round-tripped."""
    config = configuration_from_parameters({**flat(), 'frame_id': 'engine',
                                            'decouple.variables': ['body.mass']})
    assert config.node['frame_id'] == config.node.frame_id == 'engine'
    assert config.node.decouple.variables == ('body.mass',)
    again = parameters_from_configuration(config)
    assert again['frame_id'] == 'engine' and again['decouple.variables'] == ['body.mass']
    assert again['torque_qos'] == 'reliable'


HOSTILE_FILES = {
    'alias bomb': 'a: &a ["x","x","x","x","x","x","x","x","x"]\n' + ''.join(
        f'{chr(98 + i)}: &{chr(98 + i)} [*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},'
        f'*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)}]\n'
        for i in range(12)),
    'deep brackets': 'mount_analysis:\n  ros__parameters:\n    x: ' + '[' * 20000 +
                     ']' * 20000 + '\n',
    'deep mapping': 'a:\n' + ''.join('  ' * (i + 1) + f'k{i}:\n' for i in range(MAX_DEPTH + 5)),
    'huge integer': 'mount_analysis:\n  ros__parameters:\n    analysis.points: ' +
                    '9' * 5000 + '\n',
}


@pytest.mark.parametrize('name', sorted(HOSTILE_FILES))
def test_hostile_yaml_is_refused_in_one_line_quickly(tmp_path, capsys, name):
    """Aliases, anchors, deep nesting, huge numbers: one-line exit-2 error, no hang."""
    path = tmp_path / 'hostile.yaml'
    path.write_text(HOSTILE_FILES[name], encoding='utf-8')
    started = time.perf_counter()
    with pytest.raises(ParameterError) as caught:
        load_configuration(path)
    assert time.perf_counter() - started < 2.0
    assert caught.value.parameter == str(path) and '\n' not in str(caught.value)
    assert cli.main(['tra', str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and str(path) in err and 'Traceback' not in err


def test_non_utf8_large_and_special_files_are_refused(tmp_path, capsys):
    """Non-UTF-8 bytes, a file over the size cap and a FIFO: one line each, no blocking."""
    binary = tmp_path / 'binary.yaml'
    binary.write_bytes(b'mount_analysis:\n  ros__parameters:\n    frame_id: \xff\xfe\n')
    large = tmp_path / 'large.yaml'
    large.write_bytes(b'#' * (MAX_FILE_BYTES + 1))
    fifo = tmp_path / 'fifo.yaml'
    os.mkfifo(fifo)
    for path, words in ((binary, 'UTF-8'), (large, 'larger'), (fifo, 'regular file')):
        with pytest.raises(ParameterError, match=words):
            load_parameters_file(path)
        assert cli.main(['tra', str(path)]) == 2
        assert capsys.readouterr().err.count('\n') == 1


def test_a_parameters_dump_with_a_dormant_mount_reads_with_a_warning():
    """Parameters of a mount not listed are checked by their own rules and reported."""
    params = {**flat(), 'mount_names': ['m1', 'm2', 'm3', 'm4'],
              'mounts.m5.position': [0.0, 0.0, 0.0]}
    config = configuration_from_parameters(params)
    assert any('m5' in warning and 'dormant' in warning for warning in config.warnings)
    params['mounts.m5.position'] = [0.0, 0.0, 1e9]
    with pytest.raises(ParameterError) as caught:
        configuration_from_parameters(params)
    assert caught.value.parameter == 'mounts.m5.position'


def test_yaml_reader_builds_what_safe_load_builds():
    """The one-pass reader gives yaml.safe_load's values, for the shipped configs too."""
    import yaml

    text = ('a: 1\nb: [1.5, -2, 0x10, 1_000, .inf, yes, ~, "q", 2001-01-01]\n'
            'c: {x: 1e3, "y": !!float 2}\nd:\n  - [1, [2, {e: f}]]\n')
    assert load_yaml(text) == yaml.safe_load(text)
    assert load_yaml('') is None
    for path in sorted(CONFIG_DIR.glob('*.yaml')):
        text = path.read_text(encoding='utf-8')
        reference = yaml.safe_load(text)
        assert parameters_from_yaml(text) == parameters_from_yaml(yaml.safe_dump(reference))


# The augmented state space and the cost budget -----------------------------------------------

MAXWELL = {'mounts.m1.maxwell_stiffness': [1e10], 'mounts.m1.maxwell_damping': [1e-300]}


@pytest.mark.parametrize('changes, parameter', [
    (MAXWELL, 'mounts.m1.maxwell_damping'),
    ({'mounts.m1.maxwell_stiffness': [1e10], 'mounts.m1.maxwell_damping': [1e-200]},
     'mounts.m1.maxwell_damping'),
    ({'mounts.m1.track': [1e10, 1e8, 1e-300]}, 'mounts.m1.track'),
    ({'mounts.m1.track': [1e10, 1e-300, 0.0]}, 'mounts.m1.track'),
])
def test_branches_whose_state_space_is_not_finite_are_refused(changes, parameter):
    """These branch parameters were accepted and made every response NaN."""
    error = refused(changes)
    assert error.parameter == parameter
    assert '1e-09 s' in error.rule


def test_branches_within_the_time_constant_bound_are_accepted_and_simulate_finitely():
    """A Maxwell branch of time constant 1 ns exactly still makes a finite state space."""
    from mount_analysis.simulation import Simulation

    config = configuration_from_parameters({
        **flat(), 'mounts.m1.maxwell_stiffness': [1e4], 'mounts.m1.maxwell_damping': [1e-5],
        'mounts.m2.track': [4e5, 4e3, 100.0]})
    simulation = Simulation(config.system.design(), 'powertrain')
    for k in range(1, 50):
        result = simulation.accept(k * 1_000_000, '', [0.0, 0.0, 0.0, 100.0, 0.0, 0.0])
    assert np.isfinite(result.position).all() and np.any(result.position != 0.0)


def test_the_internal_states_of_all_branches_are_capped():
    """64 mounts with 16 Maxwell branches and a track each stalled the node for seconds."""
    from mount_analysis.parameter_table import MAX_BRANCHES, MAX_INTERNAL_STATES

    base = flat()

    def engine(mounts: int) -> dict[str, Any]:
        params = {key: value for key, value in base.items() if not key.startswith('mounts.')}
        params['mount_names'] = [f'n{i}' for i in range(mounts)]
        for i in range(mounts):
            original = base['mount_names'][i % len(base['mount_names'])]
            for field in ('position', 'stiffness', 'orientation_deg'):
                params[f'mounts.n{i}.{field}'] = base[f'mounts.{original}.{field}']
            params[f'mounts.n{i}.maxwell_stiffness'] = [1e5] * MAX_BRANCHES
            params[f'mounts.n{i}.maxwell_damping'] = [1e2] * MAX_BRANCHES
        return params

    fits = MAX_INTERNAL_STATES // MAX_BRANCHES
    configuration_from_parameters(engine(fits))
    with pytest.raises(ParameterError) as caught:
        configuration_from_parameters(engine(fits + 1))
    assert caught.value.parameter == 'mounts'
    assert f'{(fits + 1) * MAX_BRANCHES} internal states' in caught.value.rule
    assert f'at most {MAX_INTERNAL_STATES}' in caught.value.rule


@pytest.mark.parametrize('rate, accepted', [
    (1e-300, False), (1e-10, False), (0.009, False), (0.0, True), (0.01, True),
    (1000.0, True), (1000.5, False)])
def test_the_markers_rate_is_off_or_within_its_bounds(rate, accepted):
    """visualization.rate_hz 1e-300 was accepted and made an infinite timer period."""
    changes = {'visualization.rate_hz': rate}
    if accepted:
        configuration_from_parameters({**flat(), **changes})
    else:
        assert refused(changes).parameter == 'visualization.rate_hz'


def test_analysis_points_are_capped_by_the_budget():
    """analysis.points 100000 with a track mount lost messages at every change."""
    from mount_analysis.parameter_table import MAX_ANALYSIS_POINTS

    assert MAX_ANALYSIS_POINTS <= 10000
    assert refused({'analysis.points': MAX_ANALYSIS_POINTS + 1}).parameter == 'analysis.points'
    assert point_count(str(MAX_ANALYSIS_POINTS)) == MAX_ANALYSIS_POINTS


@pytest.mark.parametrize('command', ['tra', 'modes'])
def test_cli_on_a_file_with_a_degenerate_branch_is_one_error_line(tmp_path, capsys, command):
    """mount-analysis tra/modes printed a LinAlgError traceback for such a file."""
    from mount_analysis.params import parameters_to_yaml

    path = tmp_path / 'bad.yaml'
    path.write_text(parameters_to_yaml({**flat(), **MAXWELL}))
    status = cli.main([command, str(path)])
    captured = capsys.readouterr()
    assert status == 2 and captured.out == ''
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and 'error:' in lines[0] and 'maxwell_damping' in lines[0]
