"""
The node's stream messages as CDR bytes, encoded and decoded without rclpy's conversions.

Publishing a message object costs rclpy a conversion of every field from Python to C and a
serialisation; publishing bytes (``Publisher.publish(bytes)``) skips both, and a recording
takes the same bytes. For the messages of the torque path the layout is fixed once the frame
id (and, for the response, the joint names) is known, so a message is a template with the stamp
and the doubles written in. The torque subscription takes raw bytes too
(:func:`decode_wrench_stamped`).

The encoding is plain CDR (XCDR1) as ROS 2's middlewares write it: a 4-byte encapsulation
header (``00 01``: little endian; the decoder also reads the other kinds Fast CDR reads,
:data:`ENCAPSULATIONS`) and then
the fields in order, each primitive aligned to its size counted from the end of the header;
a string is its byte length with the terminating NUL (uint32), its bytes and the NUL; a
sequence is its length (uint32) and its elements. ``test_cdr.py`` checks every encoder and the
decoder against ``rclpy.serialization`` for many frame ids (every alignment case).

Layouts, with the encapsulation header at bytes 0-3:

- ``geometry_msgs/msg/WrenchStamped``: header.stamp (int32 sec, uint32 nanosec),
  header.frame_id (string), wrench.force (3 float64, aligned to 8), wrench.torque (3 float64).
- ``sensor_msgs/msg/JointState``: header, name (sequence of strings), position, velocity,
  effort (each a sequence of float64).
"""

from __future__ import annotations

import struct
from typing import Sequence

import numpy as np

ENCAPSULATION_LE = b'\x00\x01\x00\x00'
HEADER = 4  # bytes of the encapsulation header; alignment counts from its end
STAMP = struct.Struct('<iI')
STAMP_BE = struct.Struct('>iI')
LENGTH = struct.Struct('<I')
LENGTH_BE = struct.Struct('>I')
WRENCH = struct.Struct('<6d')
WRENCH_BE = struct.Struct('>6d')
LITTLE_ENDIAN_DOUBLES = np.dtype('<f8')
#: The encapsulation kinds (byte 1; byte 0 is 0) the decoder reads, as Fast CDR does: kind ->
#: (little endian, alignment of 8-byte values). CDR 0x00/0x01 and PL_CDR 0x02/0x03 are XCDR1;
#: PLAIN_CDR2 0x06/0x07, DELIMIT_CDR2 0x08/0x09 and PL_CDR2 0x0a/0x0b are XCDR2. The low bit
#: is the byte order; a final struct has no member headers in any of them.
ENCAPSULATIONS = {kind: (bool(kind & 1), 8 if kind < 0x06 else 4)
                  for kind in (0x00, 0x01, 0x02, 0x03, 0x06, 0x07, 0x08, 0x09, 0x0a, 0x0b)}


class _Template:
    """A CDR byte string under construction: constant fields, and offsets of the doubles."""

    def __init__(self) -> None:
        self.data = bytearray(ENCAPSULATION_LE)

    def align(self, size: int) -> None:
        self.data += bytes(-(len(self.data) - HEADER) % size)

    def uint32(self, value: int) -> None:
        self.align(4)
        self.data += LENGTH.pack(value)

    def string(self, text: str) -> None:
        encoded = text.encode('utf-8')
        if b'\x00' in encoded:
            raise ValueError(f'a ROS string cannot hold a NUL character: {text!r}')
        self.uint32(len(encoded) + 1)
        self.data += encoded + b'\x00'

    def doubles(self, count: int) -> int:
        """Reserve ``count`` float64; return their offset."""
        self.align(8)
        offset = len(self.data)
        self.data += bytes(8 * count)
        return offset


