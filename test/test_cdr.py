"""
The node's CDR encoders and decoder against rclpy's own serialisation.

Every frame id length from 0 to 19 bytes is tried (each alignment of the doubles after it),
with multi-byte UTF-8 too. rclpy leaves its padding bytes uninitialised, so the encodings are
compared by size and by what rclpy deserialises from them, not byte for byte.
"""

from __future__ import annotations

from geometry_msgs.msg import WrenchStamped
from mount_analysis.model import DOF_NAMES
from mount_analysis.ros.cdr import decode_wrench_stamped, joint_state_encoder
from mount_analysis.ros.cdr import wrench_stamped_encoder
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

FRAMES = ['f' * n for n in range(20)] + ['Motorlager_vorn_ü', 'エンジン']


def wrench_message(frame_id: str, sec: int, nanosec: int, values: np.ndarray) -> WrenchStamped:
    """Return a WrenchStamped with these fields."""
    message = WrenchStamped()
    message.header.frame_id = frame_id
    message.header.stamp.sec, message.header.stamp.nanosec = sec, nanosec
    force, torque = message.wrench.force, message.wrench.torque
    force.x, force.y, force.z, torque.x, torque.y, torque.z = values.tolist()
    return message


@pytest.mark.parametrize('frame_id', FRAMES)
def test_wrench_stamped_encodes_as_rclpy_serialises(frame_id: str) -> None:
    values = np.random.default_rng(len(frame_id)).normal(size=6) * 1e3
    reference = wrench_message(frame_id, -5, 999_999_999, values)
    encoded = wrench_stamped_encoder(frame_id).encode(-5, 999_999_999, values)
    assert len(encoded) == len(serialize_message(reference))
    assert deserialize_message(encoded, WrenchStamped) == reference


@pytest.mark.parametrize('frame_id', FRAMES)
def test_joint_state_encodes_as_rclpy_serialises(frame_id: str) -> None:
    values = np.random.default_rng(7 + len(frame_id)).normal(size=(3, 6))
    reference = JointState(name=list(DOF_NAMES))
    reference.header.frame_id = frame_id
    reference.header.stamp.sec, reference.header.stamp.nanosec = 1_797_000_000, 123
    reference.position, reference.velocity, reference.effort = values.tolist()
    encoded = joint_state_encoder(frame_id, DOF_NAMES).encode(1_797_000_000, 123, values)
    assert len(encoded) == len(serialize_message(reference))
    assert deserialize_message(encoded, JointState) == reference


@pytest.mark.parametrize('frame_id', FRAMES)
def test_decoding_what_rclpy_serialised_gives_the_fields(frame_id: str) -> None:
    values = np.random.default_rng(11 + len(frame_id)).normal(size=6)
    data = serialize_message(wrench_message(frame_id, 42, 7, values))
    assert decode_wrench_stamped(data) == (42, 7, frame_id, tuple(values.tolist()))


def test_a_big_endian_message_decodes_too() -> None:
    little = wrench_stamped_encoder('powertrain').encode(3, 4, np.arange(6.0))
    big = bytearray(b'\x00\x00\x00\x00')
    big += (3).to_bytes(4, 'big') + (4).to_bytes(4, 'big') + (11).to_bytes(4, 'big')
    big += b'powertrain\x00' + bytes(1)  # 23 bytes after the header: doubles at 24
    big += np.arange(6.0).astype('>f8').tobytes()
    assert decode_wrench_stamped(bytes(big)) == decode_wrench_stamped(little)


@pytest.mark.parametrize('data', [
    b'',
    b'\x01\x01\x00\x00' + bytes(60),  # unknown encapsulation
    wrench_stamped_encoder('powertrain').encode(1, 2, np.zeros(6))[:-1],  # one byte short
    b'\x00\x01\x00\x00' + bytes(8) + (1000).to_bytes(4, 'little') + bytes(60),  # long string
    b'\x00\x01\x00\x00' + bytes(8) + (3).to_bytes(4, 'little') + b'ab!' + bytes(53),  # no NUL
    b'\x00\x01\x00\x00' + bytes(8) + (3).to_bytes(4, 'little') + b'\xff\xfe\x00' + bytes(53),
])
def test_malformed_bytes_raise_value_error(data: bytes) -> None:
    with pytest.raises(ValueError):
        decode_wrench_stamped(data)


def test_encoder_input_errors() -> None:
    with pytest.raises(ValueError, match='NUL'):
        wrench_stamped_encoder('a\x00b')
    with pytest.raises(ValueError, match='6 joint names'):
        joint_state_encoder('powertrain', ['x'])
    with pytest.raises(ValueError, match='runs of 6'):
        joint_state_encoder('powertrain', DOF_NAMES).encode(0, 0, np.zeros((2, 6)))
