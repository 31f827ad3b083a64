"""
The package driven the way a ROS 2 user drives it: colcon build, then the real ``ros2`` CLI.

One colcon build per session (a copy of the sources into a temporary workspace); one node per
module under ``-r __ns:=/left`` with a shipped parameters file serves most checks; the launch
file, the ``--help`` texts and the start-up warning get their own ROS domains.
"""

from __future__ import annotations

from pathlib import Path
import signal
import time

from geometry_msgs.msg import WrenchStamped
import pytest
from ros2cli_utils import build_workspace, find_ros2, PACKAGE, Ros2Shell
from rostest_utils import domain_id, TestClient
from sensor_msgs.msg import JointState

pytestmark = [pytest.mark.ros, pytest.mark.slow]
if find_ros2() is None:
    pytest.skip('the ros2 command line is not installed (run scripts/setup_venv.sh with '
                'MOUNT_ANALYSIS_ROS2CLI_INSTALLER set, or source a ROS 2 install)',
                allow_module_level=True)

LEFT = '/left/mount_analysis'
CONFIGS = ('focalized.yaml', 'focalized_decoupled.yaml', 'focalized_hydraulic.yaml',
           'v6_diesel.yaml')
NOT_APPLIED = 'nothing in it applies to this node'


@pytest.fixture(scope='session')
def workspace(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, str]]:
    """Build the package with colcon once; return the workspace and its sourced environment."""
    root = tmp_path_factory.mktemp('ros2_ws')
    return root, build_workspace(root)


def share(workspace: tuple[Path, dict[str, str]]) -> Path:
    """Return the package's installed share directory."""
    return workspace[0] / 'install' / PACKAGE / 'share' / PACKAGE


def installed_tool(workspace: tuple[Path, dict[str, str]]) -> str:
    """Return the ``mount-analysis`` executable that ``ros2 run`` starts (without ros2 run)."""
    return str(workspace[0] / 'install' / PACKAGE / 'lib' / PACKAGE / 'mount-analysis')


@pytest.fixture(scope='module')
def left(workspace: tuple[Path, dict[str, str]]):
    """Yield a shell and ``ros2 run mount_analysis node`` under /left with focalized.yaml."""
    shell = Ros2Shell(workspace[1], domain_id(50), workspace[0])
    node = shell.start('ros2', 'run', PACKAGE, 'node', '--ros-args', '-r', '__ns:=/left',
                       '--params-file', str(share(workspace) / 'config' / 'focalized.yaml'))
    assert node.wait_for_output(lambda text: 'simulating' in text), node.output()
    yield shell, node
    shell.close()


def param_get(shell: Ros2Shell, name: str) -> str:
    """Return the answer of ``ros2 param get /left/mount_analysis NAME`` (without daemon)."""
    result = shell.ros2('param', 'get', '--no-daemon', '--timeout', '10', LEFT, name)
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout.strip()


def test_a_shipped_config_applies_under_a_namespace(left) -> None:
    """focalized.yaml (keyed /**) sets body.mass 50.5 of /left/mount_analysis, silently."""
    shell, node = left
    assert param_get(shell, 'body.mass') == 'Double value is: 50.5'
    assert NOT_APPLIED not in node.output()


def test_ros2_service_call_answers_with_the_json_document(left) -> None:
    """``ros2 service call`` of get_tra_status returns success and the tra document."""
    shell, _ = left
    result = shell.ros2('service', 'call', f'{LEFT}/get_tra_status', 'std_srvs/srv/Trigger')
    assert result.returncode == 0, result.stderr
    assert 'success=True' in result.stdout
    assert 'mount_analysis/tra/1' in result.stdout


