"""
``~/markers`` with the node running as its own process: the 3-D scene, live and animated.

The expected geometry is computed here from the parameters file: the compression axis of a
mount as the eigenvector of its stiffness matrix Theta diag(k_b, k_c, k_a) Theta^T with the
eigenvalue k_a, the TRA as J^-1 t, the principal axes from J; the body pose from the
simulated q of ``~/response``.
"""

import signal

from geometry_msgs.msg import WrenchStamped
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from mount_analysis.analysis import analyse
from mount_analysis.documents import tra_document
from mount_analysis.params import configuration_from_parameters, load_parameters_file
import numpy as np
import pytest
from rcl_interfaces.srv import SetParametersAtomically
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rostest_utils import CONFIG_DIR, domain_id, start_node, TestClient
from rostest_utils import wait_for_service_process
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger
from visualization_msgs.msg import Marker, MarkerArray

pytestmark = pytest.mark.ros

PARAMS_FILE = CONFIG_DIR / 'focalized_decoupled.yaml'
NODE = '/mount_analysis'
STREAM_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
SCALE = 25.0


def euler_matrix(angles_deg):
    """Return Theta of Eq. (4): turns by -theta, -phi, -psi about the fixed x, y, z axes."""
    return Rotation.from_euler('xyz', -np.asarray(angles_deg, dtype=float),
                               degrees=True).as_matrix()


def compression_axis(flat, name):
    """Return the unit eigenvector of the mount's body-frame stiffness for k_a."""
    rates = flat[f'mounts.{name}.stiffness']
    theta = euler_matrix(flat.get(f'mounts.{name}.orientation_deg', [0.0, 0.0, 0.0]))
    local = theta @ np.diag([rates[1], rates[2], rates[0]]) @ theta.T
    values, vectors = np.linalg.eigh(local)
    return vectors[:, int(np.argmin(np.abs(values - rates[0])))]


def inertia_tensor(flat):
    """Return J from body.inertia [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]."""
    ixx, iyy, izz, ixy, ixz, iyz = flat['body.inertia']
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def by_namespace(array):
    """Return {namespace: [markers sorted by id]} of a MarkerArray (DELETEALL left out)."""
    found = {}
    for marker in array.markers:
        if marker.action == Marker.ADD:
            found.setdefault(marker.ns, []).append(marker)
    return {ns: sorted(markers, key=lambda m: m.id) for ns, markers in found.items()}


def pose_arrays(marker):
    """Return the position and rotation matrix of a marker's pose."""
    p, o = marker.pose.position, marker.pose.orientation
    return (np.array([p.x, p.y, p.z]),
            Rotation.from_quat([o.x, o.y, o.z, o.w]).as_matrix())


def assert_body_pose(marker, q, inertia):
    """Assert the box sits at q[:3] and is turned by the rotation vector q[3:] from J's axes."""
    position, rotation = pose_arrays(marker)
    np.testing.assert_allclose(position, q[:3], atol=1e-9)
    body_axes = Rotation.from_rotvec(q[3:]).as_matrix().T @ rotation
    # The box's own axes are principal axes: they diagonalise J.
    in_axes = body_axes.T @ inertia @ body_axes
    off = in_axes - np.diag(np.diag(in_axes))
    assert np.abs(off).max() < 1e-6 * np.abs(inertia).max()


def stamp_ns(header):
    """Return a header stamp in ns."""
    return header.stamp.sec * 10**9 + header.stamp.nanosec


