"""
MCAP reading of ROS 2 logs, without ROS.

:func:`read_log` reads a complete or a truncated file in one streaming pass and returns a
:class:`Log` (channels, messages per topic, metadata records, time span, ``truncated`` and a
list of problems).  CDR payloads are decoded on demand with ``mcap_ros2``
(mcap-ros2-support).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import heapq
import io
import os
import re
import struct
from typing import Any, Callable, Iterable, Iterator, NamedTuple, Optional

from mcap.opcode import Opcode
from mcap.records import Channel, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap_ros2.decoder import DecoderFactory
from mount_analysis.logs.chunk_bound import chunk_header, oversized_chunk
from mount_analysis.logs.writer import unique_metadata_name

MCAP_MAGIC = b'\x89MCAP0\r\n'
# An empty footer and the closing magic: what ends the one-record stream _records parses.
_STREAM_END = struct.pack('<BQQQI', Opcode.FOOTER, 20, 0, 0, 0) + MCAP_MAGIC


class LogError(ValueError):
    """A file cannot be read as an MCAP log (not an MCAP file, empty, undecodable message)."""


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
        renamed ``name#2``, ``name#3``, ... as
        :meth:`mount_analysis.logs.writer.McapRecorder.add_metadata` does).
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
            The name given to :meth:`mount_analysis.logs.writer.McapRecorder.add_metadata`.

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

    def __init__(self, log: Log, topics: Optional[set[str]],
                 visit: Optional[Callable[[LogMessage], None]] = None) -> None:
        self.log = log
        self.topics = topics
        self.visit = visit
        self.visit_error: Optional[BaseException] = None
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
            message = LogMessage(record.log_time, record.publish_time, record.sequence,
                                 record.data, info)
            if self.visit is None:
                kept.append(message)
            else:
                try:
                    self.visit(message)
                except Exception as error:
                    self.visit_error = error
                    raise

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


def _records(opcode: int, body: bytes) -> list[Any]:
    """
    Parse one top-level record with mcap's public :class:`StreamReader` (chunk CRC checked).

    A chunk gives the schemas, channels and messages it holds (all or, when corrupt, an
    exception); any other record gives itself.  The file is framed here, one record at a
    time, so that a truncated file is read up to its last complete record and a corrupt
    chunk is skipped instead of ending the read.
    """
    frame = struct.pack('<BQ', opcode, len(body)) + body + _STREAM_END
    reader = StreamReader(io.BytesIO(frame), skip_magic=True, validate_crcs=True)
    return [record for record in reader.records if not isinstance(record, Footer)]


def read_log(path: str | os.PathLike, *, topics: Optional[Iterable[str]] = None,
             progress: Optional[Callable[[int, int], None]] = None,
             visit: Optional[Callable[[LogMessage], None]] = None) -> Log:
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
    visit : callable, optional
        Called with each message of the kept topics, in file order, instead of keeping it
        (:attr:`Log.messages` then holds empty lists): a pass whose memory does not grow
        with the file.  An exception it raises ends the pass and propagates.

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
    builder = _LogBuilder(log, None if topics is None else set(topics), visit)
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


# The top-level records a log's reading needs; the indexes and the summary are not read.
_READ_OPCODES = frozenset({Opcode.HEADER, Opcode.SCHEMA, Opcode.CHANNEL, Opcode.MESSAGE,
                           Opcode.METADATA, Opcode.CHUNK})


def _read_record(builder: _LogBuilder, opcode: int, body: bytes, offset: int) -> bool:
    """Handle one top-level record; return True for the footer."""
    log = builder.log
    try:
        if opcode == Opcode.FOOTER:
            return True
        if opcode not in _READ_OPCODES:
            return False
        if opcode == Opcode.CHUNK:
            refusal = oversized_chunk(chunk_header(body), offset)
            if refusal is not None:
                raise LogError(refusal)
        for record in _records(opcode, body):
            if isinstance(record, Message):
                builder.message(record)
            elif isinstance(record, Schema):
                builder.schema(record)
            elif isinstance(record, Channel):
                builder.channel(record)
            elif isinstance(record, Header):
                log.profile, log.library = record.profile, record.library
            elif isinstance(record, Metadata):
                name = record.name
                while name in log.metadata:
                    name = unique_metadata_name(record.name, builder.metadata_counts)
                builder.metadata_counts.setdefault(name, 1)
                log.metadata[name] = dict(record.metadata)
        return False
    except LogError:
        raise
    except Exception as exc:  # corrupt bytes can fail in struct, zstd, lz4, utf-8 or CRC
        if builder.visit_error is not None:
            raise builder.visit_error from None
        log.problems.append(f'the {_opcode_name(opcode)} record at byte {offset} is corrupt '
                            f'and was skipped: {exc}')
        return False