class StampedEncoder:
    """
    Encode one message type with a fixed layout: a stamp and runs of six doubles.

    Use :func:`wrench_stamped_encoder` or :func:`joint_state_encoder` to make one.

    Attributes
    ----------
    size : int
        Bytes of every encoded message.

    """

    def __init__(self, template: bytearray, offsets: Sequence[int]) -> None:
        self._template = bytes(template)
        self._offsets = tuple(offsets)
        self.size = len(template)

    def encode(self, sec: int, nanosec: int, values: np.ndarray) -> bytes:
        """
        Return the CDR bytes of one message.

        Parameters
        ----------
        sec, nanosec : int
            The header stamp.
        values : numpy.ndarray, shape (runs, 6)
            The doubles of each run (WrenchStamped: one run, force then torque; JointState:
            position, velocity, effort).

        Returns
        -------
        bytes

        """
        buffer = bytearray(self._template)
        STAMP.pack_into(buffer, HEADER, sec, nanosec)
        doubles = np.ascontiguousarray(values, dtype=LITTLE_ENDIAN_DOUBLES).tobytes()
        if len(doubles) != 48 * len(self._offsets):
            raise ValueError(f'expected {len(self._offsets)} runs of 6 values, got '
                             f'{np.shape(values)}')
        for run, offset in enumerate(self._offsets):
            buffer[offset:offset + 48] = doubles[48 * run:48 * run + 48]
        return bytes(buffer)


def wrench_stamped_encoder(frame_id: str) -> StampedEncoder:
    """Return the encoder of ``geometry_msgs/msg/WrenchStamped`` in frame ``frame_id``."""
    template = _Template()
    template.data += bytes(STAMP.size)
    template.string(frame_id)
    return StampedEncoder(template.data, [template.doubles(6)])


def joint_state_encoder(frame_id: str, names: Sequence[str]) -> StampedEncoder:
    """
    Return the encoder of ``sensor_msgs/msg/JointState`` with six named joints.

    Parameters
    ----------
    frame_id : str
        The header's frame id.
    names : sequence of 6 str
        The joint names.

    """
    if len(names) != 6:
        raise ValueError(f'expected 6 joint names, got {len(names)}')
    template = _Template()
    template.data += bytes(STAMP.size)
    template.string(frame_id)
    template.uint32(len(names))
    for name in names:
        template.string(name)
    offsets = []
    for _ in ('position', 'velocity', 'effort'):
        template.uint32(6)
        offsets.append(template.doubles(6))
    return StampedEncoder(template.data, offsets)


def decode_wrench_stamped(data: bytes) -> tuple[int, int, str, tuple[float, ...]]:
    """
    Decode a CDR ``geometry_msgs/msg/WrenchStamped`` as rclpy does.

    rclpy (Fast CDR) is the reference: every payload it decodes is decoded to the same values
    and every payload it refuses is refused (``test_cdr.py`` checks both on mutated
    payloads). So the encapsulations of :data:`ENCAPSULATIONS` are read, plain or
    parameter-list, XCDR1 or XCDR2 (whose 8-byte values are aligned to 4); the two option
    bytes and any bytes after the message are ignored; the frame id is its ``length`` bytes
    up to the first NUL (a length of 0 or no NUL at all are fine), invalid UTF-8 replaced by
    U+FFFD.

    Parameters
    ----------
    data : bytes
        The serialized message, as a raw subscription takes it.

    Returns
    -------
    tuple
        (sec, nanosec, frame_id, (fx, fy, fz, tx, ty, tz)).

    Raises
    ------
    ValueError
        When ``data`` is not a CDR WrenchStamped (unknown encapsulation, too short).

    """
    if len(data) < HEADER + 12 or data[0] != 0 or data[1] not in ENCAPSULATIONS:
        raise ValueError('not a CDR message (encapsulation header)')
    little, double_alignment = ENCAPSULATIONS[data[1]]
    sec, nanosec = (STAMP if little else STAMP_BE).unpack_from(data, HEADER)
    (length,) = (LENGTH if little else LENGTH_BE).unpack_from(data, HEADER + 8)
    start = HEADER + 12
    end = start + length
    wrench = end + (-(end - HEADER) % double_alignment)
    if len(data) < wrench + WRENCH.size:
        raise ValueError('a truncated or malformed WrenchStamped')
    frame_id = data[start:end].split(b'\x00', 1)[0].decode('utf-8', 'replace')
    values = (WRENCH if little else WRENCH_BE).unpack_from(data, wrench)
    return sec, nanosec, frame_id, values
