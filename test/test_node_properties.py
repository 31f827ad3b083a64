"""
Property-based tests of the running node: random parameter sets as runtime changes.

One node process (the default engine) gets hypothesis-generated valid and invalid whole
parameter sets (the strategies of test_properties.py) through ``set_parameters_atomically``.
A valid set is accepted and ``~/get_modes`` / ``~/get_tra_status`` then equal the documents
computed in this process from what the node's parameters must now be (the previous set with
the change applied, restricted to the listed mounts); an invalid set is refused with a reason
naming the broken parameter, and the node keeps its last valid model. The node stays up.
"""

from __future__ import annotations

import json
import math
import signal
from typing import Any, Iterator

from fault_utils import NODE, NodeServices
from hypothesis import given, HealthCheck, settings, strategies as st
from mount_analysis.analysis import analyse
from mount_analysis.documents import modes_document, tra_document
from mount_analysis.params import configuration_from_parameters, default_config_path
from mount_analysis.params import load_parameters_file, ParameterError
import pytest
from rostest_utils import domain_id, start_node, TestClient, wait_for_service_process
import test_properties as properties

pytestmark = pytest.mark.ros

SETTINGS = settings(max_examples=30, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow,
                                           HealthCheck.function_scoped_fixture])


def listed_only(flat: dict[str, Any]) -> dict[str, Any]:
    """Return the set without the parameters of mounts not in ``mount_names``."""
    listed = set(flat.get('mount_names') or [])
    return {name: value for name, value in flat.items()
            if not name.startswith('mounts.') or name.split('.')[1] in listed}


def documents(flat: dict[str, Any]) -> tuple[Any, Any]:
    """Return the modes and TRA documents of a set as they come back from JSON."""
    analysis = analyse(configuration_from_parameters(flat))
    return (json.loads(json.dumps(modes_document(analysis))),
            json.loads(json.dumps(tra_document(analysis))))


def assert_close(actual: Any, expected: Any, path: str = '') -> None:
    """Assert two JSON documents equal, numbers to 1e-9 relative (1e-12 absolute)."""
    if isinstance(expected, dict):
        assert isinstance(actual, dict) and set(actual) == set(expected), path
        for key in expected:
            assert_close(actual[key], expected[key], f'{path}.{key}')
    elif isinstance(expected, list):
        assert isinstance(actual, list) and len(actual) == len(expected), path
        for index, (a, e) in enumerate(zip(actual, expected)):
            assert_close(a, e, f'{path}[{index}]')
    elif isinstance(expected, float) and not isinstance(expected, bool):
        assert actual == pytest.approx(expected, rel=1e-9, abs=1e-12), path
    else:
        assert actual == expected, path


class Model:
    """The node process and what its parameters must be."""

    def __init__(self, process: Any, client: TestClient) -> None:
        self.process = process
        self.client = client
        self.services = NodeServices(client)
        self.flat = load_parameters_file(default_config_path())
        self.accepted = 0
        self.rejected = 0

    def check_documents(self) -> None:
        """Assert that the node's services answer with the expected model's documents."""
        modes, tra = documents(self.flat)
        assert_close(self.services.document('get_modes'), modes)
        assert_close(self.services.document('get_tra_status'), tra)


@pytest.fixture(scope='module')
def model() -> Iterator[Model]:
    """Start one node for the module."""
    domain = domain_id(offset=41)
    process = start_node(domain, extra=['--log-level', 'error'])
    client = TestClient(domain, name='property_tester')
    try:
        wait_for_service_process(client, f'{NODE}/get_modes', process)
        yield Model(process, client)
        assert process.stop(signal.SIGINT) == 0, process.stderr()
        assert 'Traceback' not in process.stderr()
    finally:
        client.close()
        process.close()


@SETTINGS
@given(properties.valid_parameters())
def test_valid_sets_are_accepted_and_the_services_follow(model, params):
    """A valid whole set is accepted; get_modes and get_tra_status then describe it."""
    result = model.services.set_atomically(params)
    assert result.successful, result.reason
    model.flat = listed_only({**model.flat, **params})
    model.accepted += 1
    assert model.services.get(['mount_names']) == [params['mount_names']]
    model.check_documents()
    assert model.process.returncode is None


