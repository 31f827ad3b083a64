"""
Parameters files and validation: read like rcl reads them, and every bad input named.

The expected errors name the parameter (``ParameterError.parameter``) in one line.
"""

import math
from pathlib import Path
import pickle
from typing import Any, Callable

from mount_analysis.params import (configuration_from_parameters, GLOBAL_PARAMETERS,
                                   load_configuration, load_parameters_file, mount_specs,
                                   ParameterError, parameters_from_configuration,
                                   parameters_from_yaml, parameters_to_yaml, ParameterSpec,
                                   settings_classes)
import numpy as np
import pytest

CONFIG_DIR = Path(__file__).resolve().parents[1] / 'config'

NESTED = """
mount_analysis:
  ros__parameters:
    body:
      mass: 60.5
      inertia: [1.6, 2.4, 2.5, 0.01, -0.05, 0.02]
    excitation:
      torque_axis: [1.0, 0.0, 0.0]
    damping:
      model: mount
    mount_names: [front, left, right]
    mounts:
      front:
        position: [0.3, 0.0, -0.1]
        orientation_deg: [0.0, -20.0, 0.0]
        stiffness: [600000.0, 200000.0, 150000.0]
        damping: [400.0, 100.0, 100.0]
      left:
        position: [-0.25, -0.2, -0.12]
        orientation_deg: [30.0, 0.0, 0.0]
        stiffness: [500000.0, 200000.0, 200000.0]
        damping: [300.0, 80.0, 80.0]
        damper_position: [-0.25, -0.1, -0.15]
      right:
        position: [-0.25, 0.2, -0.12]
        orientation_deg: [-30.0, 0.0, 0.0]
        stiffness: [500000.0, 200000.0, 200000.0]
        damping: [300.0, 80.0, 80.0]
"""

DOTTED = """
mount_analysis:
  ros__parameters:
    body.mass: 60.5
    body:
      inertia: [1.6, 2.4, 2.5, 0.01, -0.05, 0.02]
    excitation.torque_axis: [1.0, 0.0, 0.0]
    damping.model: mount
    mount_names: [front, left, right]
    mounts.front.position: [0.3, 0.0, -0.1]
    mounts.front.orientation_deg: [0.0, -20.0, 0.0]
    mounts.front.stiffness: [600000.0, 200000.0, 150000.0]
    mounts.front.damping: [400.0, 100.0, 100.0]
    mounts:
      left.position: [-0.25, -0.2, -0.12]
      left.orientation_deg: [30.0, 0.0, 0.0]
      left.stiffness: [500000.0, 200000.0, 200000.0]
      left.damping: [300.0, 80.0, 80.0]
      left.damper_position: [-0.25, -0.1, -0.15]
      right:
        position: [-0.25, 0.2, -0.12]
        orientation_deg: [-30.0, 0.0, 0.0]
        stiffness: [500000.0, 200000.0, 200000.0]
        damping: [300.0, 80.0, 80.0]
"""


def base() -> dict[str, Any]:
    """Return the flat parameters of the valid three-mount example."""
    return parameters_from_yaml(NESTED)


def changed(**changes: Any) -> dict[str, Any]:
    """Return the example with parameters set (``__`` for ``.``); None deletes one."""
    params = base()
    for key, value in changes.items():
        name = key.replace('__', '.')
        if value is None:
            params.pop(name, None)
        else:
            params[name] = value
    return params


def assert_same_matrices(first, second) -> None:
    """Assert that two configurations assemble to identical M, K, C and T."""
    a, b = first.system.matrices(), second.system.matrices()
    for name in ('M', 'K', 'C', 'T'):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


