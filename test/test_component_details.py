"""Small interface details: --help defaults, quoted numbers, drop reasons, demo domain, replay."""

import pytest

from mount_analysis.parameter_files import default_config_path, load_parameters_file
from mount_analysis.ros.usage import node_usage
from mount_analysis.simulation import DropReason, Simulation
from mount_analysis.params import load_configuration


def test_node_help_prints_the_defaults_the_node_runs():
    """Without a file the node runs the built-in V6: --help says 166.53 kg on m1-m4."""
    builtin = load_parameters_file(default_config_path())
    text = ' '.join(node_usage().split())
    assert builtin['body.mass'] == 166.53
    assert 'body.mass (double)' in text and 'Default: 166.53 (the built-in engine;' in text
    assert "Default: ['m1', 'm2', 'm3', 'm4'] (the built-in engine;" in text
    assert '166.53 kg on m1, m2, m3, m4' in text
    assert '~/markers (visualization_msgs/msg/MarkerArray)' in text


def test_a_wrong_frame_drop_names_both_frames():
    """The drop reason of a foreign frame says which frame was expected and which came."""
    config = load_configuration(default_config_path())
    simulation = Simulation(config.system.design(), config.node.frame_id)
    reason = simulation.check(1, 'base_link', [0.0] * 6)
    assert reason is DropReason.WRONG_FRAME
    text = simulation.drop_description(reason, 'base_link')
    assert repr(config.node.frame_id) in text and "'base_link'" in text and 'wrong_frame' in text
    assert simulation.drop_description(DropReason.NON_FINITE, 'x') == 'non_finite'


rclpy = pytest.importorskip('rclpy', reason='the node and the demo need rclpy (the ROS wheels)')


def test_a_quoted_number_is_refused_for_a_double_but_ros2_param_text_is_read():
    """'50' (a quoted string) stays a string; 1e3 as ros2 param sends it becomes 1000.0."""
    from rclpy.parameter import Parameter

    from mount_analysis.ros.parameters import normalise

    quoted, exponent = normalise([
        Parameter('body.mass', Parameter.Type.STRING, '50'),
        Parameter('body.mass', Parameter.Type.STRING, '1e3')])
    assert quoted.type_ == Parameter.Type.STRING and quoted.value == '50'
    assert exponent.type_ == Parameter.Type.DOUBLE and exponent.value == 1000.0


def test_demo_honours_ros_domain_id():
    """ROS_DOMAIN_ID is used when set; --domain-id wins; a bad one is a DemoError."""
    from mount_analysis.ros.demo import demo_domain, DemoError

    assert demo_domain(None, {'ROS_DOMAIN_ID': '42'}) == 42
    assert demo_domain(7, {'ROS_DOMAIN_ID': '42'}) == 7
    assert 1 <= demo_domain(None, {}) <= 100
    with pytest.raises(DemoError, match='ROS_DOMAIN_ID'):
        demo_domain(None, {'ROS_DOMAIN_ID': '400'})


def test_replay_report_says_what_was_sent_and_what_nobody_heard():
    """The report names each topic's count and those published before any subscriber."""
    from mount_analysis.ros.republish import sent_report

    lines = sent_report({'/torque': 3722, '/b': 5}, {'/torque': 445, '/b': 0}, 1.0)
    assert lines[0] == 'republished 3727 messages on 2 topics at rate 1'
    assert '  /torque: 3722 (445 before any subscriber existed: not received)' in lines
    assert '  /b: 5' in lines