def runtime_breakers(params: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    """Return (blamed parameter, change) pairs, each breaking one rule of a valid set."""
    name = params['mount_names'][0]
    names = params['mount_names']
    nan, inf = math.nan, math.inf
    return [
        ('body.mass', {'body.mass': -3.0}),
        ('body.mass', {'body.mass': 0.0}),
        ('body.mass', {'body.mass': nan}),
        ('body.mass', {'body.mass': inf}),
        ('body.inertia', {'body.inertia': [1.0, 1.0, 5.0, 0.0, 0.0, 0.0]}),
        ('body.inertia', {'body.inertia': [-1.0, 2.0, 2.0, 0.0, 0.0, 0.0]}),
        ('body.inertia', {'body.inertia': [2.0, 2.0, 2.0, 3.0, 0.0, 0.0]}),
        ('body.inertia', {'body.inertia': [1.0, 2.0]}),
        ('excitation.torque_axis', {'excitation.torque_axis': [0.0, 0.0, 0.0]}),
        ('excitation.torque_axis', {'excitation.torque_axis': [1.0, nan, 0.0]}),
        ('excitation.torque_axis', {'excitation.torque_axis': [1.0, 0.0]}),
        ('mount_names', {'mount_names': [name, name] + names[1:]}),
        ('mount_names', {'mount_names': names + ['1bad']}),
        ('mounts.ghost', {'mount_names': names + ['ghost']}),
        ('damping.model', {'damping.model': 'viscous'}),
        ('damping.rayleigh', {'damping.rayleigh': [-1.0, 0.0]}),
        ('tra.tolerance', {'tra.tolerance': 0.0}),
        ('tra.tolerance', {'tra.tolerance': 1.5}),
        ('analysis.band_hz', {'analysis.band_hz': [50.0, 1.0]}),
        ('analysis.points', {'analysis.points': 1}),
        (f'mounts.{name}.stiffness', {f'mounts.{name}.stiffness': [-1.0, 1e5, 1e5]}),
        (f'mounts.{name}.stiffness', {f'mounts.{name}.stiffness': [nan, 1e5, 1e5]}),
        (f'mounts.{name}.stiffness', {f'mounts.{name}.stiffness': [1e5, 1e5]}),
        (f'mounts.{name}.position', {f'mounts.{name}.position': [0.1, inf, 0.0]}),
        (f'mounts.{name}.position', {f'mounts.{name}.position': [0.1]}),
        (f'mounts.{name}.orientation_deg', {f'mounts.{name}.orientation_deg': [nan, 0.0, 0.0]}),
        (f'mounts.{name}.damping', {f'mounts.{name}.damping': [1.0, -1.0, 0.0]}),
        ('mounts', {f'mounts.{m}.stiffness': [0.0, 0.0, 0.0] for m in names}),
        (f'mounts.{name}.stifness', {f'mounts.{name}.stifness': [1e5, 1e5, 1e5]}),
        ('torque_qos', {'torque_qos': 'best_effort'}),
    ]


@st.composite
def invalid_changes(draw: Any) -> tuple[str, dict[str, Any]]:
    """
    Draw a valid whole set with one rule broken; return the blamed parameter and the change.

    An empty ``mount_names`` is sent alone (with the whole set the mounts' own parameters
    would be blamed for naming unlisted mounts).
    """
    params = draw(properties.valid_parameters())
    breakers = runtime_breakers(params) + [('mount_names', None)]
    blamed, change = breakers[draw(st.integers(0, len(breakers) - 1))]
    if change is None:
        return blamed, {'mount_names': []}
    return blamed, {**params, **change}


@SETTINGS
@given(invalid_changes())
def test_invalid_sets_are_refused_naming_the_parameter_and_the_model_stays(model, case):
    """A broken set is refused with a reason naming it; the node keeps its last valid model."""
    blamed, change = case
    tra_before = model.services.document('get_tra_status')
    names_before = model.services.get(['mount_names'])
    if blamed != 'torque_qos' and not blamed.endswith('stifness'):
        with pytest.raises(ParameterError):
            configuration_from_parameters(listed_only({**model.flat, **change}))
    result = model.services.set_atomically(change)
    assert not result.successful
    assert blamed in result.reason, result.reason
    model.rejected += 1
    assert model.services.document('get_tra_status') == tra_before
    assert model.services.get(['mount_names']) == names_before
    model.check_documents()
    assert model.process.returncode is None


@pytest.mark.parametrize('change', [{'body.mass': 'heavy'}, {'mounts.m1.stiffness': 'stiff'}])
def test_a_wrong_type_is_refused_naming_the_parameter(model, change):
    """A value of another type is refused, and the reason names the parameter."""
    name = next(iter(change))
    result = model.services.set_atomically(change)
    assert not result.successful
    model.check_documents()
    assert name in result.reason, result.reason
