"""
The node's CDR encoders and decoder against rclpy's own serialisation.

Every frame id length from 0 to 19 bytes is tried (each alignment of the doubles after it),
with multi-byte UTF-8 too. rclpy leaves its padding bytes uninitialised, so the encodings are
compared by size and by what rclpy deserialises from them, not byte for byte.
"""

from __future__ import annotations

import struct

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
    b'\x01\x01\x00\x00' + bytes(60),  # byte 0 of the encapsulation is not 0
    b'\x00\x05\x00\x00' + bytes(60),  # unknown encapsulation kind
    wrench_stamped_encoder('powertrain').encode(1, 2, np.zeros(6))[:-1],  # one byte short
    b'\x00\x01\x00\x00' + bytes(8) + (1000).to_bytes(4, 'little') + bytes(60),  # long string
])
def test_malformed_bytes_raise_value_error(data: bytes) -> None:
    """What rclpy refuses is refused (checked against rclpy, not only asserted)."""
    with pytest.raises(ValueError):
        decode_wrench_stamped(data)
    assert rclpy_decoded(data) is None


def cdr_payload(kind: int, frame: bytes, length: int | None = None, alignment: int = 8,
                sec: int = 5, nanosec: int = 7, values=(1.5, 0.0, -0.0, 2.0, 3.0, -2.0)) -> bytes:
    """Return a WrenchStamped payload written by hand: any encapsulation, any frame bytes."""
    order = '<' if kind & 1 else '>'
    data = bytearray(bytes([0, kind, 0, 0]))
    data += struct.pack(order + 'iII', sec, nanosec, len(frame) if length is None else length)
    data += frame
    data += bytes(-(len(data) - 4) % alignment)
    data += struct.pack(order + '6d', *values)
    return bytes(data)


def rclpy_decoded(data: bytes) -> tuple | None:
    """Return (sec, nanosec, frame_id, values) as rclpy decodes ``data``, None if it refuses."""
    try:
        message = deserialize_message(data, WrenchStamped)
    except Exception:  # noqa: B902 - rclpy raises RMWError and others for bad bytes
        return None
    f, t = message.wrench.force, message.wrench.torque
    return (message.header.stamp.sec, message.header.stamp.nanosec, message.header.frame_id,
            (f.x, f.y, f.z, t.x, t.y, t.z))


def ours_decoded(data: bytes) -> tuple | None:
    """Return what :func:`decode_wrench_stamped` decodes, None if it refuses."""
    try:
        return decode_wrench_stamped(data)
    except ValueError:
        return None


def same(a: tuple | None, b: tuple | None) -> bool:
    """Return whether two decodings agree (NaNs compared by their bits)."""
    if a is None or b is None:
        return a is b
    return a[:3] == b[:3] and struct.pack('<6d', *a[3]) == struct.pack('<6d', *b[3])


@pytest.mark.parametrize('name, data', [pytest.param(*case, id=case[0]) for case in [
    ('zero-length frame', cdr_payload(1, b'')),
    ('frame without its NUL', cdr_payload(1, b'ab')),
    ('interior NUL', cdr_payload(1, b'a\x00b\x00')),
    ('invalid UTF-8', cdr_payload(1, b'\xff\xfeok\x00')),
    ('XCDR2 little endian', cdr_payload(7, b'abcd\x00', alignment=4)),
    ('XCDR2 big endian', cdr_payload(6, b'abcd\x00', alignment=4)),
    ('DELIMIT_CDR2', cdr_payload(9, b'abcd\x00', alignment=4)),
    ('PL_CDR2', cdr_payload(11, b'abcd\x00', alignment=4)),
    ('PL_CDR little endian', cdr_payload(3, b'abcd\x00')),
    ('PL_CDR big endian', cdr_payload(2, b'abcd\x00')),
    ('options and trailing bytes', cdr_payload(1, b'ab\x00')[:2] + b'\x12\x34'
     + cdr_payload(1, b'ab\x00')[4:] + b'tail'),
]])
def test_what_rclpy_decodes_is_decoded_alike(name: str, data: bytes) -> None:
    """The cases the decoder used to drop as failed although rclpy decodes them."""
    reference = rclpy_decoded(data)
    assert reference is not None, name
    assert same(ours_decoded(data), reference), (name, ours_decoded(data), reference)


