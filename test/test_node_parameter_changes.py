"""
Parameter changes the way ROS tools make them, against the node as its own process.

``ros2 param set`` sends one SetParameters request per call, ``ros2 param load`` one request
whose parameters rclpy applies one at a time (each a change of its own), and ``ros2 param
dump`` lists and gets every parameter and writes them nested under the node's name. The
requests here are built as those tools build them (:func:`ros2param_value` follows ros2param's
``get_parameter_value``: the value's text read as YAML, a list mixing ints and floats sent as a
string), through rclpy parameter service clients.
"""

from __future__ import annotations

import json
import signal
import time
from typing import Any, Iterator

from fault_utils import NODE, NodeServices
from mount_analysis.analysis import analyse
from mount_analysis.documents import modes_document, tra_document
from mount_analysis.params import configuration_from_parameters, load_parameters_file
from mount_analysis.params import GLOBAL_PARAMETERS, mount_of, mount_specs
from mount_analysis.params import parameters_from_yaml
from mount_analysis.ros.parameters import KIND_TYPES, parameter_overrides, spec_of
import pytest
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, ListParameters, SetParameters
from rclpy.parameter import Parameter
from rostest_utils import CONFIG_DIR, domain_id, start_node, TestClient
from rostest_utils import node_and_client, wait_for_service_process
import yaml

pytestmark = pytest.mark.ros

PARAMS_FILE = CONFIG_DIR / 'focalized.yaml'
FOUR = ['m1', 'm2', 'm3', 'm4']


def ros2param_value(value: Any) -> ParameterValue:
    """Return the ParameterValue that ``ros2 param set``/``load`` make of a value."""
    parsed = yaml.safe_load(str(value))
    result = ParameterValue()
    if isinstance(parsed, bool):
        result.type, result.bool_value = ParameterType.PARAMETER_BOOL, parsed
    elif isinstance(parsed, int):
        result.type, result.integer_value = ParameterType.PARAMETER_INTEGER, parsed
    elif isinstance(parsed, float):
        result.type, result.double_value = ParameterType.PARAMETER_DOUBLE, parsed
    elif isinstance(parsed, list) and all(isinstance(v, bool) for v in parsed):
        result.type, result.bool_array_value = ParameterType.PARAMETER_BOOL_ARRAY, parsed
    elif isinstance(parsed, list) and all(isinstance(v, int) for v in parsed):
        result.type, result.integer_array_value = ParameterType.PARAMETER_INTEGER_ARRAY, parsed
    elif isinstance(parsed, list) and all(isinstance(v, float) for v in parsed):
        result.type, result.double_array_value = ParameterType.PARAMETER_DOUBLE_ARRAY, parsed
    elif isinstance(parsed, list) and all(isinstance(v, str) for v in parsed):
        result.type, result.string_array_value = ParameterType.PARAMETER_STRING_ARRAY, parsed
    else:
        result.type, result.string_value = ParameterType.PARAMETER_STRING, str(value)
    return result


def complete(flat: dict[str, Any]) -> dict[str, Any]:
    """Return a file's set with every parameter it leaves out at its default (for a reset)."""
    result = dict(flat)
    specs = [spec for spec in GLOBAL_PARAMETERS if not spec.read_only]
    for mount in flat['mount_names']:
        specs.extend(mount_specs(mount))
    for spec in specs:
        result.setdefault(spec.name, spec.default)
    return result


def set_each(services: NodeServices, values: dict[str, Any]) -> list[Any]:
    """Send one SetParameters request the way ``ros2 param load`` does; return the results."""
    request = SetParameters.Request(parameters=[
        ParameterMsg(name=name, value=ros2param_value(value)) if value != [] else
        Parameter(name, KIND_TYPES[spec_of(name).kind], []).to_parameter_msg()
        for name, value in values.items()])
    return list(services.call('set_parameters', request).results)


def expected_documents(flat: dict[str, Any]) -> tuple[Any, Any]:
    """Return the modes and TRA documents of a set (listed mounts only) as JSON gives them."""
    listed = flat['mount_names']
    config = configuration_from_parameters(
        {name: value for name, value in flat.items()
         if mount_of(name) is None or mount_of(name)[0] in listed})
    analysis = analyse(config)
    return (json.loads(json.dumps(modes_document(analysis))),
            json.loads(json.dumps(tra_document(analysis))))


