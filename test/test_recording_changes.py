"""A model record is written when a parameter change changes the model, not for every set."""

import signal

import pytest

pytest.importorskip('rclpy', reason='starts the node (the ROS wheels)')

from mount_analysis.logs.format import MODEL_RECORD  # noqa: E402
from mount_analysis.logs.reader import read_log  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rostest_utils import CONFIG_DIR, domain_id, start_node, TestClient  # noqa: E402
from rostest_utils import wait_for_service_process  # noqa: E402

pytestmark = pytest.mark.ros
NODE = '/mount_analysis'


def set_parameter(client, name, value):
    """Set one parameter of the node; assert it was accepted."""
    response = client.call(SetParameters, f'{NODE}/set_parameters', SetParameters.Request(
        parameters=[Parameter(name, value=value).to_parameter_msg()]))
    assert response.results[0].successful, response.results[0].reason


def test_setting_the_current_values_writes_no_model_record(tmp_path):
    """Two sets to the current mass (a ros2 param load) add nothing; a new mass adds one."""
    process = start_node(domain_id(offset=87), CONFIG_DIR / 'focalized.yaml', [
        '-p', f'record.directory:={tmp_path}', '-p', f'record.path:={tmp_path}'])
    client = TestClient(domain_id(offset=87))
    try:
        wait_for_service_process(client, f'{NODE}/get_modes', process)
        for _ in range(2):
            set_parameter(client, 'body.mass', 50.5)
            set_parameter(client, 'frame_id', 'powertrain')
        set_parameter(client, 'body.mass', 61.0)
        assert process.stop(signal.SIGINT) == 0, process.stderr()
    finally:
        client.close()
        process.close()
    (path,) = sorted(tmp_path.glob('*.mcap'))
    records = read_log(path, topics=[]).metadata_records(MODEL_RECORD)
    assert [record['reason'] for record in records] == ['start', 'parameter_change']