def test_nested_and_dotted_keys_are_the_same_file() -> None:
    """Nested maps and dotted names (in any mix) give the same flat parameters."""
    assert parameters_from_yaml(DOTTED) == parameters_from_yaml(NESTED)
    flat = parameters_from_yaml(NESTED)
    assert flat['body.mass'] == 60.5
    assert flat['mounts.left.damper_position'] == [-0.25, -0.1, -0.15]
    config = configuration_from_parameters(flat)
    assert config.system.mount_names == ['front', 'left', 'right']
    np.testing.assert_array_equal(config.system.mounts[1].damper_position,
                                  [-0.25, -0.1, -0.15])
    assert config.system.mounts[0].damper_position is None


@pytest.mark.parametrize('key', ['mount_analysis', '/mount_analysis', '/**', '"/**"'])
def test_node_key_forms(key: str) -> None:
    """The node may be named plainly, with a leading slash, or by the /** wildcard."""
    text = NESTED.replace('mount_analysis:', f'{key}:', 1)
    assert parameters_from_yaml(text) == base()


def test_wildcard_and_node_sections_apply_in_file_order() -> None:
    """/** and the node's own section apply in file order, the later winning (as rcl does)."""
    wildcard = """
/**:
  ros__parameters:
    body.mass: 99.0
    frame_id: engine
"""
    for text, mass in ((wildcard + NESTED, 60.5), (NESTED + wildcard, 99.0)):
        flat = parameters_from_yaml(text)
        assert flat['body.mass'] == mass
        assert flat['frame_id'] == 'engine'
    other_node = NESTED.replace('mount_analysis:', 'some_other_node:', 1)
    with pytest.raises(ParameterError, match='ros__parameters'):
        parameters_from_yaml(other_node)


def test_integers_are_accepted_for_doubles() -> None:
    """Ints where doubles are meant (mass, vectors) give the same model as floats."""
    text = (NESTED.replace('mass: 60.5', 'mass: 60')
            .replace('[600000.0, 200000.0, 150000.0]', '[600000, 200000, 150000]')
            .replace('[0.0, -20.0, 0.0]', '[0, -20, 0]'))
    flat = parameters_from_yaml(text)
    assert isinstance(flat['body.mass'], int)
    config = configuration_from_parameters(flat)
    reference = configuration_from_parameters(changed(body__mass=60.0))
    assert_same_matrices(config, reference)
    assert isinstance(config.system.body.mass, float)


def test_defaults_and_normalised_torque_axis() -> None:
    """Optional parameters take their documented defaults; the torque axis is normalised."""
    config = configuration_from_parameters(changed(excitation__torque_axis=[0, 3, 4],
                                                   damping__model=None))
    np.testing.assert_allclose(config.system.torque_axis, [0.0, 0.6, 0.8])
    defaults = {spec.name: spec.default for spec in GLOBAL_PARAMETERS}
    assert config.system.damping_model == defaults['damping.model']
    assert config.settings.tolerance == defaults['tra.tolerance']
    assert list(config.settings.band_hz) == defaults['analysis.band_hz']
    assert config.settings.points == defaults['analysis.points']
    assert config.node.frame_id == defaults['frame_id']
    np.testing.assert_array_equal(config.system.mounts[0].damping, [400.0, 100.0, 100.0])
    del_orientation = changed(mounts__front__orientation_deg=None)
    np.testing.assert_array_equal(
        configuration_from_parameters(del_orientation).system.mounts[0].orientation_deg,
        np.zeros(3))


PYTHON_TYPES = {'double': float, 'integer': int, 'bool': bool, 'string': str,
                'double_array': tuple, 'string_array': tuple}