def dump(client: TestClient, services: NodeServices) -> dict[str, Any]:
    """Return what ``ros2 param dump`` writes: every parameter, nested, under the node."""
    names = client.call(ListParameters, f'{NODE}/list_parameters',
                        ListParameters.Request()).result.names
    values = services.get(names)
    tree: dict[str, Any] = {}
    for name, value in zip(names, values):
        node = tree
        *parents, leaf = name.split('.')
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = list(value) if isinstance(value, (list, tuple)) else value
    return {NODE: {'ros__parameters': tree}}


class Running:
    """The node process, its services and its log."""

    def __init__(self, process: Any, client: TestClient) -> None:
        self.process = process
        self.client = client
        self.services = NodeServices(client)

    def assert_documents(self, flat: dict[str, Any]) -> None:
        """Assert that get_modes and get_tra_status describe the set ``flat``."""
        modes, tra = expected_documents(flat)
        assert self.services.document('get_modes') == modes
        assert self.services.document('get_tra_status') == tra

    def wait_log(self, *words: str, timeout: float = 10.0) -> str:
        """Wait until one line of the node's log holds every word; return that line."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            for line in self.process.stderr().splitlines():
                if all(word in line for word in words):
                    return line
            time.sleep(0.05)
        raise AssertionError(f'no log line with {words}:\n{self.process.stderr()}')


@pytest.fixture(scope='module')
def running() -> Iterator[Running]:
    """Start one node with the focalized engine for the module."""
    with node_and_client(domain_id(offset=57), PARAMS_FILE,
                         name='param_tools_tester') as (process, client):
        yield Running(process, client)


@pytest.fixture
def node(running: Running) -> Iterator[Running]:
    """Give each test the focalized engine with four mounts, and check it is up after."""
    results = set_each(running.services, complete(load_parameters_file(PARAMS_FILE)))
    assert all(result.successful for result in results), [r.reason for r in results]
    yield running
    assert running.process.returncode is None, running.process.stderr()


def test_the_overrides_accessor_follows_rclpy():
    """parameter_overrides reads rclpy's overrides (fails if rclpy renames its internals)."""
    import rclpy
    from rclpy.node import Node

    context = rclpy.Context()
    rclpy.init(context=context, args=['--ros-args', '-p', 'body.mass:=60.0', '-p',
                                      'mount_names:=[a, b]'])
    try:
        probe = Node('overrides_probe', context=context)
        assert parameter_overrides(probe) == {'body.mass': 60.0, 'mount_names': ['a', 'b']}
        probe.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


def test_removing_and_re_adding_a_mount_one_set_at_a_time(node):
    """mount_names to three mounts, then back to four: both accepted; m4 dormant between."""
    flat = load_parameters_file(PARAMS_FILE)
    results = set_each(node.services, {'mount_names': "['m1','m2','m3']"})
    assert results[0].successful, results[0].reason
    node.assert_documents({**flat, 'mount_names': ['m1', 'm2', 'm3']})
    assert node.services.get(['mounts.m4.position']) == [flat['mounts.m4.position']]
    node.wait_log('INFO', 'dormant', 'm4')
    node.wait_log('INFO', 'parameters changed', 'mount_names', "'m4'] -> ['m1', 'm2', 'm3']")
    changed = set_each(node.services, {'mounts.m4.stiffness': [800000, 320000, 320000]})
    assert changed[0].successful, changed[0].reason  # a dormant mount can be set
    node.assert_documents({**flat, 'mount_names': ['m1', 'm2', 'm3']})
    results = set_each(node.services, {'mount_names': "['m1','m2','m3','m4']"})
    assert results[0].successful, results[0].reason
    node.assert_documents({**flat, 'mounts.m4.stiffness': [800000.0, 320000.0, 320000.0]})


@pytest.mark.parametrize('path', sorted(CONFIG_DIR.glob('*.yaml')), ids=lambda p: p.name)
def test_ros2_param_load_of_a_shipped_config_onto_the_running_node(node, path):
    """Each parameter of the file set on its own, in file order: all accepted, model = file."""
    flat = load_parameters_file(path)
    set_each(node.services, {'mount_names': "['m1','m2']"})  # m3, m4 dormant
    before = yaml.safe_load(yaml.safe_dump(dump(node.client, node.services)))
    results = set_each(node.services, flat)
    assert all(result.successful for result in results), [r.reason for r in results]
    kept = parameters_from_yaml(yaml.safe_dump(before))  # what the file does not set stays
    node.assert_documents({**{name: value for name, value in kept.items()
                              if spec_of(name) is not None}, **flat})