class Viewer:
    """The test side: torque publisher, ~/response and ~/markers subscribers."""

    def __init__(self, client):
        self.client = client
        node = client.node
        self.torque = node.create_publisher(WrenchStamped, '/torque', STREAM_QOS)
        self.responses = []
        self.arrays = []
        self.subscriptions = [
            node.create_subscription(JointState, f'{NODE}/response', self.responses.append,
                                     STREAM_QOS),
            node.create_subscription(MarkerArray, f'{NODE}/markers', self.arrays.append,
                                     LATCHED_QOS)]
        assert client.spin_until(lambda: self.torque.get_subscription_count() > 0
                                 and all(s.get_publisher_count() > 0
                                         for s in self.subscriptions), 20.0)

    def set(self, **values):
        """Set parameters (dots written as __) and assert success."""
        request = SetParametersAtomically.Request(parameters=[
            Parameter(name.replace('__', '.'), value=value).to_parameter_msg()
            for name, value in values.items()])
        response = self.client.call(SetParametersAtomically,
                                    f'{NODE}/set_parameters_atomically', request)
        assert response.result.successful, response.result.reason

    def send(self, stamp, torque_x):
        """Publish one torque message."""
        message = WrenchStamped()
        message.header.stamp.sec, message.header.stamp.nanosec = divmod(int(stamp), 10**9)
        message.header.frame_id = 'powertrain'
        message.wrench.torque.x = float(torque_x)
        message.wrench.force.z = 0.3 * float(torque_x)
        self.torque.publish(message)


@pytest.fixture(scope='module')
def viewer(tmp_path_factory):
    """Start the node (recording to a directory) and connect the test node to it."""
    directory = tmp_path_factory.mktemp('marker_records')
    domain = domain_id(57)
    process = start_node(domain, PARAMS_FILE, ['-p', f'visualization.scale:={SCALE}',
                                               '-p', f'record.directory:={directory}',
                                               '-p', f'record.path:={directory}'])
    client = TestClient(domain, 'marker_tester')
    try:
        wait_for_service_process(client, f'{NODE}/get_modes', process)
        yield Viewer(client), directory
        assert process.stop(signal.SIGINT) == 0, process.stderr()
        assert 'Traceback' not in process.stderr()
    finally:
        client.close()
        process.close()


def test_latched_scene_has_the_mounts_body_and_axes_of_the_model(viewer):
    view, _ = viewer
    assert view.client.spin_until(lambda: view.arrays, 10.0)
    flat = load_parameters_file(PARAMS_FILE)
    scene = by_namespace(view.arrays[0])
    names = flat['mount_names']
    assert len(scene['mounts']) == len(names) == len(scene['mount_labels'])
    assert len(scene['body']) == len(scene['principal_axes']) == len(scene['tra']) == 1
    for name, mount, label in zip(names, scene['mounts'], scene['mount_labels']):
        assert mount.header.frame_id == 'chassis' and mount.type == Marker.CYLINDER
        position, rotation = pose_arrays(mount)
        np.testing.assert_allclose(position, flat[f'mounts.{name}.position'], atol=1e-12)
        axis = compression_axis(flat, name)
        assert abs(abs(rotation[:, 2] @ axis) - 1.0) < 1e-9
        assert label.text == name
    # The dampers placed elsewhere than their springs are drawn separately.
    separate = [i for i, name in enumerate(names)
                if flat.get(f'mounts.{name}.damper_position')]
    assert [m.id for m in scene.get('dampers', [])] == separate and separate
    for marker in scene['dampers']:
        position, _ = pose_arrays(marker)
        np.testing.assert_allclose(
            position, flat[f'mounts.{names[marker.id]}.damper_position'], atol=1e-12)
    assert_body_pose(scene['body'][0], np.zeros(6), inertia_tensor(flat))


def test_tra_line_follows_the_tra_document_and_is_green_when_decoupled(viewer):
    view, _ = viewer
    assert view.client.spin_until(lambda: view.arrays, 10.0)
    flat = load_parameters_file(PARAMS_FILE)
    line = by_namespace(view.arrays[-1])['tra'][0]
    start, end = (np.array([p.x, p.y, p.z]) for p in line.points)
    direction = (end - start) / np.linalg.norm(end - start)
    expected = np.linalg.solve(inertia_tensor(flat), flat['excitation.torque_axis'])
    assert abs(abs(direction @ expected) / np.linalg.norm(expected) - 1.0) < 1e-9
    document = tra_document(analyse(configuration_from_parameters(flat)))
    rotation = np.array(document['tra_direction'][3:])
    assert abs(abs(direction @ rotation) / np.linalg.norm(rotation) - 1.0) < 1e-9
    assert document['decoupled']
    assert line.color.g > 0.5 and line.color.r < 0.5
    np.testing.assert_allclose(start + end, 0.0, atol=1e-12)  # through the CG


