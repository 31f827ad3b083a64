"""
The bound on a chunk's decompressed size, checked before a reader decompresses the chunk.

An MCAP chunk is decompressed whole, so a small file can hold a chunk that would fill the
memory (600 MB of zeros compress to 20 kB).  :func:`oversized_chunk` names a chunk that
declares more than :data:`MAX_CHUNK_BYTES`, in its record or in its zstd or lz4 frame header
(zstandard allocates what the frame declares, whatever the record says).
"""

from __future__ import annotations

import struct

from mcap.records import Chunk

#: Largest decompressed chunk read (bytes): a chunk is decompressed whole, so this bounds the
#: reader's memory (the node writes chunks of about 256 KiB).
MAX_CHUNK_BYTES = 64 * 1024 * 1024
#: Largest expansion of an lz4 frame (bounds one that does not declare its size).
LZ4_MAX_RATIO = 255
ZSTD_MAGIC = b'\x28\xb5\x2f\xfd'
LZ4_MAGIC = b'\x04\x22\x4d\x18'


def _zstd_content_size(data: bytes) -> int:
    """Return the content size a zstd frame header declares (RFC 8878, 3.1.1.1), else 0."""
    if len(data) < 5 or data[:4] != ZSTD_MAGIC:
        return 0
    descriptor = data[4]
    single_segment = bool(descriptor & 0x20)
    size_bytes = (1 if single_segment else 0, 2, 4, 8)[descriptor >> 6]
    start = 5 + (0 if single_segment else 1) + (0, 1, 2, 4)[descriptor & 0x03]
    field = data[start:start + size_bytes]
    if size_bytes == 0 or len(field) < size_bytes:
        return 0
    return int.from_bytes(field, 'little') + (256 if size_bytes == 2 else 0)


def _lz4_content_size(data: bytes) -> int:
    """Return the content size an lz4 frame header declares (lz4 frame format), else 0."""
    if len(data) < 14 or data[:4] != LZ4_MAGIC or not data[4] & 0x08:
        return 0
    return int.from_bytes(data[6:14], 'little')


def chunk_header(body: bytes) -> Chunk:
    """
    Return a chunk record's fields from its body without decompressing its records.

    The layout is the MCAP specification's: start and end time, uncompressed size and CRC,
    the compression as a length-prefixed string, then the length-prefixed compressed records.
    """
    start, end, size, crc, name_length = struct.unpack_from('<QQQII', body)
    offset = struct.calcsize('<QQQII')
    compression = bytes(body[offset:offset + name_length]).decode('utf-8')
    offset += name_length
    (records_length,) = struct.unpack_from('<Q', body, offset)
    offset += 8
    return Chunk(compression=compression, data=body[offset:offset + records_length],
                 message_end_time=end, message_start_time=start, uncompressed_crc=crc,
                 uncompressed_size=size)


def oversized_chunk(chunk: Chunk, offset: int) -> str | None:
    """
    Return why a chunk that would decompress to more than :data:`MAX_CHUNK_BYTES` is refused.

    The size the chunk record declares is checked, and so is the one a zstd frame declares
    (zstandard allocates that, whatever the record says); an lz4 frame expands at most
    :data:`LZ4_MAX_RATIO` times, which bounds one that declares nothing.

    Returns
    -------
    str or None
        One line naming the chunk's byte offset and both sizes; None for a chunk within the
        bound.

    """
    declared = chunk.uncompressed_size
    if chunk.compression == 'zstd':
        declared = max(declared, _zstd_content_size(chunk.data))
    elif chunk.compression == 'lz4':
        declared = max(declared, _lz4_content_size(chunk.data)
                       or len(chunk.data) * LZ4_MAX_RATIO)
    if declared <= MAX_CHUNK_BYTES:
        return None
    return (f'the chunk at byte {offset} would decompress to {declared} bytes, more '
            f'than the {MAX_CHUNK_BYTES} bytes a chunk may hold '
            f'({len(chunk.data)} bytes compressed)')