def test_a_new_mount_is_added_by_setting_its_fields_first(node):
    """A mount not listed takes its parameters (dormant), then listing it adds it."""
    flat = load_parameters_file(PARAMS_FILE)
    refused = set_each(node.services, {'mount_names': str(FOUR + ['m5'])})
    assert not refused[0].successful and 'mounts.m5.position' in refused[0].reason
    added = {'mounts.m5.position': '[0, 0, -0.2]', 'mounts.m5.stiffness': [2e5, 8e4, 8e4]}
    assert all(result.successful for result in set_each(node.services, added))
    results = set_each(node.services, {'mount_names': str(FOUR + ['m5'])})
    assert results[0].successful, results[0].reason
    node.assert_documents({**flat, 'mount_names': FOUR + ['m5'],
                           'mounts.m5.position': [0.0, 0.0, -0.2],
                           'mounts.m5.stiffness': [2e5, 8e4, 8e4]})
    described = node.client.call(
        DescribeParameters, f'{NODE}/describe_parameters',
        DescribeParameters.Request(names=['mounts.m5.position'])).descriptors[0]
    assert described.dynamic_typing and 'm' in described.additional_constraints


def test_dump_then_params_file_gives_the_same_node(node, tmp_path):
    """A dump (dormant mount included) started with --params-file: same model, same mounts."""
    flat = load_parameters_file(PARAMS_FILE)
    assert set_each(node.services, {'mount_names': "['m1','m2','m3']",
                                    'body.mass': 52.5})[0].successful
    path = tmp_path / 'dump.yaml'
    path.write_text(yaml.safe_dump(dump(node.client, node.services)), encoding='utf-8')
    domain = domain_id(offset=58)
    process = start_node(domain, path)
    client = TestClient(domain, name='dump_tester')
    try:
        wait_for_service_process(client, f'{NODE}/get_modes', process)
        copy = Running(process, client)
        expected = {**flat, 'mount_names': ['m1', 'm2', 'm3'], 'body.mass': 52.5}
        copy.assert_documents(expected)
        assert copy.services.get(['mounts.m4.position']) == [flat['mounts.m4.position']]
        copy.wait_log('dormant', 'm4')
        assert set_each(copy.services, {'mount_names': str(FOUR)})[0].successful
        copy.assert_documents({**flat, 'body.mass': 52.5})
        assert process.stop(signal.SIGINT) == 0
        assert 'Traceback' not in process.stderr(), process.stderr()
    finally:
        client.close()
        process.close()


@pytest.mark.parametrize('name, value, words', [
    ('body.mass', 'abc', 'a number (double)'),
    ('mounts.m1.stiffness', 'stiff', 'a list of numbers (double array)'),
    ('mount_names', 7, 'a list of strings (string array)'),
    ('analysis.points', 2.5, 'an integer'),
])
def test_a_wrong_type_is_refused_naming_parameter_and_type_and_logged(node, name, value,
                                                                      words):
    """ros2 param set body.mass abc: refused with the name and the expected type, at WARN."""
    before = node.services.document('get_modes')
    result = set_each(node.services, {name: value})[0]
    assert not result.successful
    assert result.reason.startswith(name) and words in result.reason, result.reason
    node.wait_log('WARN', 'refused a parameter change', name, words)
    assert node.services.document('get_modes') == before


def test_accepted_changes_are_logged_old_to_new_and_range_refusals_at_warn(node):
    """An accepted change logs NAME: old -> new at INFO; rclpy's range refusal logs at WARN."""
    assert set_each(node.services, {'body.mass': 51})[0].successful
    node.wait_log('INFO', 'parameters changed', 'body.mass: 50.5 -> 51.0')
    refused = set_each(node.services, {'body.mass': 5e-324})[0]
    assert not refused.successful and 'body.mass' in refused.reason
    node.wait_log('WARN', 'refused a parameter change', 'body.mass', '0.001 to 100000 kg')
    read_only = set_each(node.services, {'torque_qos': 'best_effort'})[0]
    assert not read_only.successful and 'torque_qos' in read_only.reason
    node.wait_log('WARN', 'refused a parameter change', 'torque_qos', 'read-only')


