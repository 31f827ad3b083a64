"""The start-up check of ``--params-file`` agrees with rcl on which sections apply to a node."""

import os
from pathlib import Path

from mount_analysis.ros.params_file_check import key_applies, params_files
from mount_analysis.ros.params_file_check import section_keys, unused_params_file_warnings
import pytest
import rclpy
from rostest_utils import domain_id
import yaml

# (file text, namespace): sections keyed in every way rcl knows, under two namespaces.
CASES = [
    ('"/**":\n  ros__parameters:\n    x: 1.0\n', '/left'),
    ('mount_analysis:\n  ros__parameters:\n    x: 1.0\n', '/left'),
    ('mount_analysis:\n  ros__parameters:\n    x: 1.0\n', '/'),
    ('"/*/mount_analysis":\n  ros__parameters:\n    x: 1.0\n', '/left'),
    ('"/*/mount_analysis":\n  ros__parameters:\n    x: 1.0\n', '/'),
    ('"/**/mount_analysis":\n  ros__parameters:\n    x: 1.0\n', '/a/b'),
    ('"/**/mount_analysis":\n  ros__parameters:\n    x: 1.0\n', '/'),
    ('left/mount_analysis:\n  ros__parameters:\n    x: 1.0\n', '/left'),
    ('/right/mount_analysis:\n  ros__parameters:\n    x: 1.0\n', '/left'),
    ('"/left/*":\n  ros__parameters:\n    x: 1.0\n', '/left'),
    ('left:\n  mount_analysis:\n    ros__parameters:\n      x: 1.0\n', '/left'),
    ('left:\n  other_node:\n    ros__parameters:\n      x: 1.0\n', '/left'),
]


def rcl_applies(path: Path, namespace: str) -> tuple[bool, str]:
    """Return whether rcl gives the file's parameter x to a node, and the node's name."""
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    context = rclpy.Context()
    arguments = ['probe', '--ros-args', '-r', f'__ns:={namespace}', '--params-file', str(path)]
    rclpy.init(args=arguments, context=context, domain_id=domain_id(70))
    try:
        node = rclpy.create_node('mount_analysis', context=context,
                                 automatically_declare_parameters_from_overrides=True)
        try:
            return node.has_parameter('x'), node.get_fully_qualified_name()
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


@pytest.mark.ros
@pytest.mark.parametrize(('text', 'namespace'), CASES)
def test_the_check_matches_sections_as_rcl_does(tmp_path: Path, text: str,
                                                namespace: str) -> None:
    """For each way of keying a section, the check and rcl agree on whether it applies."""
    path = tmp_path / 'params.yaml'
    path.write_text(text)
    applied, name = rcl_applies(path, namespace)
    keys = list(section_keys(yaml.safe_load(text)))
    assert any(key_applies(key, name) for key in keys) == applied
    warnings = unused_params_file_warnings(['--ros-args', '--params-file', str(path)], name)
    assert bool(warnings) == (not applied)


def test_the_warning_names_the_file_its_keys_and_the_node(tmp_path: Path) -> None:
    """The warning holds the path, the top-level keys and the node's full name."""
    path = tmp_path / 'old.yaml'
    path.write_text('mount_analysis:\n  ros__parameters:\n    body:\n      mass: 50.5\n')
    (warning,) = unused_params_file_warnings(
        ['node', '--ros-args', '-r', '__ns:=/left', '--params-file', str(path)],
        '/left/mount_analysis')
    assert str(path) in warning and "'mount_analysis'" in warning
    assert '/left/mount_analysis' in warning


def test_only_params_files_inside_ros_arguments_count() -> None:
    """``--params-file`` counts inside ``--ros-args`` sections only, each of them."""
    arguments = ['prog', '--params-file', 'not_ros.yaml', '--ros-args', '-p', 'a:=1',
                 '--params-file', 'one.yaml', '--', 'x', '--ros-args', '--params-file',
                 'two.yaml']
    assert params_files(arguments) == ['one.yaml', 'two.yaml']


def test_unreadable_files_are_left_to_rcl(tmp_path: Path) -> None:
    """A missing or non-YAML file gives no warning here (rcl refuses it by itself)."""
    bad = tmp_path / 'bad.yaml'
    bad.write_text('a: [unclosed\n')
    arguments = ['--ros-args', '--params-file', str(tmp_path / 'missing.yaml'),
                 '--params-file', str(bad)]
    assert unused_params_file_warnings(arguments, '/mount_analysis') == []