def test_every_node_setting_is_a_typed_attribute_generated_from_the_table() -> None:
    """config.node.<group>.<field> (or .<name>) exists for each node_only spec, typed."""
    config = configuration_from_parameters(changed(**{
        'publish.decimation': 7, 'decouple.variables': ['body.mass'], 'frame_id': 'engine',
        'visualization.body_size': [0.5, 0.4, 0.3]}))
    node_specs = [spec for spec in GLOBAL_PARAMETERS if spec.node_only]
    assert len(node_specs) >= 13
    for spec in node_specs:
        group, _, name = spec.name.rpartition('.')
        value = getattr(getattr(config.node, group) if group else config.node, name)
        assert isinstance(value, PYTHON_TYPES[spec.kind]), spec.name
        expected = config.node[spec.name]
        assert value == (tuple(expected) if spec.kind.endswith('_array') else expected)
    assert config.node.publish.decimation == 7 and config.node.frame_id == 'engine'
    assert config.node.decouple.variables == ('body.mass',)
    assert config.node.visualization.body_size == (0.5, 0.4, 0.3)
    copy = pickle.loads(pickle.dumps(config))
    assert copy.node.publish == config.node.publish and copy.node.frame_id == 'engine'


def test_a_new_setting_in_the_table_gets_its_typed_field() -> None:
    """A spec added to a group makes a field of that group's class, with its type and default."""
    specs = [ParameterSpec('probe.rate_hz', 'double', 2.5, 'A rate.', node_only=True),
             ParameterSpec('probe.names', 'string_array', ['a'], 'Names.', node_only=True),
             ParameterSpec('alone', 'bool', True, 'No group.', node_only=True)]
    classes = settings_classes(specs)
    assert sorted(classes) == ['probe']
    probe = classes['probe']()
    assert probe.__class__.__name__ == 'ProbeSettings'
    assert (probe.rate_hz, probe.names) == (2.5, ('a',))
    assert probe.__annotations__ == {'rate_hz': float, 'names': tuple[str, ...]}
    with pytest.raises(AttributeError):
        probe.rate_hz = 3.0


def test_rayleigh_model_from_parameters() -> None:
    """damping.model: rayleigh with [alpha, beta] gives C = alpha M + beta K."""
    config = configuration_from_parameters(changed(damping__model='rayleigh',
                                                   damping__rayleigh=[2, 3e-4]))
    matrices = config.system.matrices()
    np.testing.assert_allclose(matrices.C, 2.0 * matrices.M + 3e-4 * matrices.K, rtol=1e-13)


def single_axial_mount(params: dict[str, Any]) -> dict[str, Any]:
    """Keep one mount with compression stiffness only: K has five rigid-body modes."""
    params['mount_names'] = ['front']
    params['mounts.front.stiffness'] = [6e5, 0.0, 0.0]
    return params