@pytest.mark.parametrize('changes, blamed', [
    ({'mounts.m1.damping': [1e308, 0.0, 0.0]}, 'mounts.m1.damping'),
    ({'mounts.m1.position': [1e308, 0.0, 0.0]}, 'mounts.m1.position'),
    ({'mount_names': FOUR + ['m' * 300]}, 'mount_names'),
    ({f'mounts.{"m" * 300}.position': [0.0, 0.0, 0.0]}, f'mounts.{"m" * 300}.position'),
    ({'mount_names': [f'm{i}' for i in range(10000)]}, 'mount_names'),
])
def test_unphysical_or_hostile_changes_are_refused_naming_the_parameter(node, changes, blamed):
    """Absurd finite values, a 300-character mount name, 10,000 mounts: refused, named."""
    before = node.services.document('get_modes')
    result = node.services.set_atomically(changes)
    assert not result.successful
    assert result.reason.startswith(blamed), result.reason
    assert node.services.document('get_modes') == before


def test_a_huge_torque_axis_is_a_direction_and_answers_stay_strict_json(node):
    """[1e308, 1e308, 0] is normalised without overflow; the documents are strict JSON."""
    result = node.services.set_atomically({'excitation.torque_axis': [1e308, 1e308, 0.0]})
    assert result.successful, result.reason
    for service in ('get_modes', 'get_tra_status'):
        message = node.services.trigger(service).message
        json.loads(message, parse_constant=lambda token: pytest.fail(f'{service}: {token}'))
    document = node.services.document('get_tra_status')
    assert document == expected_documents({**load_parameters_file(PARAMS_FILE),
                                           'excitation.torque_axis': [1.0, 1.0, 0.0]})[1]


def test_a_300_character_mount_name_in_a_file_ends_the_node_with_one_line(tmp_path):
    """The file's bad name is named (exit 1), never an InvalidTopicNameException."""
    long_name = 'm' * 300
    text = PARAMS_FILE.read_text(encoding='utf-8').replace('m4', long_name)
    path = tmp_path / 'long_name.yaml'
    path.write_text(text, encoding='utf-8')
    process = start_node(domain_id(offset=59), path)
    try:
        assert process.wait(timeout=30.0) == 1
        stderr = process.stderr()
        assert 'mount_names' in stderr and 'Traceback' not in stderr, stderr
        assert 'InvalidTopicName' not in stderr
    finally:
        process.close()


def test_numbers_that_ros2_param_sends_as_text_are_numbers(node):
    """ros2 param set body.mass 1e2 and a position [1e-1, 0, 0] arrive as strings: accepted."""
    results = set_each(node.services, {'body.mass': '1e2', 'mounts.m1.position': [1e-1, 0, 0]})
    assert all(result.successful for result in results), [r.reason for r in results]
    assert node.services.get(['body.mass', 'mounts.m1.position']) == [100.0, [0.1, 0.0, 0.0]]


def test_descriptors_are_the_table_s_rules(node):
    """Every declared descriptor states its spec: ranges, read-only, constraints, dynamic."""
    specs = list(GLOBAL_PARAMETERS) + mount_specs('m1')
    described = node.client.call(
        DescribeParameters, f'{NODE}/describe_parameters',
        DescribeParameters.Request(names=[spec.name for spec in specs])).descriptors
    assert len(described) == len(specs)
    for spec, descriptor in zip(specs, described):
        assert descriptor.dynamic_typing and descriptor.read_only == spec.read_only, spec.name
        assert descriptor.additional_constraints == spec.rules_text(), spec.name
        assert spec.description in descriptor.description, spec.name
        bounds = spec.scalar_bounds()
        ranges = list(descriptor.floating_point_range) + list(descriptor.integer_range)
        if bounds is None:
            assert not ranges, spec.name
        else:
            assert [(r.from_value, r.to_value) for r in ranges] == [bounds], spec.name
    mass = described[[spec.name for spec in specs].index('body.mass')]
    assert (mass.floating_point_range[0].from_value, mass.floating_point_range[0].to_value) \
        == (1e-3, 1e5)
