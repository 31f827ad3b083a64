"""
MCAP writing of ROS 2 logs, without ROS.

:class:`McapRecorder` writes an MCAP file with the ``ros2`` profile the way rosbag2 does
(schema ``pkg/msg/Type``, schema encoding ``ros2msg`` with the full concatenated definition
from :func:`mount_analysis.logs.schemas.message_definition`, message encoding ``cdr``, channel
metadata ``offered_qos_profiles`` from
:func:`mount_analysis.logs.schemas.offered_qos_profiles_yaml`).  Chunks are bounded in size
and in age, and every finished chunk is flushed to the operating system, so that after the
process is killed (SIGKILL) a streaming reader (:mod:`mount_analysis.logs.reader`) still finds
everything up to about ``max_chunk_age_s`` before the kill.

Typical use in a node::

    recorder = McapRecorder(path)               # RecordingError if the file cannot be made
    cid = recorder.add_channel('/torque', 'geometry_msgs/msg/WrenchStamped',
                               offered_qos_profiles_yaml=offered_qos_profiles_yaml([qos]))
    recorder.add_metadata('model', {'parameters': '...'})
    recorder.write(cid, serialized_bytes, receive_time_ns, header_stamp_ns)
    recorder.flush_if_due()                     # from a timer, in case messages stop
    recorder.close()                            # or use ``with McapRecorder(path) as recorder:``
"""

from __future__ import annotations

import os
import sys
import threading
import time
from typing import Any, BinaryIO, Callable, Mapping, Optional

from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import CompressionType, IndexType, LIBRARY_IDENTIFIER, Writer
from mount_analysis.logs.schemas import message_definition, schema_name

DEFAULT_CHUNK_SIZE = 256 * 1024
LIBRARY = f'mount_analysis.logs.writer; {LIBRARY_IDENTIFIER}'