BAD_INPUTS: list[tuple[str, Callable[[], dict[str, Any]], str]] = [
    ('missing stiffness', lambda: changed(mounts__left__stiffness=None),
     'mounts.left.stiffness'),
    ('missing position', lambda: changed(mounts__left__position=None), 'mounts.left.position'),
    ('negative stiffness', lambda: changed(mounts__left__stiffness=[5e5, -1.0, 2e5]),
     'mounts.left.stiffness'),
    ('negative damping', lambda: changed(mounts__right__damping=[-300.0, 80.0, 80.0]),
     'mounts.right.damping'),
    ('inertia not positive definite', lambda: changed(body__inertia=[1.0, 1.0, 1.0, 2.0, 0, 0]),
     'body.inertia'),
    ('negative moment', lambda: changed(body__inertia=[-1.0, 2.0, 2.0, 0, 0, 0]),
     'body.inertia'),
    ('triangle inequality', lambda: changed(body__inertia=[1.0, 1.0, 3.0, 0, 0, 0]),
     'body.inertia'),
    ('mount without parameters', lambda: changed(mount_names=['front', 'left', 'right', 'rear']),
     'mounts.rear.'),
    ('wrong vector length', lambda: changed(mounts__front__position=[0.3, 0.0]),
     'mounts.front.position'),
    ('wrong inertia length', lambda: changed(body__inertia=[1.6, 2.4, 2.5]), 'body.inertia'),
    ('wrong damper position length', lambda: changed(mounts__left__damper_position=[0.1, 0.2]),
     'mounts.left.damper_position'),
    ('NaN mass', lambda: changed(body__mass=math.nan), 'body.mass'),
    ('NaN stiffness', lambda: changed(mounts__front__stiffness=[6e5, math.nan, 1e5]),
     'mounts.front.stiffness'),
    ('infinite position', lambda: changed(mounts__front__position=[0.3, math.inf, 0.0]),
     'mounts.front.position'),
    ('text for a number', lambda: changed(body__mass='heavy'), 'body.mass'),
    ('bool for a number', lambda: changed(body__mass=True), 'body.mass'),
    ('number for a list', lambda: changed(mounts__front__stiffness=6e5),
     'mounts.front.stiffness'),
    ('zero mass', lambda: changed(body__mass=0.0), 'body.mass'),
    ('missing mass', lambda: changed(body__mass=None), 'body.mass'),
    ('zero torque axis', lambda: changed(excitation__torque_axis=[0.0, 0.0, 0.0]),
     'excitation.torque_axis'),
    ('duplicate mount names', lambda: changed(mount_names=['front', 'left', 'front']),
     'mount_names'),
    ('no mounts', lambda: changed(mount_names=[]), 'mount_names'),
    ('missing mount names', lambda: changed(mount_names=None), 'mount_names'),
    ('bad mount name', lambda: changed(mount_names=['front', 'left', 'right', '2nd']),
     'mount_names'),
    ('unknown damping model', lambda: changed(damping__model='hysteretic'), 'damping.model'),
    ('negative rayleigh', lambda: changed(damping__rayleigh=[-1.0, 0.0]), 'damping.rayleigh'),
    ('tolerance out of range', lambda: changed(tra__tolerance=1.5), 'tra.tolerance'),
    ('band reversed', lambda: changed(analysis__band_hz=[50.0, 1.0]), 'analysis.band_hz'),
    ('float for an integer', lambda: changed(analysis__points=400.0), 'analysis.points'),
    ('unknown qos', lambda: changed(torque_qos='fast'), 'torque_qos'),
    ('zero decimation', lambda: changed(publish__decimation=0), 'publish.decimation'),
    ('float decimation', lambda: changed(publish__decimation=2.0), 'publish.decimation'),
    ('mount forces not a bool', lambda: changed(publish__mount_forces=1),
     'publish.mount_forces'),
    ('rigid-body modes', lambda: single_axial_mount(base()), 'mounts'),
]


@pytest.mark.parametrize('params, parameter', [case[1:] for case in BAD_INPUTS],
                         ids=[case[0] for case in BAD_INPUTS])
def test_bad_input_names_the_parameter(params: Callable[[], dict[str, Any]],
                                       parameter: str) -> None:
    """Each rule broken gives a one-line ParameterError starting with the parameter."""
    with pytest.raises(ParameterError) as caught:
        configuration_from_parameters(params())
    error = caught.value
    assert error.parameter.startswith(parameter)
    assert str(error).startswith(parameter) and '\n' not in str(error)
    assert error.rule and isinstance(error, ValueError)


def test_rigid_body_modes_can_be_allowed() -> None:
    """A singular K passes when analysis.allow_rigid_body_modes is set; the error says how."""
    with pytest.raises(ParameterError, match='allow_rigid_body_modes'):
        configuration_from_parameters(single_axial_mount(base()))
    params = single_axial_mount(base())
    params['analysis.allow_rigid_body_modes'] = True
    config = configuration_from_parameters(params)
    assert np.linalg.matrix_rank(config.system.matrices().K) == 1


def test_nan_in_a_yaml_file_is_rejected() -> None:
    """.nan in the file is caught like NaN in a mapping."""
    flat = parameters_from_yaml(NESTED.replace('mass: 60.5', 'mass: .nan'))
    with pytest.raises(ParameterError) as caught:
        configuration_from_parameters(flat)
    assert caught.value.parameter == 'body.mass'


