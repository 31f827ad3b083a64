"""``-h/--help`` of every executable: usage text, exit 0, and no node, no message (no ros2 CLI)."""

import time

from geometry_msgs.msg import WrenchStamped
from mount_analysis.ros.usage import wants_help
import pytest
from rostest_utils import domain_id, RosProcess, TestClient

HELP_TIMEOUT_S = 30.0
MODULES = {
    'mount_analysis.ros.node': ('parameters:', 'topics:', 'services:', 'std_srvs/srv/Trigger',
                                'body.mass (double)', '--ros-args'),
    'mount_analysis.ros.lifecycle_node': ('parameters:', 'topics:', 'services:',
                                          'body.mass (double)', '~/change_state', '--ros-args'),
    'mount_analysis.ros.torque_source': ('parameters:', 'topics:', 'rate_hz (double)',
                                         'geometry_msgs/msg/WrenchStamped', '--ros-args'),
    'mount_analysis.cli.replay': ('--publish', '--ros-args', 'Exit status'),
    'mount_analysis.ros.demo': ('--params-file', 'Exit status'),
    'mount_analysis.cli.main': ('call', 'replay', 'tra'),
}


def test_help_is_asked_for_outside_ros_arguments_only() -> None:
    """-h/--help among the program's arguments counts; inside --ros-args it does not."""
    assert wants_help(['node', '--help'])
    assert wants_help(['node', '--ros-args', '-p', 'a:=1', '--', '-h'])
    assert not wants_help(['node', '--ros-args', '-r', '__ns:=/left'])
    assert not wants_help(['node', '--ros-args', '--help'])  # rcl's own option


@pytest.mark.ros
@pytest.mark.parametrize('module', sorted(MODULES))
def test_help_prints_usage_and_starts_nothing(module: str) -> None:
    """The executable prints its usage, exits 0, and no node or torque sample appears."""
    client = TestClient(domain_id(71))
    torque = []
    client.node.create_subscription(WrenchStamped, 'torque', torque.append, 10)
    seen = set()
    own_name = client.node.get_name()
    process = RosProcess(module, ['--help'], domain_id(71))
    try:
        end = time.monotonic() + HELP_TIMEOUT_S
        while process.returncode is None and time.monotonic() < end:
            client.spin_for(0.05)
            seen.update(name for name, _ in client.node.get_node_names_and_namespaces())
        client.spin_for(0.3)
        text = process.stdout()
        assert process.returncode == 0, f'{module} --help did not exit 0: {process.stderr()}'
    finally:
        process.close()
        client.close()
    assert text.startswith('usage:')
    assert '----------' not in text  # no raw numpydoc docstring
    for part in MODULES[module]:
        assert part in text, f'{module} --help lacks {part!r}'
    assert seen <= {own_name}
    assert torque == []