def test_mount_analysis_call_through_ros2_run(left) -> None:
    """``ros2 run mount_analysis mount-analysis call`` prints the table; no node: exit 1."""
    shell, _ = left
    tool = ('ros2', 'run', PACKAGE, 'mount-analysis', 'call', 'get_tra_status')
    result = shell.run(*tool, '--node', LEFT)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith(f'{LEFT}: DECOUPLED')
    assert 'stiffness residual, Eq. (30a)' in result.stdout
    result = shell.run(*tool, '--node', '/right/mount_analysis', '--timeout', '1')
    assert result.returncode == 1
    assert 'no answer within 1 s' in result.stderr and 'DECOUPLED' not in result.stdout


def test_topic_pub_with_stamps_drives_the_node_and_diagnostics_name_it(left) -> None:
    """``ros2 topic pub`` stamped torque gives responses; /diagnostics carries the full name."""
    shell, _ = left
    client = TestClient(domain_id(50))
    try:
        responses: list[JointState] = []
        statuses = []
        client.node.create_subscription(JointState, f'{LEFT}/response', responses.append, 100)
        from diagnostic_msgs.msg import DiagnosticArray
        client.node.create_subscription(
            DiagnosticArray, '/diagnostics', lambda m: statuses.extend(m.status), 10)
        assert client.spin_until(lambda: bool(statuses), 10.0)
        publisher = shell.start(
            'ros2', 'topic', 'pub', '-t', '5', '-r', '20', '/left/torque',
            'geometry_msgs/msg/WrenchStamped',
            '{header: {stamp: now, frame_id: powertrain}, wrench: {torque: {x: 20.0}}}')
        assert client.spin_until(lambda: len(responses) >= 4, 20.0), publisher.output()
        assert publisher.process.wait(timeout=30) == 0, publisher.output()
        publisher.stop()
        stamps = [r.header.stamp.sec * 10**9 + r.header.stamp.nanosec for r in responses]
        assert all(b > a for a, b in zip(stamps, stamps[1:]))
        assert abs(stamps[-1] * 1e-9 - time.time()) < 60.0  # stamped "now", not zero
        assert any(r.position[3] != 0.0 for r in responses)  # it rolled
    finally:
        client.close()
    assert {s.name for s in statuses} == {f'{LEFT}: {concern}' for concern in (
        'TRA decoupling', 'torque stream', 'recording', 'decouple worker',
        'operating amplitude')}
    assert {s.hardware_id for s in statuses} == {'mount_analysis'}


def test_param_set_removes_and_readds_a_mount(left) -> None:
    """``ros2 param set`` of mount_names without m4, then with it again, both succeed."""
    shell, _ = left
    for names in ("['m1', 'm2', 'm3']", "['m1', 'm2', 'm3', 'm4']"):
        result = shell.ros2('param', 'set', '--no-daemon', '--timeout', '10', LEFT,
                            'mount_names', names)
        assert 'successful' in result.stdout, result.stdout + result.stderr
    assert param_get(shell, 'mount_names') == "String values are: ['m1', 'm2', 'm3', 'm4']"


def test_param_dump_is_a_params_file_for_the_same_node(left, tmp_path: Path) -> None:
    """The output of ``ros2 param dump`` starts an identical node through --params-file."""
    shell, _ = left
    result = shell.ros2('param', 'dump', '--no-daemon', '--timeout', '10', LEFT)
    assert result.returncode == 0, result.stderr
    dump = tmp_path / 'dump.yaml'
    dump.write_text(result.stdout)
    other = Ros2Shell(shell.env, domain_id(55), shell.cwd)
    try:
        node = other.start('ros2', 'run', PACKAGE, 'node', '--ros-args', '-r', '__ns:=/left',
                           '--params-file', str(dump))
        assert node.wait_for_output(lambda text: 'simulating' in text), node.output()
        assert param_get(other, 'body.mass') == 'Double value is: 50.5'
        assert NOT_APPLIED not in node.output()
    finally:
        other.close()


