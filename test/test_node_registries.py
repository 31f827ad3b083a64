"""
The node's service and topic tables are the one place a service or a topic is declared.

A dummy service added in-process (one table entry and its handler) is served by the node,
called through the client's method of its name, offered by ``mount-analysis call`` and listed
in the node's ``--help``; every topic of the table is what the running node has.
"""

from __future__ import annotations

import json
import threading

from hostile_utils import isolated_context
from mount_analysis import service_table
from mount_analysis.cli.main import main
from mount_analysis.ros import service_handlers
from mount_analysis.ros.client import MountAnalysisClient
from mount_analysis.ros.node import MountAnalysisNode
from mount_analysis.ros.service_handlers import ServedNode
from mount_analysis.ros.usage import node_usage
from mount_analysis.service_table import ServiceSpec, TRIGGER
from mount_analysis.topic_table import NODE_TOPICS
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor

DUMMY = ServiceSpec('get_mass', TRIGGER, 'dummy: the body mass as JSON')


def get_mass(node: ServedNode, data: bool) -> dict[str, float]:
    """Answer the dummy service from the node's declared interface."""
    return {'schema': 'test/mass/1', 'mass': node.configuration.system.body.mass}


@pytest.fixture
def dummy_service(monkeypatch):
    """Register the dummy service: one table entry and its handler."""
    monkeypatch.setattr(service_table, 'SERVICES', service_table.SERVICES + (DUMMY,))
    monkeypatch.setitem(service_handlers.HANDLERS, DUMMY.name, get_mass)


def test_every_service_has_a_handler() -> None:
    """No entry without its handler, no handler without its entry."""
    assert set(service_handlers.HANDLERS) == {spec.name for spec in service_table.SERVICES}


def test_a_new_service_is_listed_by_the_usage_and_the_command_line(dummy_service,
                                                                   capsys) -> None:
    """The node's --help and ``mount-analysis call --help`` list the new service."""
    assert '~/get_mass (std_srvs/srv/Trigger)' in node_usage()
    assert DUMMY.help in node_usage()
    assert main(['call', '--help']) == 0
    text = ' '.join(capsys.readouterr().out.split())  # argparse wraps a long list
    offered = text.split('SERVICE one of ')[1].split(' options')[0].split(' -')[0]
    assert offered.split(', ') == [
        'get_modes', 'get_tra_status', 'get_static', 'decouple', 'reset', 'get_mass']


def test_the_node_serves_a_new_service_and_the_client_calls_it(dummy_service) -> None:
    """The node answers ~/get_mass through its ServedNode interface; client.get_mass() gets it."""
    context = isolated_context(83)
    try:
        node = MountAnalysisNode(context=context)
        assert isinstance(node, ServedNode)
        names = dict(node.get_service_names_and_types_by_node(
            node.get_name(), node.get_namespace()))
        for spec in service_table.SERVICES:
            assert names[node.resolve_service_name(spec.relative_name)] == [spec.srv_type]
        caller = rclpy.create_node('registry_caller', context=context)
        server = SingleThreadedExecutor(context=context)
        server.add_node(node)
        spinner = threading.Thread(target=server.spin, daemon=True)
        spinner.start()
        try:
            client = MountAnalysisClient(caller, node.get_fully_qualified_name(), 10.0)
            answer = client.get_mass()
            assert answer == {'schema': 'test/mass/1',
                              'mass': node.configuration.system.body.mass}
            assert json.loads(json.dumps(answer)) == answer
            assert client.reset() == 'simulation reset to rest'
            client.destroy()
        finally:
            server.shutdown()
            spinner.join(timeout=5.0)
            caller.destroy_node()
            node.destroy_node()
    finally:
        rclpy.shutdown(context=context)


def test_the_node_has_the_topics_of_the_table() -> None:
    """Each entry is a publisher or the subscription of the running node, of its type."""
    context = isolated_context(84)
    try:
        node = MountAnalysisNode(context=context)
        try:
            mount = node.configuration.system.mount_names[0]
            published = dict(node.get_publisher_names_and_types_by_node(
                node.get_name(), node.get_namespace()))
            subscribed = dict(node.get_subscriber_names_and_types_by_node(
                node.get_name(), node.get_namespace()))
            for topic in NODE_TOPICS.values():
                name = node.resolve_topic_name(topic.name.format(mount))
                found = subscribed if topic.help.startswith('in:') else published
                assert found.get(name) == [topic.msg_type], topic.role
                assert topic.usage_name in node_usage()
        finally:
            node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
