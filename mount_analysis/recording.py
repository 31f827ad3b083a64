"""
MCAP writing and reading of ROS 2 logs, without ROS.

Writing: :class:`McapRecorder` writes an MCAP file with the ``ros2`` profile the way rosbag2
does (schema ``pkg/msg/Type``, schema encoding ``ros2msg`` with the full concatenated definition
from :func:`message_definition`, message encoding ``cdr``, channel metadata
``offered_qos_profiles`` from :func:`offered_qos_profiles_yaml`).  Chunks are bounded in size
and in age, and every finished chunk is flushed to the operating system, so that after the
process is killed (SIGKILL) a streaming reader still finds everything up to about
``max_chunk_age_s`` before the kill.

Reading: :func:`read_log` reads a complete or a truncated file in one streaming pass and returns
a :class:`Log` (channels, messages per topic, metadata records, time span, ``truncated`` and a
list of problems).  CDR payloads are decoded on demand with ``mcap_ros2`` (mcap-ros2-support).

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

from dataclasses import dataclass, field
import datetime
import functools
import heapq
import io
import os
from pathlib import Path
import re
import struct
import sys
import threading
import time
from typing import Any, Callable, Iterable, Iterator, Mapping, NamedTuple, Optional, Sequence

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Header, Message, Metadata, Schema
from mcap.stream_reader import breakup_chunk
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import CompressionType, IndexType, LIBRARY_IDENTIFIER, Writer
from mcap_ros2.decoder import DecoderFactory

MCAP_MAGIC = b'\x89MCAP0\r\n'
DEFINITION_SEPARATOR = '=' * 80
DEFAULT_CHUNK_SIZE = 256 * 1024
LIBRARY = f'mount_analysis.recording; {LIBRARY_IDENTIFIER}'

PRIMITIVE_TYPES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'})

_COMPRESSIONS = {
    'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4, 'none': CompressionType.NONE}
_NAME = r'[A-Za-z][A-Za-z0-9_]*'
_TYPE_NAME_RE = re.compile(rf'^({_NAME})/(?:msg/)?({_NAME})$')
# An MCAP Message record: opcode (1) + length (8) + channel, sequence, two times (22) + data.
_MESSAGE_OVERHEAD = 31
# A Header, Schema or Channel record in a chunk is counted with this much framing.
_RECORD_OVERHEAD = 64
_INFINITE_DURATION_NS = 9223372036854775807


class RecordingError(OSError):
    """Creating or writing an MCAP recording failed (unwritable path, full disk, ...)."""


class LogError(ValueError):
    """A file cannot be read as an MCAP log (not an MCAP file, empty, undecodable message)."""


# --------------------------------------------------------------------------------------------
# Message definitions


def _split_type_name(type_name: str) -> tuple[str, str]:
    match = _TYPE_NAME_RE.match(type_name)
    if match is None:
        raise ValueError(
            f'message type {type_name!r} is not of the form pkg/msg/Type or pkg/Type')
    return match.group(1), match.group(2)


def schema_name(type_name: str) -> str:
    """
    Return the schema name rosbag2 writes for a message type: ``pkg/msg/Type``.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type`` or ``pkg/Type``.

    Returns
    -------
    str
        ``pkg/msg/Type``.

    Raises
    ------
    ValueError
        If the name is not a ROS message type name.

    """
    package, name = _split_type_name(type_name)
    return f'{package}/msg/{name}'


def default_search_paths() -> list[str]:
    """
    Return the directories searched for ``.msg`` files when no search path is given.

    These are the entries of ``AMENT_PREFIX_PATH`` (a sourced ROS installation or colcon
    workspace) followed by ``sys.prefix`` (a virtual environment with the ROS PyPI wheels, which
    install ``share/<pkg>/msg/*.msg`` there).

    Returns
    -------
    list[str]
        Prefix directories, without duplicates, in search order.

    """
    entries = os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) + [sys.prefix]
    return list(dict.fromkeys(entry for entry in entries if entry))


def _find_msg_file(package: str, name: str, search_paths: Sequence[str]) -> Path:
    for root in search_paths:
        for candidate in (Path(root, 'share', package, 'msg', f'{name}.msg'),
                          Path(root, package, 'msg', f'{name}.msg')):
            if candidate.is_file():
                return candidate
    raise LookupError(
        f'no definition of {package}/msg/{name}: {package}/msg/{name}.msg is in none of '
        f'{list(search_paths)} (searched <dir>/share/{package}/msg and <dir>/{package}/msg)')


def _field_dependencies(text: str, package: str) -> list[str]:
    """Return the sorted non-builtin field types of a .msg text as ``pkg/Type`` names."""
    dependencies = set()
    for line in text.splitlines():
        line = line.strip()
        if not line or line.startswith('#'):
            continue
        token = re.split(r'[\[<\s=]', line, maxsplit=1)[0]
        if token in PRIMITIVE_TYPES:
            continue
        if '/' not in token:
            token = 'std_msgs/Header' if token == 'Header' else f'{package}/{token}'
        dependencies.add('/'.join(_split_type_name(token)))
    return sorted(dependencies)


@functools.lru_cache(maxsize=None)
def _cached_definition(package: str, name: str, search_paths: tuple[str, ...]) -> str:
    seen: set[str] = set()

    def expand(pkg: str, msg: str) -> str:
        text = _find_msg_file(pkg, msg, search_paths).read_text(encoding='utf-8')
        parts = [text]
        for dependency in _field_dependencies(text, pkg):
            if dependency not in seen:
                seen.add(dependency)
                parts.append(f'\n{DEFINITION_SEPARATOR}\nMSG: {dependency}\n')
                parts.append(expand(*dependency.split('/')))
        return ''.join(parts)

    return expand(package, name)


def message_definition(type_name: str, search_paths: Optional[Sequence[str]] = None) -> str:
    """
    Return the full concatenated ``ros2msg`` definition of a message type, as rosbag2 writes it.

    The text of the type's ``.msg`` file comes first, verbatim (comments and constants
    included); then, for every nested non-builtin type, recursively and each once, depth first
    with the dependencies of each type in sorted order: a newline, a line of 80 ``=``, a line
    ``MSG: pkg/Type`` and that type's ``.msg`` text.  Field types without a package are taken
    from the package of the message that uses them (``Header`` means ``std_msgs/Header``).
    This is the layout of rosbag2's ``LocalMessageDefinitionSource``, and what ``mcap_ros2``,
    Foxglove and ``ros2 bag`` parse.  Results are cached.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type`` or ``pkg/Type``.
    search_paths : sequence of str, optional
        Directories holding ``share/<pkg>/msg/<Type>.msg`` (install prefixes) or
        ``<pkg>/msg/<Type>.msg`` (share directories).  Default: :func:`default_search_paths`.

    Returns
    -------
    str
        The concatenated definition.

    Raises
    ------
    ValueError
        If ``type_name`` is not a message type name.
    LookupError
        If the ``.msg`` file of the type or of a nested type is not found.

    """
    package, name = _split_type_name(type_name)
    paths = tuple(default_search_paths() if search_paths is None else search_paths)
    return _cached_definition(package, name, paths)


def _duration_yaml(value: Any) -> list[str]:
    if value is None:
        nanoseconds = _INFINITE_DURATION_NS
    else:
        nanoseconds = int(getattr(value, 'nanoseconds', value))
    seconds, rest = divmod(nanoseconds, 1_000_000_000)
    return [f'    sec: {seconds}', f'    nsec: {rest}']


def _policy_name(value: Any) -> str:
    return str(getattr(value, 'name', value)).lower()


def offered_qos_profiles_yaml(profiles: Iterable[Any]) -> str:
    """
    Return the ``offered_qos_profiles`` channel metadata string that rosbag2 (Jazzy) writes.

    rosbag2 stores the publishers' QoS profiles as a YAML sequence (its format version 9:
    policies as lower-case names, durations as ``sec``/``nsec``).  This makes the same text.

    Parameters
    ----------
    profiles : iterable
        One item per publisher: an ``rclpy.qos.QoSProfile`` or any object or mapping with
        the fields ``history``, ``depth``, ``reliability``, ``durability``, ``deadline``,
        ``lifespan``, ``liveliness``, ``liveliness_lease_duration`` and
        ``avoid_ros_namespace_conventions``.  Policies may be enums (their ``name`` is used)
        or strings such as ``'keep_last'``; durations may be ``rclpy.duration.Duration``,
        integer nanoseconds, or None for infinite.  Missing fields take rclpy's defaults.

    Returns
    -------
    str
        The YAML text; an empty string for no profiles.

    """
    defaults = {
        'history': 'keep_last', 'depth': 10, 'reliability': 'reliable',
        'durability': 'volatile', 'deadline': 0, 'lifespan': 0, 'liveliness': 'automatic',
        'liveliness_lease_duration': 0, 'avoid_ros_namespace_conventions': False}
    lines = []
    for profile in profiles:
        def get(key: str) -> Any:
            if isinstance(profile, Mapping):
                return profile.get(key, defaults[key])
            return getattr(profile, key, defaults[key])
        lines += [
            f'- history: {_policy_name(get("history"))}',
            f'  depth: {int(get("depth"))}',
            f'  reliability: {_policy_name(get("reliability"))}',
            f'  durability: {_policy_name(get("durability"))}',
            '  deadline:', *_duration_yaml(get('deadline')),
            '  lifespan:', *_duration_yaml(get('lifespan')),
            f'  liveliness: {_policy_name(get("liveliness"))}',
            '  liveliness_lease_duration:', *_duration_yaml(get('liveliness_lease_duration')),
            '  avoid_ros_namespace_conventions: '
            f'{"true" if get("avoid_ros_namespace_conventions") else "false"}']
    return '\n'.join(lines)


# --------------------------------------------------------------------------------------------
# Writing


def _unique_metadata_name(name: str, counts: dict[str, int]) -> str:
    """Return ``name`` the first time, then ``name#2``, ``name#3``, ... (counts is updated)."""
    count = counts.get(name, 0) + 1
    counts[name] = count
    return name if count == 1 else f'{name}#{count}'


def _timestamped_file(directory: str) -> tuple[str, io.BufferedWriter]:
    """Create a new ``mount_analysis_YYYYmmdd_HHMMSS[_N].mcap`` in a directory."""
    stem = datetime.datetime.now().strftime('mount_analysis_%Y%m%d_%H%M%S')
    for suffix in ['', *(f'_{n}' for n in range(2, 1000))]:
        path = os.path.join(directory, f'{stem}{suffix}.mcap')
        try:
            return path, open(path, 'xb')
        except FileExistsError:
            continue
    raise FileExistsError(f'too many recordings named {stem}_N.mcap in {directory}')


class McapRecorder:
    """
    Write ROS 2 messages (CDR bytes) to an MCAP file that rosbag2, Foxglove and mcap read.

    The file is created at once.  Messages are grouped in compressed chunks; a chunk is
    written out and flushed to the operating system when it holds about ``chunk_size``
    uncompressed bytes or when its first message is ``max_chunk_age_s`` old (checked at every
    :meth:`write` and :meth:`flush_if_due`), so a process killed with SIGKILL leaves a file
    whose complete chunks a streaming reader (:func:`read_log`) reads.  :meth:`close` writes
    the summary and the footer; the methods are thread safe.

    On an I/O error (full disk, file size limit, removed device) the recorder raises
    :class:`RecordingError` once and enters a failed state: :attr:`error` holds that error and
    every later :meth:`write`, :meth:`add_channel`, :meth:`add_metadata` or :meth:`flush`
    raises a :class:`RecordingError` at once, without touching the file.  :meth:`close` then
    cuts the file back to the end of the last chunk (or metadata record) that was written
    completely, so that everything written before the error stays readable.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write (an existing file is replaced), or an existing directory in which a
        new ``mount_analysis_YYYYmmdd_HHMMSS.mcap`` (local time; ``_2``, ``_3``, ... appended
        if taken) is created.  :attr:`path` tells the file.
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
                 clock: Callable[[], float] = time.monotonic) -> None:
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
            if os.path.isdir(target):
                target, stream = _timestamped_file(target)
            else:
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
            The full concatenated definition; default :func:`message_definition` of the type.
        offered_qos_profiles_yaml : str
            Text from :func:`offered_qos_profiles_yaml`; empty if unknown.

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
        """
        Write out the current chunk now (if it has messages) and flush the file.

        Raises
        ------
        RecordingError
            On an I/O error, or if the recorder has failed or is closed.

        """
        with self._lock:
            self._check_usable()
            self._finish_chunk()

    def add_metadata(self, name: str, data: Mapping[str, str]) -> str:
        """
        Write an MCAP metadata record at once (outside the chunks) and flush the file.

        Record names are kept unique (``pymcap-cli doctor`` warns about duplicates): the
        second record named ``name`` is stored as ``name#2``, the third as ``name#3``, and so
        on; :meth:`Log.metadata_records` gathers them again in order.  So the parameters can be
        recorded at the start and after every change under one name.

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
            stored = _unique_metadata_name(name, self._metadata_counts)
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
        record, leaving a truncated but readable log.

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
            try:
                self._stream.close()
            except OSError:
                pass
            try:
                if os.path.isfile(self._path):
                    os.truncate(self._path, self._good_offset)
            except OSError:
                pass
            if new_error is not None:
                raise new_error


# --------------------------------------------------------------------------------------------
# Reading


@dataclass
class ChannelInfo:
    """
    One channel (topic) of a log.

    Attributes
    ----------
    id : int
        The MCAP channel id.
    topic : str
        Topic name.
    type_name : str
        Schema name, ``pkg/msg/Type`` for ROS 2 logs.
    schema_encoding : str
        ``ros2msg`` for ROS 2 logs.
    message_encoding : str
        ``cdr`` for ROS 2 logs.
    definition : str
        The schema text (the concatenated message definition).
    qos : str
        The channel's ``offered_qos_profiles`` metadata (YAML), empty if absent.
    metadata : dict of str to str
        All channel metadata.
    count : int
        Messages read on this channel.

    """

    id: int
    topic: str
    type_name: str
    schema_encoding: str
    message_encoding: str
    definition: str
    qos: str
    metadata: dict[str, str]
    count: int = 0
    _decoder: Optional[Callable[[bytes], Any]] = field(default=None, repr=False)
    _decoder_problem: str = field(default='', repr=False)

    @property
    def decodable(self) -> bool:
        """Whether :meth:`decode` can decode this channel's messages."""
        return self._decoder is not None

    def decode(self, data: bytes) -> Any:
        """
        Decode one message payload of this channel.

        Parameters
        ----------
        data : bytes
            The raw payload.

        Returns
        -------
        object
            The message as an ``mcap_ros2`` object with the message's fields as attributes.

        Raises
        ------
        LogError
            If the channel cannot be decoded (schema encoding, bad definition) or the payload
            is not a valid message.

        """
        if self._decoder is None:
            raise LogError(f'messages on {self.topic} cannot be decoded: '
                           f'{self._decoder_problem}')
        try:
            return self._decoder(data)
        except Exception as exc:  # a corrupt payload can fail anywhere in the decoder
            raise LogError(f'a message on {self.topic} ({self.type_name}) cannot be '
                           f'decoded: {exc}') from exc


class LogMessage(NamedTuple):
    """One recorded message: times in nanoseconds, the raw payload, and its channel."""

    log_time_ns: int
    publish_time_ns: int
    sequence: int
    data: bytes
    channel: ChannelInfo

    def decode(self) -> Any:
        """Return the decoded message (see :meth:`ChannelInfo.decode`)."""
        return self.channel.decode(self.data)


@dataclass
class Log:
    """
    The content of an MCAP log, as returned by :func:`read_log`.

    Attributes
    ----------
    path : str
        The file read.
    profile : str
        The MCAP profile (``ros2``), empty if the header is missing.
    library : str
        The writing library named in the header.
    channels : dict of str to ChannelInfo
        Channels by topic, in the order they appear.
    messages : dict of str to list of LogMessage
        The messages of each topic (only the topics asked for), in file order.
    metadata : dict of str to dict
        The metadata records by stored name, in file order (a name repeated in the file is
        renamed ``name#2``, ``name#3``, ... as :meth:`McapRecorder.add_metadata` does).
    truncated : bool
        True if the file has no footer (the writer was killed or failed): everything before
        the first incomplete record was read.
    problems : list of str
        What could not be read or decoded, in words.
    start_ns, end_ns : int or None
        Smallest and largest log time of all messages read, None for no messages.
    bytes_read : int
        Bytes up to the end of the last complete record (the file size for a complete file).
    file_size : int
        Size of the file.

    """

    path: str
    profile: str = ''
    library: str = ''
    channels: dict[str, ChannelInfo] = field(default_factory=dict)
    messages: dict[str, list[LogMessage]] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    truncated: bool = False
    problems: list[str] = field(default_factory=list)
    start_ns: Optional[int] = None
    end_ns: Optional[int] = None
    bytes_read: int = 0
    file_size: int = 0

    @property
    def message_count(self) -> int:
        """Messages read on all channels (also those not kept)."""
        return sum(channel.count for channel in self.channels.values())

    @property
    def duration_s(self) -> float:
        """Time from the first to the last message, seconds (0 without messages)."""
        if self.start_ns is None or self.end_ns is None:
            return 0.0
        return (self.end_ns - self.start_ns) * 1e-9

    def metadata_records(self, name: str) -> list[dict[str, str]]:
        """
        Return the records named ``name``, ``name#2``, ``name#3``, ... in file order.

        Parameters
        ----------
        name : str
            The name given to :meth:`McapRecorder.add_metadata`.

        Returns
        -------
        list of dict
            Empty if there is none.

        """
        pattern = re.compile(rf'{re.escape(name)}(#\d+)?')
        return [data for key, data in self.metadata.items() if pattern.fullmatch(key)]

    def iter_messages(self) -> Iterator[LogMessage]:
        """Yield the kept messages of all topics merged in log-time order."""
        return heapq.merge(*self.messages.values(), key=lambda message: message.log_time_ns)

    def decoded(self, topic: str) -> list[tuple[int, int, Any]]:
        """
        Return ``(log_time_ns, publish_time_ns, message)`` of every kept message of a topic.

        Parameters
        ----------
        topic : str
            A topic of :attr:`messages`.

        Returns
        -------
        list of tuple
            In file order.

        Raises
        ------
        KeyError
            If the topic was not read.
        LogError
            If a message cannot be decoded.

        """
        return [(m.log_time_ns, m.publish_time_ns, m.decode()) for m in self.messages[topic]]


class _LogBuilder:
    """Collects the records of one streaming pass into a :class:`Log`."""

    def __init__(self, log: Log, topics: Optional[set[str]]) -> None:
        self.log = log
        self.topics = topics
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, ChannelInfo] = {}
        self.kept: dict[int, list[LogMessage]] = {}
        self.unknown_channel_messages = 0
        self.metadata_counts: dict[str, int] = {}
        self.factory = DecoderFactory()

    def schema(self, schema: Schema) -> None:
        self.schemas.setdefault(schema.id, schema)

    def channel(self, record: Channel) -> None:
        if record.id in self.channels:
            return
        schema = self.schemas.get(record.schema_id)
        info = ChannelInfo(
            id=record.id, topic=record.topic,
            type_name=schema.name if schema else '',
            schema_encoding=schema.encoding if schema else '',
            message_encoding=record.message_encoding,
            definition=schema.data.decode('utf-8', 'replace') if schema else '',
            qos=record.metadata.get('offered_qos_profiles', ''),
            metadata=dict(record.metadata))
        if schema is None:
            info._decoder_problem = f'its schema (id {record.schema_id}) is missing'
        elif (schema.encoding != SchemaEncoding.ROS2
                or record.message_encoding != MessageEncoding.CDR):
            info._decoder_problem = (
                f'schema encoding {schema.encoding!r} with message encoding '
                f'{record.message_encoding!r} is not supported (only ros2msg with cdr)')
        else:
            try:
                info._decoder = self.factory.decoder_for(record.message_encoding, schema)
            except Exception as exc:  # the definition parser raises many kinds of errors
                info._decoder_problem = f'its definition of {schema.name} cannot be parsed: {exc}'
        if record.topic in self.log.channels:
            self.log.problems.append(
                f'topic {record.topic} has more than one channel (ids '
                f'{self.log.channels[record.topic].id} and {record.id})')
        self.channels[record.id] = info
        self.log.channels[record.topic] = info
        if self.topics is None or record.topic in self.topics:
            self.kept[record.id] = self.log.messages.setdefault(record.topic, [])

    def message(self, record: Message) -> None:
        info = self.channels.get(record.channel_id)
        if info is None:
            self.unknown_channel_messages += 1
            return
        info.count += 1
        log = self.log
        if log.start_ns is None or record.log_time < log.start_ns:
            log.start_ns = record.log_time
        if log.end_ns is None or record.log_time > log.end_ns:
            log.end_ns = record.log_time
        kept = self.kept.get(record.channel_id)
        if kept is not None:
            kept.append(LogMessage(record.log_time, record.publish_time, record.sequence,
                                   record.data, info))

    def finish(self) -> Log:
        if self.unknown_channel_messages:
            self.log.problems.append(
                f'{self.unknown_channel_messages} messages on unknown channels were skipped')
        for info in self.log.channels.values():
            if info._decoder is None:
                self.log.problems.append(
                    f'messages on {info.topic} ({info.count}) are kept raw: '
                    f'{info._decoder_problem}')
        return self.log


def _parse(record_type: Any, body: bytes) -> Any:
    return record_type.read(ReadDataStream(io.BytesIO(body)))


def read_log(path: str | os.PathLike, *, topics: Optional[Iterable[str]] = None,
             progress: Optional[Callable[[int, int], None]] = None) -> Log:
    """
    Read an MCAP log in one streaming pass, also when it is truncated.

    The reader does not need the summary or the footer: a file whose writer was killed is read
    up to its first incomplete record and reported with ``truncated=True``.  A chunk that is
    corrupt (CRC, compression) is skipped and reported in ``problems``; so are channels whose
    messages cannot be decoded (they stay available as raw bytes).

    Parameters
    ----------
    path : str or os.PathLike
        The MCAP file.
    topics : iterable of str, optional
        Keep the messages of these topics only (all topics are still counted); default all.
    progress : callable, optional
        Called as ``progress(bytes_read, file_size)`` about every MiB and at the end.

    Returns
    -------
    Log
        Channels, messages, metadata, time span, truncation and problems.

    Raises
    ------
    LogError
        If the file is empty or not an MCAP file.
    OSError
        If the file cannot be opened.

    """
    target = os.fspath(path)
    log = Log(path=target)
    builder = _LogBuilder(log, None if topics is None else set(topics))
    with open(target, 'rb') as stream:
        size = os.fstat(stream.fileno()).st_size
        magic = stream.read(len(MCAP_MAGIC))
        if not magic:
            raise LogError(f'{target} is empty, not an MCAP file')
        if magic != MCAP_MAGIC:
            raise LogError(f'{target} is not an MCAP file (it does not start with the MCAP '
                           'magic bytes)')
        offset = len(MCAP_MAGIC)
        reported = 0
        footer = False
        while not footer:
            head = stream.read(9)
            if len(head) < 9:
                break
            opcode, length = struct.unpack('<BQ', head)
            body = stream.read(length) if length <= size - offset - 9 else b''
            if len(body) < length:
                break
            footer = _read_record(builder, opcode, body, offset)
            offset += 9 + length
            if progress is not None and offset - reported >= 1 << 20:
                progress(offset, size)
                reported = offset
        if footer:
            if stream.read(len(MCAP_MAGIC)) == MCAP_MAGIC:
                offset += len(MCAP_MAGIC)
            else:
                log.problems.append('the footer is not followed by the closing MCAP magic')
    log.bytes_read, log.file_size = offset, size
    if not footer:
        log.truncated = True
        log.problems.append(
            f'the file is truncated (no footer; the writer was killed or failed): read up to '
            f'byte {offset} of {size}')
    if progress is not None:
        progress(size, size)
    return builder.finish()


def _opcode_name(opcode: int) -> str:
    try:
        return Opcode(opcode).name
    except ValueError:
        return f'opcode 0x{opcode:02x}'


def _read_record(builder: _LogBuilder, opcode: int, body: bytes, offset: int) -> bool:
    """Handle one top-level record; return True for the footer."""
    log = builder.log
    try:
        if opcode == Opcode.HEADER:
            header = _parse(Header, body)
            log.profile, log.library = header.profile, header.library
        elif opcode == Opcode.SCHEMA:
            builder.schema(_parse(Schema, body))
        elif opcode == Opcode.CHANNEL:
            builder.channel(_parse(Channel, body))
        elif opcode == Opcode.MESSAGE:
            builder.message(Message.read(ReadDataStream(io.BytesIO(body)), len(body)))
        elif opcode == Opcode.METADATA:
            metadata = _parse(Metadata, body)
            name = metadata.name
            while name in log.metadata:
                name = _unique_metadata_name(metadata.name, builder.metadata_counts)
            builder.metadata_counts.setdefault(name, 1)
            log.metadata[name] = dict(metadata.metadata)
        elif opcode == Opcode.CHUNK:
            for record in breakup_chunk(_parse(Chunk, body), validate_crc=True):
                if isinstance(record, Message):
                    builder.message(record)
                elif isinstance(record, Schema):
                    builder.schema(record)
                elif isinstance(record, Channel):
                    builder.channel(record)
        return opcode == Opcode.FOOTER
    except Exception as exc:  # corrupt bytes can fail in struct, zstd, lz4, utf-8 or CRC
        log.problems.append(f'the {_opcode_name(opcode)} record at byte {offset} is corrupt '
                            f'and was skipped: {exc}')
        return False