def mutated(rng: np.random.Generator, data: bytes) -> bytes:
    """Return ``data`` with one random mutation of the kinds hostile senders make."""
    data = bytearray(data)
    choice = rng.integers(6)
    if choice == 0:  # flip bytes, mostly in the header, stamp, length and frame id
        for _ in range(rng.integers(1, 4)):
            index = int(min(rng.geometric(0.08), len(data) - 1))
            data[index] ^= int(rng.integers(1, 256))
    elif choice == 1:  # another encapsulation kind
        data[1] = int(rng.integers(16))
    elif choice == 2:  # another string length
        data[12:16] = struct.pack('<I', int(rng.integers(0, len(data) + 8)))
    elif choice == 3:  # truncated
        data = data[:int(rng.integers(0, len(data)))]
    elif choice == 4:  # bytes appended
        data += rng.bytes(int(rng.integers(1, 16)))
    else:  # random bytes in the frame id (NUL, invalid UTF-8)
        for _ in range(rng.integers(1, 4)):
            data[int(rng.integers(16, min(len(data), 40)))] = int(rng.integers(256))
    return bytes(data)


def test_differential_against_rclpy_on_mutated_payloads() -> None:
    """
    On thousands of mutated payloads, rclpy and the decoder accept the same, with the same values.

    The seeds are every encapsulation rclpy reads, frame ids of every alignment case, and
    multi-byte UTF-8; each is mutated by byte flips, other kinds and lengths, truncation,
    appended bytes and random frame bytes (deterministic seed).
    """
    rng = np.random.default_rng(20261221)
    seeds = [serialize_message(wrench_message(frame, 3, 4, rng.normal(size=6)))
             for frame in FRAMES]
    seeds += [cdr_payload(kind, b'f' * n + b'\x00', alignment=8 if kind < 6 else 4)
              for kind in (0, 1, 2, 3, 6, 7, 8, 9, 10, 11) for n in range(8)]
    accepted = refused = 0
    for trial in range(4000):
        data = mutated(rng, seeds[trial % len(seeds)])
        reference = rclpy_decoded(data)
        assert same(ours_decoded(data), reference), (data.hex(), ours_decoded(data), reference)
        accepted, refused = accepted + (reference is not None), refused + (reference is None)
    assert accepted > 1000 and refused > 500, (accepted, refused)


def test_zero_length_strings_as_mcap_ros2_reads_them() -> None:
    """mcap_ros2 (what replay and Foxglove use) reads a zero-length frame id, and so do we."""
    from mcap_ros2._dynamic import generate_dynamic
    from mount_analysis.logs.schemas import message_definition

    name = 'geometry_msgs/msg/WrenchStamped'
    decode = generate_dynamic(name, message_definition(name))[name]
    for frame in (b'', b'\x00', b'ab\x00'):
        data = cdr_payload(1, frame)
        message = decode(data)
        torque = message.wrench.torque
        assert ours_decoded(data) == (5, 7, message.header.frame_id,
                                      (1.5, 0.0, -0.0, 2.0, 3.0, torque.z))
        assert message.header.frame_id == frame.rstrip(b'\x00').decode()


def test_encoder_input_errors() -> None:
    with pytest.raises(ValueError, match='NUL'):
        wrench_stamped_encoder('a\x00b')
    with pytest.raises(ValueError, match='6 joint names'):
        joint_state_encoder('powertrain', ['x'])
    with pytest.raises(ValueError, match='runs of 6'):
        joint_state_encoder('powertrain', DOF_NAMES).encode(0, 0, np.zeros((2, 6)))