def test_param_load_of_each_shipped_config(left, workspace) -> None:
    """``ros2 param load`` of every shipped config onto the running node succeeds."""
    shell, _ = left
    for name in sorted(CONFIGS, key=lambda config: config == 'focalized.yaml'):
        path = share(workspace) / 'config' / name
        result = shell.ros2('param', 'load', '--no-daemon', '--timeout', '10', LEFT, str(path))
        assert result.returncode == 0, result.stderr
        assert 'failed' not in result.stdout.lower(), f'{name}:\n{result.stdout}'
        assert 'Set parameter body.mass successful' in result.stdout, result.stdout
    assert param_get(shell, 'body.mass') == 'Double value is: 50.5'  # focalized.yaml, last


def test_sigint_stops_the_node_cleanly(left) -> None:
    """SIGINT to ``ros2 run ... node`` ends it with status 0 and no traceback."""
    _, node = left
    assert node.stop() == 0
    assert 'Traceback' not in node.output()


def test_a_params_file_for_another_node_name_is_reported(workspace, tmp_path: Path) -> None:
    """A file keyed mount_analysis: under __ns:=/left gives a WARN naming file, keys, node."""
    text = (Path(__file__).resolve().parents[1] / 'config' / 'focalized.yaml').read_text()
    old_style = tmp_path / 'old_style.yaml'
    old_style.write_text(text.replace('/**:', 'mount_analysis:', 1))
    shell = Ros2Shell(workspace[1], domain_id(56), workspace[0])
    try:
        node = shell.start('ros2', 'run', PACKAGE, 'node', '--ros-args', '-r', '__ns:=/left',
                           '--params-file', str(old_style))
        assert node.wait_for_output(lambda text: NOT_APPLIED in text), node.output()
        line = next(line for line in node.output().splitlines() if NOT_APPLIED in line)
        assert '[WARN]' in line and str(old_style) in line
        assert "'mount_analysis'" in line and LEFT in line
        assert node.stop() == 0
    finally:
        shell.close()


EXECUTABLES = ('node', 'torque_source', 'replay', 'demo', 'mount-analysis')


def test_help_of_every_executable_exits_0_without_a_node(workspace) -> None:
    """``ros2 run mount_analysis EXE --help`` prints usage, exits 0, starts no node."""
    shell = Ros2Shell(workspace[1], domain_id(57), workspace[0])
    client = TestClient(domain_id(57))
    torque: list[WrenchStamped] = []
    client.node.create_subscription(WrenchStamped, 'torque', torque.append, 10)
    seen = set()
    try:
        for executable in EXECUTABLES:
            helper = shell.start('ros2', 'run', PACKAGE, executable, '--help')
            while helper.process.poll() is None:
                client.spin_for(0.05)
                seen.update(name for name, _ in client.node.get_node_names_and_namespaces())
            text = helper.output()
            assert helper.stop() == 0, text
            assert 'usage:' in text, executable
            assert '----------' not in text, f'{executable}: raw numpydoc'
            if executable in ('node', 'torque_source'):
                for part in ('parameters:', 'topics:', 'services', '--ros-args',
                             'geometry_msgs/msg/WrenchStamped'):
                    assert part in text, f'{executable} --help lacks {part}'
        listed = shell.ros2('node', 'list', '--no-daemon').stdout
    finally:
        client.close()
        shell.close()
    assert not {'mount_analysis', 'torque_source'} & seen
    assert 'mount_analysis' not in listed and 'torque_source' not in listed
    assert torque == []


def test_torque_source_accepts_an_integer_rate(workspace) -> None:
    """``-p rate_hz:=100`` (an integer for a double) is accepted."""
    shell = Ros2Shell(workspace[1], domain_id(58), workspace[0])
    try:
        result = shell.ros2('run', PACKAGE, 'torque_source', '--ros-args', '-p', 'rate_hz:=100',
                            '-p', 'duration:=0.05', '-p', 'wait_for_subscriber_s:=0.0')
    finally:
        shell.close()
    assert result.returncode == 0, result.stderr


