"""The node's ~/decouple service: the same document as the CLI, and applying it with apply=true."""

import json
from pathlib import Path
import signal

from mount_analysis.design.decouple import decouple_document
from mount_analysis.params import load_configuration
import pytest
from rcl_interfaces.srv import GetParameters
from rclpy.parameter import parameter_value_to_python
from rostest_utils import domain_id, start_node, TestClient, wait_for_service_process
from std_srvs.srv import Trigger

pytestmark = pytest.mark.ros

NODE = '/mount_analysis'
CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'focalized_hydraulic.yaml'
VARIABLES = ['mounts.m1.damper_position[1]=-0.3:0', 'mounts.m1.damper_position[2]=-0.3:0',
             'mounts.m2.damper_position[2]=-0.3:0',
             'mounts.m2.damper_position[1]=-mounts.m1.damper_position[1]']


def _run_node(extra):
    domain = domain_id(17)
    process = start_node(domain, CONFIG, extra)
    client = TestClient(domain, 'decouple_tester')
    wait_for_service_process(client, f'{NODE}/decouple', process)
    return process, client


def _parameters(client, names):
    request = GetParameters.Request(names=names)
    response = client.call(GetParameters, f'{NODE}/get_parameters', request)
    return {name: parameter_value_to_python(value)
            for name, value in zip(names, response.values)}


def _variables_argument():
    return '[' + ','.join(f'"{v}"' for v in VARIABLES) + ']'


def test_decouple_with_apply_changes_the_node_and_its_tra_status():
    """apply=true sets the dampers; the next ~/get_tra_status says decoupled."""
    process, client = _run_node(['-p', f'decouple.variables:={_variables_argument()}',
                                 '-p', 'decouple.apply:=true'])
    try:
        before = json.loads(client.call(Trigger, f'{NODE}/get_tra_status',
                                        Trigger.Request()).message)
        assert not before['decoupled']
        answer = client.call(Trigger, f'{NODE}/decouple', Trigger.Request(), timeout=30.0)
        assert answer.success, answer.message
        document = json.loads(answer.message)
        assert document['schema'] == 'mount_analysis/decouple/1'
        assert document['applied']
        expected = decouple_document(load_configuration(CONFIG), VARIABLES)
        assert document['changed_parameters'] == expected['changed_parameters']
        names = list(document['changed_parameters'])
        values = _parameters(client, names)
        for name in names:
            assert values[name] == pytest.approx(document['changed_parameters'][name]['new'])
        after = json.loads(client.call(Trigger, f'{NODE}/get_tra_status',
                                       Trigger.Request()).message)
        assert after['decoupled']
        assert after['damping_residual'] < after['tolerance']
        assert after['frf_coupling_ratio'] < before['frf_coupling_ratio'] / 10.0
        assert process.stop(signal.SIGINT) == 0, process.stderr()
    finally:
        client.close()
        process.close()


def test_infeasible_decouple_answers_false_with_the_best_residual_and_changes_nothing():
    """Bounds that exclude a solution: success=false, the document says why, no change."""
    process, client = _run_node([
        '-p', 'decouple.variables:=["mounts.m1.damper_position[2]=-0.03:-0.02"]',
        '-p', 'decouple.apply:=true'])
    try:
        before = _parameters(client, ['mounts.m1.damper_position'])
        answer = client.call(Trigger, f'{NODE}/decouple', Trigger.Request(), timeout=30.0)
        assert not answer.success
        document = json.loads(answer.message)
        assert document['success'] is False and document['applied'] is False
        assert document['residual_after']['damping'] > document['after']['tra']['tolerance']
        assert 'best' in document['message']
        assert _parameters(client, ['mounts.m1.damper_position']) == before
        tra = json.loads(client.call(Trigger, f'{NODE}/get_tra_status',
                                     Trigger.Request()).message)
        assert not tra['decoupled']
        assert process.stop(signal.SIGINT) == 0, process.stderr()
    finally:
        client.close()
        process.close()