def test_body_pose_follows_the_simulated_response_times_the_scale(viewer):
    view, _ = viewer
    view.responses.clear()
    flat = load_parameters_file(PARAMS_FILE)
    first = 50 * 10**9
    for k in range(300):
        view.send(first + k * 2_000_000, 80.0 * np.sin(0.05 * k))
        if k % 50 == 49:
            view.client.spin_for(0.05)
    assert view.client.spin_until(lambda: len(view.responses) == 300, 15.0)
    view.client.spin_for(0.5)
    states = {stamp_ns(r.header): np.array(r.position) for r in view.responses}
    live = [a for a in view.arrays if stamp_ns(a.markers[0].header) in states]
    assert live, 'no marker frame while torque streamed'
    moved = 0.0
    for array in live:
        q = SCALE * states[stamp_ns(array.markers[0].header)]
        body = by_namespace(array)['body'][0]
        assert_body_pose(body, q, inertia_tensor(flat))
        moved = max(moved, np.abs(q).max())
    assert moved > 1e-3
    # A frame is published at the timer's rate, not per message.
    assert len(live) < 100


def test_rate_zero_stops_the_live_frames_and_reset_shows_the_rest_pose(viewer):
    view, _ = viewer
    view.set(visualization__rate_hz=0.0)
    count = len(view.arrays)
    view.responses.clear()
    for k in range(100):
        view.send(70 * 10**9 + k * 2_000_000, 50.0)
    assert view.client.spin_until(lambda: len(view.responses) == 100, 15.0)
    view.client.spin_for(0.5)
    assert len(view.arrays) == count
    view.set(visualization__rate_hz=30.0)
    assert view.client.spin_until(lambda: len(view.arrays) > count, 5.0)
    assert view.client.call(Trigger, f'{NODE}/reset', Trigger.Request()).success
    count = len(view.arrays)
    assert view.client.spin_until(lambda: len(view.arrays) > count, 5.0)
    flat = load_parameters_file(PARAMS_FILE)
    assert_body_pose(by_namespace(view.arrays[-1])['body'][0], np.zeros(6),
                     inertia_tensor(flat))


def test_model_change_republishes_the_scene(viewer):
    view, _ = viewer
    count = len(view.arrays)
    view.set(mounts__m1__position=[0.25, -0.2, -0.12])
    assert view.client.spin_until(lambda: len(view.arrays) > count, 10.0)
    latest = view.arrays[-1]
    assert latest.markers[0].action == Marker.DELETEALL
    position, _ = pose_arrays(by_namespace(latest)['mounts'][0])
    np.testing.assert_allclose(position, [0.25, -0.2, -0.12], atol=1e-12)
    flat = load_parameters_file(PARAMS_FILE)
    view.set(mounts__m1__position=flat['mounts.m1.position'])


def expected_amplitude(flat, shape):
    """Return 0.15 x the largest box side over the largest mount-point motion of ``shape``."""
    moments = np.linalg.eigvalsh(inertia_tensor(flat))
    sides = np.sqrt(6.0 * (moments.sum() - 2.0 * moments) / flat['body.mass'])
    points = [np.zeros(3)] + [np.array(flat[f'mounts.{name}.position'])
                              for name in flat['mount_names']]
    motion = max(np.linalg.norm(shape[:3] + np.cross(shape[3:], point)) for point in points)
    return 0.15 * sides.max() / motion


def frame_q(array, rest_axes):
    """Return q of a frame's box: its position and the rotation vector from the rest pose."""
    position, rotation = pose_arrays(by_namespace(array)['body'][0])
    return np.concatenate([position,
                           Rotation.from_matrix(rotation @ rest_axes.T).as_rotvec()])


