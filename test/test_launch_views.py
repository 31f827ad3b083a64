"""The launch file writes the RViz config and Foxglove layout for its namespace."""

import importlib.util
import json
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
LAUNCH_FILE = REPO_ROOT / 'launch' / 'mount_analysis.launch.py'
CONFIG_DIR = REPO_ROOT / 'config'

pytest.importorskip('launch_ros', reason='the launch file needs launch_ros (the ROS wheels)')


@pytest.fixture
def launch_module(monkeypatch):
    """Return the launch file as a module, reading the views from the source tree."""
    spec = importlib.util.spec_from_file_location('mount_analysis_launch', LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    monkeypatch.setattr(module, 'config_directory', lambda: str(CONFIG_DIR))
    monkeypatch.setattr(module, 'default_params_file',
                        lambda: str(CONFIG_DIR / 'focalized.yaml'))
    return module


def launched(module, **arguments):
    """Return the actions the launch file makes for ``arguments`` (the others default)."""
    from launch import LaunchContext

    context = LaunchContext()
    for action in module.generate_launch_description().entities:
        name = getattr(action, 'name', None)
        if name is not None and hasattr(action, 'default_value'):
            context.launch_configurations[name] = arguments.get(name, ''.join(
                part.perform(context) for part in action.default_value))
    return module.nodes(context)


def foxglove_topics(layout: dict) -> set[str]:
    """Return every topic name a Foxglove layout refers to (3-D topics and plot paths)."""
    names = set()
    for config in layout['configById'].values():
        names.update(config.get('topics', {}))
        for path in config.get('paths', []):
            names.add(path['value'].split('.')[0])
    return names


def test_the_written_views_name_the_namespaced_topics(launch_module, tmp_path):
    """namespace:=left: every node topic of both views is /left/mount_analysis/..."""
    rviz, layout = tmp_path / 'views' / 'left.rviz', tmp_path / 'left_layout.json'
    launched(launch_module, namespace='left', rviz_config=str(rviz),
             foxglove_layout=str(layout))
    rviz_text = rviz.read_text()
    assert 'Value: /left/mount_analysis/markers' in rviz_text
    assert ' /mount_analysis/' not in rviz_text
    topics = foxglove_topics(json.loads(layout.read_text()))
    assert '/left/mount_analysis/markers' in topics
    assert '/left/mount_analysis/response' in topics
    assert '/left/mount_analysis/mounts/m1/force' in topics
    assert all(topic.startswith('/left/mount_analysis/') for topic in topics), topics
    shipped = foxglove_topics(json.loads((CONFIG_DIR / 'foxglove_layout.json').read_text()))
    assert {topic.replace('/left', '', 1) for topic in topics} == shipped


def test_without_a_namespace_the_views_are_the_shipped_ones(launch_module, tmp_path):
    """No namespace: the written files equal the shipped ones."""
    rviz, layout = tmp_path / 'a.rviz', tmp_path / 'a.json'
    launched(launch_module, rviz_config=str(rviz), foxglove_layout=str(layout))
    assert rviz.read_text() == (CONFIG_DIR / 'mount_analysis.rviz').read_text()
    assert layout.read_text() == (CONFIG_DIR / 'foxglove_layout.json').read_text()


def test_rviz_true_starts_rviz2_on_a_namespaced_config(launch_module):
    """rviz:=true adds rviz2 with -d on a written config naming the namespaced topics."""
    actions = launched(launch_module, namespace='/robot/left', rviz='true')
    (rviz,) = [action for action in actions if type(action).__name__ == 'ExecuteProcess']
    command = [''.join(part.perform(None) for part in item) for item in rviz.cmd]
    assert command[:2] == ['rviz2', '-d']
    assert 'Value: /robot/left/mount_analysis/markers' in Path(command[2]).read_text()


def test_use_sim_time_and_torque_topic_reach_both_nodes(launch_module):
    """use_sim_time:=true is a parameter of both nodes, torque_topic remaps both."""
    from launch import LaunchContext

    actions = launched(launch_module, use_sim_time='true', torque_topic='/engine/torque',
                       torque_source='harmonic')
    nodes = [action for action in actions if type(action).__name__ == 'Node']
    assert len(nodes) == 2
    context = LaunchContext()
    for node in nodes:
        remaps = [tuple(''.join(p.perform(context) for p in side) for side in pair)
                  for pair in node._Node__remappings]
        assert ('torque', '/engine/torque') in remaps
        dictionaries = [item for item in node._Node__parameters if isinstance(item, dict)]
        assert any(value is True or getattr(value, 'value', None) is True
                   for item in dictionaries for key, value in item.items()
                   if ''.join(p.perform(context) for p in key) == 'use_sim_time'), \
            dictionaries
