"""``mount-analysis call``: a running node's answers printed exactly as the offline commands."""

from pathlib import Path

from mount_analysis.cli import main as cli
import pytest
from rostest_utils import CONFIG_DIR, domain_id, start_node, TestClient
from rostest_utils import wait_for_service_process

pytestmark = pytest.mark.ros
FOCALIZED = str(CONFIG_DIR / 'focalized.yaml')


def run(capsys: pytest.CaptureFixture, *arguments: str) -> tuple[int, str, str]:
    """Run the tool in-process; return the status, stdout and stderr."""
    status = cli.main(list(arguments))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


@pytest.fixture(scope='module')
def node():
    """Run the node on focalized.yaml on this module's domain."""
    domain = domain_id(72)
    process = start_node(domain, FOCALIZED)
    client = TestClient(domain)
    try:
        wait_for_service_process(client, '/mount_analysis/get_modes', process)
    finally:
        client.close()
    yield domain
    assert process.stop() == 0
    process.close()


def test_get_modes_prints_what_the_modes_command_prints(node, capsys, monkeypatch) -> None:
    """The tables of ``call get_modes`` equal those of ``modes CONFIG`` for the same file."""
    monkeypatch.setenv('ROS_DOMAIN_ID', str(node))
    status, called, _ = run(capsys, 'call', 'get_modes')
    assert status == 0
    status, offline, _ = run(capsys, 'modes', FOCALIZED)
    assert status == 0 and called == offline


def test_get_tra_status_prints_what_the_tra_command_prints(node, capsys, monkeypatch) -> None:
    """``call get_tra_status`` prints the ``tra`` verdict and table, labelled by the node."""
    monkeypatch.setenv('ROS_DOMAIN_ID', str(node))
    status, called, _ = run(capsys, 'call', 'get_tra_status', '--node', '/mount_analysis')
    assert status == 0
    status, offline, _ = run(capsys, 'tra', FOCALIZED)
    assert status == 0
    stem = Path(FOCALIZED).stem
    assert called == offline.replace(f'{stem}: ', '/mount_analysis: ', 1)


def test_json_prints_the_node_document(node, capsys, monkeypatch) -> None:
    """``--json`` prints the document itself, as ``tra CONFIG --json`` does."""
    monkeypatch.setenv('ROS_DOMAIN_ID', str(node))
    status, called, _ = run(capsys, 'call', 'get_tra_status', '--json')
    assert status == 0
    assert called == run(capsys, 'tra', FOCALIZED, '--json')[1]


def test_no_node_answering_exits_1_with_a_message(capsys, monkeypatch) -> None:
    """Without a node: exit 1 and one line on stderr naming the service and the timeout."""
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain_id(73)))
    status, out, err = run(capsys, 'call', 'reset', '--node', '/nowhere/mount_analysis',
                           '--timeout', '0.5')
    assert status == 1 and out == ''
    assert '/nowhere/mount_analysis/reset: no answer within 0.5 s' in err
    assert len(err.strip().splitlines()) == 1


def test_decouple_prints_what_the_decouple_command_prints(capsys, monkeypatch) -> None:
    """``call decouple`` of the hydraulic design prints the offline summary: same variables."""
    hydraulic = str(CONFIG_DIR / 'focalized_hydraulic.yaml')
    domain = domain_id(74)
    process = start_node(domain, hydraulic)
    client = TestClient(domain)
    try:
        wait_for_service_process(client, '/mount_analysis/decouple', process)
        monkeypatch.setenv('ROS_DOMAIN_ID', str(domain))
        status, called, _ = run(capsys, 'call', 'decouple', '--timeout', '60')
    finally:
        client.close()
        process.stop()
        process.close()
    assert status == 0
    status, offline, _ = run(capsys, 'decouple', hydraulic)
    assert status == 0
    # Alike but for the source named in the first line and the timing in the last.
    assert called.splitlines()[0].startswith('decouple node /mount_analysis: decoupled')
    assert called.splitlines()[1:-1] == offline.splitlines()[1:-1]