@pytest.mark.parametrize('mode', [4, -2])
def test_mode_animation_is_the_mode_shape_times_a_sine(viewer, mode):
    view, _ = viewer
    flat = load_parameters_file(PARAMS_FILE)
    analysis = analyse(configuration_from_parameters(flat))
    index = abs(mode) - 1
    if mode > 0:
        shape = analysis.undamped.shapes[0, :, index].astype(complex)
        frequency = analysis.undamped.frequency_hz[0, index]
    else:
        shape = analysis.damped.shapes[0, :, index]
        frequency = analysis.damped.natural_frequency_hz[0, index]
    assert view.client.spin_until(lambda: view.arrays, 10.0)
    _, rest_axes = pose_arrays(by_namespace(view.arrays[0])['body'][0])
    time_scale = 40.0
    view.set(visualization__mode=mode, visualization__time_scale=time_scale)
    count = len(view.arrays)
    assert view.client.spin_until(lambda: len(view.arrays) >= count + 30, 10.0)
    view.set(visualization__mode=0)
    frames = view.arrays[count:count + 30]
    stamps = np.array([stamp_ns(a.markers[0].header) for a in frames])
    times = (stamps - stamps[0]) * 1e-9  # in ns first: float seconds since 1970 lose 0.2 us
    assert np.ptp(times) > 0.5
    q = np.array([frame_q(array, rest_axes) for array in frames])
    # q(t) = A Im(u exp(i (w t + phi))) = Im(v exp(i w t)) with v = A exp(i phi) u:
    # q_j = Re(v_j) sin(w t) + Im(v_j) cos(w t), linear in v.
    omega = 2.0 * np.pi * frequency / time_scale
    basis = np.stack([np.sin(omega * times), np.cos(omega * times)], axis=1)
    coefficients, *_ = np.linalg.lstsq(basis, q, rcond=None)
    assert np.abs(basis @ coefficients - q).max() < 1e-9 * np.abs(q).max()
    v = coefficients[0] + 1j * coefficients[1]
    factor = np.vdot(shape, v) / np.vdot(shape, shape)
    assert np.linalg.norm(v - factor * shape) < 1e-9 * np.linalg.norm(v)
    np.testing.assert_allclose(abs(factor), expected_amplitude(flat, shape), rtol=1e-9)
    assert len(by_namespace(frames[0])['mounts']) == len(flat['mount_names'])


def test_markers_decode_from_the_recording_with_mcap_ros2(viewer):
    view, directory = viewer
    response = view.client.call(SetBool, f'{NODE}/record', SetBool.Request(data=False))
    assert response.success, response.message
    files = sorted(directory.glob('*.mcap'))
    assert len(files) == 1
    received = {stamp_ns(a.markers[0].header): a for a in view.arrays}
    decoded = []
    with open(files[0], 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for schema, channel, _, message in reader.iter_decoded_messages(
                topics=[f'{NODE}/markers']):
            assert schema.name == 'visualization_msgs/msg/MarkerArray'
            decoded.append(message)
    assert len(decoded) > 30
    flat = load_parameters_file(PARAMS_FILE)
    first = decoded[0]
    mounts = sorted((m for m in first.markers if m.ns == 'mounts'), key=lambda m: m.id)
    for name, marker in zip(flat['mount_names'], mounts):
        p = marker.pose.position
        np.testing.assert_allclose([p.x, p.y, p.z], flat[f'mounts.{name}.position'])
    matched = 0
    for message in decoded:
        stamp = message.markers[0].header.stamp
        ours = received.get(stamp.sec * 10**9 + stamp.nanosec)
        if ours is None:
            continue
        matched += 1
        assert [(m.ns, m.id, m.type) for m in ours.markers] == \
            [(m.ns, m.id, m.type) for m in message.markers]
        for mine, theirs in zip(ours.markers, message.markers):
            assert (mine.pose.position.x, mine.pose.orientation.w) == \
                (theirs.pose.position.x, theirs.pose.orientation.w)
    assert matched > 30