@pytest.mark.parametrize('text, rule', [
    ('mount_analysis: [ros__parameters\n', 'not valid YAML'),
    ('mount_analysis:\n  parameters:\n    body.mass: 1.0\n', 'ros__parameters'),
    ('- just\n- a list\n', 'not a ROS 2 parameters file'),
    ('', 'not a ROS 2 parameters file'),
    ('mount_analysis:\n  ros__parameters: [1, 2]\n', 'not a mapping'),
], ids=['not yaml', 'no ros__parameters', 'list', 'empty', 'parameters not a mapping'])
def test_bad_files(tmp_path: Path, text: str, rule: str) -> None:
    """Files that are not parameters files give a one-line error naming the file."""
    path = tmp_path / 'bad.yaml'
    path.write_text(text, encoding='utf-8')
    with pytest.raises(ParameterError, match=rule) as caught:
        load_parameters_file(path)
    assert caught.value.parameter == str(path)
    assert '\n' not in str(caught.value)
    with pytest.raises(ParameterError, match='cannot be read'):
        load_configuration(tmp_path / 'missing.yaml')


def test_round_trip_through_yaml_gives_identical_matrices() -> None:
    """Round trip config -> parameters -> YAML -> parameters -> config: nothing changes."""
    params = changed(damping__model='mount', mounts__front__damper_orientation_deg=[5, 10, 15])
    config = configuration_from_parameters(params)
    flat = parameters_from_configuration(config)
    for spec in list(GLOBAL_PARAMETERS) + mount_specs('left'):
        # the frequency- and amplitude-dependent mount fields are written only when used
        # (documents of mounts without them stay as they were)
        assert spec.name in flat or spec.name.rsplit('.', 1)[-1] in (
            'evaluation_hz', 'torque_amplitude_nm', 'maxwell_stiffness', 'maxwell_damping',
            'track', 'decoupler_gap_m', 'payne', 'operating_amplitude_m')
    text = parameters_to_yaml(flat, header='# round trip\n')
    assert text.startswith('# round trip\n')
    again = configuration_from_parameters(parameters_from_yaml(text))
    assert_same_matrices(config, again)
    assert parameters_from_configuration(again) == flat
    assert again.settings == config.settings
    assert again.system.mounts[0].damper_position is None
    np.testing.assert_array_equal(again.system.mounts[0].damper_orientation_deg, [5, 10, 15])


@pytest.mark.parametrize('path', sorted(CONFIG_DIR.glob('*.yaml')), ids=lambda p: p.name)
def test_example_configs_round_trip(path: Path) -> None:
    """Every example config loads without warnings and survives the YAML round trip."""
    config = load_configuration(path)
    assert config.warnings == ()
    flat = parameters_from_configuration(config)
    again = configuration_from_parameters(parameters_from_yaml(parameters_to_yaml(flat)))
    assert_same_matrices(config, again)


def test_unusual_values_warn_but_pass() -> None:
    """A 5-tonne powertrain and a 5e9 N/m mount are accepted with a warning each."""
    config = configuration_from_parameters(changed(
        body__mass=5000.0, mounts__left__stiffness=[5e9, 2e5, 2e5]))
    assert len(config.warnings) == 2
    assert any(w.startswith('body.mass') for w in config.warnings)
    assert any(w.startswith('mounts.left.stiffness') for w in config.warnings)
    assert configuration_from_parameters(base()).warnings == ()


def test_unknown_parameters_are_reported_not_silently_dropped() -> None:
    """A misspelled name and a mount missing from mount_names each give a warning."""
    params = base()
    params['tra.tolerence'] = 0.1
    params['mounts.spare.position'] = [0.0, 0.0, 0.0]
    config = configuration_from_parameters(params)
    assert any(w.startswith('tra.tolerence: unknown parameter') for w in config.warnings)
    assert any(w.startswith('mounts.spare.position') and 'mount_names' in w
               for w in config.warnings)
    assert config.settings.tolerance == configuration_from_parameters(base()).settings.tolerance
