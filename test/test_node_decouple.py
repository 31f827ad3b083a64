"""The node's ~/decouple service: the same document as the CLI, and applying it with apply=true."""

import json
import os
from pathlib import Path
import signal

from mount_analysis.analysis import analyse
from mount_analysis.design.decouple import decouple_document
from mount_analysis.documents import tra_document
from mount_analysis.params import configuration_from_parameters, load_configuration
from mount_analysis.params import load_parameters_file
import pytest
from rcl_interfaces.msg import Parameter as ParameterMessage, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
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


def _children(pid):
    """Return the pids of the children of ``pid`` (Linux /proc; a thread may end meanwhile)."""
    children = set()
    try:
        tasks = list(Path(f'/proc/{pid}/task').iterdir())
    except FileNotFoundError:
        return children
    for task in tasks:
        try:
            children.update(int(child) for child in (task / 'children').read_text().split())
        except FileNotFoundError:
            pass
    return children


def _state(pid):
    """Return the one-letter state of process ``pid`` (``T``: stopped), or None when gone."""
    try:
        stat = Path(f'/proc/{pid}/stat').read_text()
    except FileNotFoundError:
        return None
    return stat.rpartition(')')[2].split()[0]


def test_a_model_change_while_the_worker_runs_makes_the_answer_stale_and_applies_nothing():
    """
    body.mass changed while decouple computes: success false, ``stale`` naming body.mass.

    The worker is held (SIGSTOP) from its start until the change is made, so the change
    always happens while it runs.
    """
    process, client = _run_node(['-p', f'decouple.variables:={_variables_argument()}',
                                 '-p', 'decouple.apply:=true'])
    node_pid = process.process.pid
    worker = None
    try:
        dampers = ['mounts.m1.damper_position', 'mounts.m2.damper_position']
        before = _parameters(client, dampers)
        decouple = client.node.create_client(Trigger, f'{NODE}/decouple')
        assert decouple.wait_for_service(timeout_sec=10.0)
        others = _children(node_pid)
        future = decouple.call_async(Trigger.Request())
        assert client.spin_until(lambda: bool(_children(node_pid) - others), 30.0), \
            'the decouple worker did not start'
        (worker,) = _children(node_pid) - others
        os.kill(worker, signal.SIGSTOP)
        assert client.spin_until(lambda: _state(worker) == 'T', 10.0), _state(worker)
        assert not future.done()
        change = ParameterMessage(name='body.mass', value=ParameterValue(
            type=ParameterType.PARAMETER_DOUBLE, double_value=60.0))
        result = client.call(SetParameters, f'{NODE}/set_parameters',
                             SetParameters.Request(parameters=[change]), timeout=30.0)
        assert result.results[0].successful, result.results[0].reason
        os.kill(worker, signal.SIGCONT)
        assert client.spin_until(future.done, 120.0), 'no answer from ~/decouple'
        answer = future.result()
        assert not answer.success, answer.message
        assert answer.message.startswith('stale'), answer.message
        assert 'body.mass' in answer.message
        assert _parameters(client, dampers) == before
        assert _parameters(client, ['body.mass']) == {'body.mass': 60.0}
        flat = load_parameters_file(CONFIG)
        flat['body.mass'] = 60.0
        expected = tra_document(analyse(configuration_from_parameters(flat)))
        status = json.loads(client.call(Trigger, f'{NODE}/get_tra_status', Trigger.Request(),
                                        timeout=30.0).message)
        for key in ('stiffness_residual', 'damping_residual', 'frf_coupling_ratio',
                    'tra_mode_alignment'):
            assert status[key] == pytest.approx(expected[key], rel=1e-6), key
        assert status['decoupled'] is False
        assert process.stop(signal.SIGINT) == 0, process.stderr()
    finally:
        if worker is not None and _state(worker) is not None:
            os.kill(worker, signal.SIGCONT)
        client.close()
        process.close()