_COMPRESSIONS = {
    'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4, 'none': CompressionType.NONE}
# An MCAP Message record: opcode (1) + length (8) + channel, sequence, two times (22) + data.
_MESSAGE_OVERHEAD = 31
# A Header, Schema or Channel record in a chunk is counted with this much framing.
_RECORD_OVERHEAD = 64


class RecordingError(OSError):
    """Creating or writing an MCAP recording failed (unwritable path, full disk, ...)."""


def unique_metadata_name(name: str, counts: dict[str, int]) -> str:
    """
    Return ``name`` the first time, then ``name#2``, ``name#3``, ... (counts is updated).

    This is how :meth:`McapRecorder.add_metadata` keeps record names unique; the reader
    (:func:`mount_analysis.logs.reader.read_log`) names repeated records of a file the same way.

    Parameters
    ----------
    name : str
        The record name asked for.
    counts : dict of str to int
        How often each name was asked for so far; updated in place.

    Returns
    -------
    str
        The unique name to store the record under.

    """
    count = counts.get(name, 0) + 1
    counts[name] = count
    return name if count == 1 else f'{name}#{count}'


class McapRecorder:
    """
    Write ROS 2 messages (CDR bytes) to an MCAP file that rosbag2, Foxglove and mcap read.

    The file is created at once.  Messages are grouped in compressed chunks; a chunk is
    written out and flushed to the operating system when it holds about ``chunk_size``
    uncompressed bytes or when its first message is ``max_chunk_age_s`` old (checked at every
    :meth:`write` and :meth:`flush_if_due`), so a process killed with SIGKILL leaves a file
    whose complete chunks a streaming reader (:func:`mount_analysis.logs.reader.read_log`)
    reads.  :meth:`close` writes the summary and the footer; the methods are thread safe.

    On an I/O error (full disk, file size limit, removed device) the recorder raises
    :class:`RecordingError` once and enters a failed state: :attr:`error` holds that error and
    every later :meth:`write`, :meth:`add_channel`, :meth:`add_metadata` or :meth:`flush`
    raises a :class:`RecordingError` at once, without touching the file.  :meth:`close` then
    cuts the file back to the end of the last chunk (or metadata record) that was written
    completely, so that everything written before the error stays readable.  After creating
    it, the recorder never touches the file by name: writing, cutting back and closing all go
    through the descriptor it opened.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write (an existing file is replaced).  Where the node may record, and
        the time-stamped names in a directory, are
        :func:`mount_analysis.logs.target.create_recording_file`'s job.
    profile : str
        The MCAP profile, ``'ros2'`` for ROS 2 logs.
    compression : {'zstd', 'lz4', 'none'}
        Chunk compression.
    chunk_size : int
        Uncompressed bytes after which a chunk is finished.
    max_chunk_age_s : float
        Age of a chunk's first message, in seconds of ``clock``, after which it is finished.
    clock : callable, optional
        Returns seconds (monotonic); default :func:`time.monotonic`.  For tests.
    stream : binary file, optional
        An already open file to write instead of opening ``path`` (which then only names
        it), e.g. from :func:`mount_analysis.logs.target.create_recording_file`.

    Raises
    ------
    RecordingError
        If the file cannot be created or its start cannot be written.
    ValueError
        If an option is out of range.

    """

    def __init__(self, path: str | os.PathLike, *, profile: str = 'ros2',
                 compression: str = 'zstd', chunk_size: int = DEFAULT_CHUNK_SIZE,
                 max_chunk_age_s: float = 1.0,
                 clock: Callable[[], float] = time.monotonic,
                 stream: Optional[BinaryIO] = None) -> None:
        if compression not in _COMPRESSIONS:
            raise ValueError(f'compression must be one of {sorted(_COMPRESSIONS)}, '
                             f'not {compression!r}')
        if chunk_size <= 0 or not max_chunk_age_s > 0:
            raise ValueError('chunk_size and max_chunk_age_s must be positive')
        self._lock = threading.Lock()
        self._chunk_size = chunk_size
        self._max_age = max_chunk_age_s
        self._clock = clock
        self._error: Optional[RecordingError] = None
        self._closed = False
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, tuple[int, str]] = {}
        self._sequences: dict[int, int] = {}
        self._metadata_counts: dict[str, int] = {}
        self._chunk_bytes = 0
        self._chunk_start: Optional[float] = None
        self._message_count = 0
        self._good_offset = 0
        target = os.fspath(path)
        try:
            if stream is None:
                stream = open(target, 'wb')
        except OSError as exc:
            raise RecordingError(exc.errno, f'cannot create the recording {target}: '
                                 f'{exc.strerror or exc}', target) from exc
        self._path = target
        self._stream = stream
        # The recorder finishes chunks itself (size and age), so the Writer's own bound is off.
        self._writer = Writer(
            stream, chunk_size=sys.maxsize, compression=_COMPRESSIONS[compression],
            index_types=IndexType.CHUNK | IndexType.MESSAGE | IndexType.METADATA)
        try:
            self._writer.start(profile=profile, library=LIBRARY)
            self._stream.flush()
            self._good_offset = self._stream.tell()
        except OSError as exc:
            self._fail(exc)
            self.close()
            raise self._error from exc

    @property
    def path(self) -> str:
        """Return the file being written."""
        return self._path

    @property
    def error(self) -> Optional[RecordingError]:
        """Return the error that put the recorder in the failed state, or None."""
        return self._error

    @property
    def failed(self) -> bool:
        """Whether an I/O error stopped the recording."""
        return self._error is not None

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` has been called."""
        return self._closed

    @property
    def message_count(self) -> int:
        """Messages accepted by :meth:`write` so far."""
        return self._message_count

    @property
    def bytes_written(self) -> int:
        """Bytes of the file known to be complete (end of the last flushed chunk or record)."""
        return self._good_offset

    def __enter__(self) -> McapRecorder:
        """Return the recorder; the ``with`` block closes it."""
        return self

    def __exit__(self, *exc_info: Any) -> None:
        """Close the recorder, also when the block raised."""
        self.close()

    def _fail(self, exc: OSError) -> RecordingError:
        self._error = RecordingError(
            exc.errno, f'recording to {self._path} failed: {exc.strerror or exc}; the file '
            f'keeps the first {self._good_offset} bytes', self._path)
        self._error.__cause__ = exc
        return self._error

    def _check_usable(self) -> None:
        if self._error is not None:
            raise RecordingError(self._error.errno, str(self._error.strerror),
                                 self._path) from self._error
        if self._closed:
            raise RecordingError(0, f'the recording {self._path} is closed', self._path)

    def add_channel(self, topic: str, type_name: str, definition: Optional[str] = None,
                    offered_qos_profiles_yaml: str = '') -> int:
        """
        Register a topic and return its channel id (the same id again for a known topic).

        The schema (one per type) is named ``pkg/msg/Type``, encoding ``ros2msg``; the channel
        has message encoding ``cdr`` and metadata ``{'offered_qos_profiles': ...}``.

        Parameters
        ----------
        topic : str
            Fully qualified topic name, e.g. ``'/mount_analysis/response'``.
        type_name : str
            ``pkg/msg/Type`` or ``pkg/Type``.
        definition : str, optional
            The full concatenated definition; default
            :func:`mount_analysis.logs.schemas.message_definition` of the type.
        offered_qos_profiles_yaml : str
            Text from :func:`mount_analysis.logs.schemas.offered_qos_profiles_yaml`; empty if
            unknown.

        Returns
        -------
        int
            The channel id to pass to :meth:`write`.

        Raises
        ------
        ValueError
            If the topic is already registered with another type, or the type name is invalid.
        LookupError
            If ``definition`` is None and the ``.msg`` files are not found.
        RecordingError
            If the recorder has failed or is closed.

        """
        name = schema_name(type_name)
        with self._lock:
            self._check_usable()
            if topic in self._channels:
                channel_id, known = self._channels[topic]
                if known != name:
                    raise ValueError(f'topic {topic} is already recorded with type {known}')
                return channel_id
            if name not in self._schemas:
                text = message_definition(name) if definition is None else definition
                self._schemas[name] = self._writer.register_schema(
                    name, SchemaEncoding.ROS2, text.encode('utf-8'))
                self._chunk_bytes += _RECORD_OVERHEAD + len(text)
            channel_id = self._writer.register_channel(
                topic, MessageEncoding.CDR, self._schemas[name],
                {'offered_qos_profiles': offered_qos_profiles_yaml})
            self._chunk_bytes += _RECORD_OVERHEAD + len(topic) + len(offered_qos_profiles_yaml)
            self._channels[topic] = (channel_id, name)
            self._sequences[channel_id] = 0
            return channel_id

    def write(self, channel_id: int, data: bytes, log_time_ns: int,
              publish_time_ns: Optional[int] = None) -> None:
        """
        Record one serialized message.

        Parameters
        ----------
        channel_id : int
            From :meth:`add_channel`.
        data : bytes
            The CDR-serialized message (``rclpy.serialization.serialize_message``).
        log_time_ns : int
            Receive time, nanoseconds since the epoch.
        publish_time_ns : int, optional
            Publish time (header stamp), nanoseconds; default ``log_time_ns``.

        Raises
        ------
        RecordingError
            On an I/O error while a finished chunk is written, or if the recorder has failed
            or is closed.
        ValueError
            If the channel id is unknown.

        """
        with self._lock:
            if self._error is not None or self._closed:
                self._check_usable()
            sequence = self._sequences.get(channel_id)
            if sequence is None:
                raise ValueError(f'unknown channel id {channel_id}')
            self._sequences[channel_id] = sequence + 1
            self._writer.add_message(
                channel_id, log_time_ns, data,
                log_time_ns if publish_time_ns is None else publish_time_ns, sequence + 1)
            self._message_count += 1
            now = self._clock()
            if self._chunk_start is None:
                self._chunk_start = now
            self._chunk_bytes += _MESSAGE_OVERHEAD + len(data)
            if self._chunk_bytes >= self._chunk_size or now - self._chunk_start >= self._max_age:
                self._finish_chunk()

    def _finish_chunk(self) -> None:
        try:
            self._writer.flush()
        except OSError as exc:
            raise self._fail(exc) from exc
        self._good_offset = self._stream.tell()
        self._chunk_bytes = 0
        self._chunk_start = None

    def flush_if_due(self) -> None:
        """
        Write out the current chunk if its first message is older than ``max_chunk_age_s``.

        :meth:`write` does this itself; call this from a timer (e.g. 1 Hz) when messages may
        stop arriving, so that the last ones reach the file without waiting for more.

        Raises
        ------
        RecordingError
            On an I/O error, or if the recorder has failed or is closed.

        """
        with self._lock:
            self._check_usable()
            if (self._chunk_start is not None
                    and self._clock() - self._chunk_start >= self._max_age):
                self._finish_chunk()

    def flush(self) -> None:
        """Write out the current chunk (if any) and flush the file; raises as :meth:`write`."""
        with self._lock:
            self._check_usable()
            self._finish_chunk()

    def add_metadata(self, name: str, data: Mapping[str, str]) -> str:
        """
        Write an MCAP metadata record at once (outside the chunks) and flush the file.

        Record names are kept unique (``pymcap-cli doctor`` warns about duplicates): the
        second record named ``name`` is stored as ``name#2``, the third as ``name#3``, and so
        on (:func:`unique_metadata_name`); :meth:`mount_analysis.logs.reader.Log.metadata_records`
        gathers them again in order.  So the parameters can be recorded at the start and after
        every change under one name.

        Parameters
        ----------
        name : str
            Record name, e.g. ``'mount_analysis/parameters'``.
        data : mapping of str to str
            The key-value pairs (serialize structured values, e.g. as JSON).

        Returns
        -------
        str
            The name the record was stored under.

        Raises
        ------
        TypeError
            If a key or value is not a string.
        RecordingError
            On an I/O error, or if the recorder has failed or is closed.

        """
        if not all(isinstance(k, str) and isinstance(v, str) for k, v in data.items()):
            raise TypeError('metadata keys and values must be strings')
        with self._lock:
            self._check_usable()
            stored = unique_metadata_name(name, self._metadata_counts)
            try:
                self._writer.add_metadata(stored, dict(data))
                self._stream.flush()
            except OSError as exc:
                raise self._fail(exc) from exc
            self._good_offset = self._stream.tell()
            return stored

    def close(self) -> None:
        """
        Finish the file (last chunk, summary, footer), fsync and close it; idempotent.

        After a failure it writes nothing more and cuts the file back to the last complete
        record (through its descriptor, not its name), leaving a truncated but readable log.

        Raises
        ------
        RecordingError
            If finishing the file fails now (the error of an earlier failure is not raised
            again).

        """
        with self._lock:
            if self._closed:
                return
            self._closed = True
            new_error = None
            if self._error is None:
                try:
                    self._writer.finish()
                    self._stream.flush()
                    os.fsync(self._stream.fileno())
                    self._stream.close()
                    return
                except OSError as exc:
                    new_error = self._fail(exc)
            _cut_and_close(self._stream, self._good_offset)
            if new_error is not None:
                raise new_error

    def file_removed(self) -> bool:
        """
        Whether the file being written no longer has a name (deleted, or its directory).

        Asked of the open file itself (``fstat``: no link count), never of :attr:`path`.
        """
        with self._lock:
            if self._closed:
                return False
            try:
                return os.fstat(self._stream.fileno()).st_nlink == 0
            except (OSError, AttributeError, ValueError):
                return False


def _cut_and_close(stream: BinaryIO, size: int) -> None:
    """
    Cut an open file back to ``size`` bytes through its descriptor, then close it.

    Never by name: a link swapped in at the path meanwhile cannot lead the cut elsewhere.
    Bytes still buffered (the write that failed) are dropped, not written after the cut.
    """
    try:
        stream.flush()
    except (OSError, ValueError):
        pass
    try:
        os.ftruncate(stream.fileno(), size)
    except (OSError, AttributeError, ValueError):
        try:
            stream.truncate(size)
        except (OSError, ValueError):
            pass
    raw = getattr(stream, 'raw', None)
    try:
        if raw is not None:
            raw.close()  # the buffer then closes without writing what it still holds
        stream.close()
    except (OSError, ValueError):
        pass