def test_the_tool_runs_after_a_colcon_build(workspace, tmp_path: Path) -> None:
    """``ros2 run mount_analysis mount-analysis`` runs tra and frf --plot, the script impulse."""
    shell = Ros2Shell(workspace[1], domain_id(59), tmp_path)
    config = str(share(workspace) / 'config' / 'focalized.yaml')
    ros2_run = ('ros2', 'run', PACKAGE, 'mount-analysis')
    for command in [(*ros2_run, 'tra', config),
                    (*ros2_run, 'frf', config, '--points', '20', '--plot', 'f.png'),
                    (installed_tool(workspace), 'impulse', config, '--duration', '0.05')]:
        result = shell.run(*command, timeout=120)
        assert result.returncode == 0, f'{command}: {result.stderr}'
        assert 'Traceback' not in result.stderr, command
    assert (tmp_path / 'f.png').stat().st_size > 10_000


def readme_block(marker: str) -> str:
    """Return the fenced bash block that follows ``marker`` in the README."""
    text = (Path(__file__).resolve().parents[1] / 'README.md').read_text()
    after = text[text.index(marker) + len(marker):]
    start = after.index('```bash\n') + len('```bash\n')
    return after[start:after.index('```', start)]


def test_readme_quick_start_runs_as_written_and_launch_starts_both_nodes(workspace) -> None:
    """
    The README's ROS blocks, run by bash in the sourced workspace, work as they say.

    The first terminal launches the node and the harmonic torque source under namespace left;
    the second prints the TRA table with ``mount-analysis call``, gets body.mass and calls
    get_modes. Meanwhile both nodes must appear in /left and the node must stream responses.
    Ctrl-C (SIGINT to the launch's process group) must stop everything cleanly, leaving a
    complete recording that ``replay --check`` re-simulates.
    """
    shell = Ros2Shell(workspace[1], domain_id(61), workspace[0])
    arguments = shell.ros2('launch', PACKAGE, 'mount_analysis.launch.py', '--show-args').stdout
    for name in ('params_file', 'namespace', 'record_path', 'torque_source', 'log_level'):
        assert f"'{name}'" in arguments, arguments
    launch_block = readme_block('<!-- ros-quickstart-launch -->')
    assert 'ros2 launch' in launch_block
    client = TestClient(domain_id(61))
    responses: list[JointState] = []
    client.node.create_subscription(JointState, f'{LEFT}/response', responses.append, 1000)
    seen = set()
    try:
        launch = shell.start('bash', '-e', '-c', launch_block)
        queries = shell.start('bash', '-e', '-c', readme_block('<!-- ros-quickstart -->'))
        end = time.monotonic() + 180.0
        while ((queries.process.poll() is None or len(responses) < 100)
               and launch.process.poll() is None and time.monotonic() < end):
            client.spin_for(0.1)
            seen.update(client.node.get_node_names_and_namespaces())
        output = queries.output()
        assert queries.process.returncode == 0, output
        assert launch.stop(signal.SIGINT) == 0, launch.output()  # Ctrl-C in its terminal
        replay = shell.run('bash', '-e', '-c', readme_block('<!-- ros-quickstart-replay -->'))
    finally:
        client.close()
        shell.close()
    assert {('mount_analysis', '/left'), ('torque_source', '/left')} <= seen
    assert len(responses) >= 100, launch.output()
    assert f'{LEFT}: DECOUPLED' in output and 'stiffness residual' in output
    assert 'Double value is: 50.5' in output  # the launch file's default params_file
    assert 'mount_analysis/modes/1' in output
    assert 'Traceback' not in output + launch.output() + replay.stderr
    assert 'process has died' not in launch.output(), launch.output()
    assert 'ros2 profile, complete' in replay.stdout, replay.stdout  # closed by the Ctrl-C
    assert 'OK, the log re-simulates to round-off' in replay.stdout, replay.stdout
