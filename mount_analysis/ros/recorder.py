"""
The node's MCAP recording: rclpy messages in, a self-describing log out.

:class:`NodeRecorder` is all the node knows of recording.  The node calls

- :meth:`NodeRecorder.start` at start-up (``record.path``) and from ``~/record`` true,
  :meth:`NodeRecorder.stop` from ``~/record`` false, :meth:`NodeRecorder.close` at shutdown;
- :meth:`NodeRecorder.record` with the publisher or subscription and the message, where a
  message is received (the torque, before it is simulated) or published;
- :meth:`NodeRecorder.model_changed` after an accepted parameter change and
  :meth:`NodeRecorder.reset` after ``~/reset``;
- :meth:`NodeRecorder.flush_if_due` from a 1 Hz timer;
- :meth:`NodeRecorder.diagnostic_values` for ``/diagnostics``.

Each topic gets a channel the first time a message of it is recorded: schema ``pkg/msg/Type``
(``ros2msg``, the full concatenated definition), message encoding ``cdr`` (the bytes of
``rclpy.serialization.serialize_message``), channel metadata ``offered_qos_profiles`` from the
entity's QoS.  Log time is the node clock when the message is recorded (the receive time),
publish time its header stamp (the log time for messages without a header).  The metadata
records (:mod:`mount_analysis.logs.format` describes them) carry the package version, the
topics by role, the full parameter set with the modes and TRA documents at the start and after
every accepted change, and the resets.  The last message of a transient-local publisher
(``~/modes``) is recorded again at every start, as a late-joining subscriber would get it.

Errors: a path that cannot be written, a full disk or any other I/O error is logged once as an
error, kept for diagnostics (:attr:`NodeRecorder.last_error`, ``recording: failed``) and stops
the recording; the file keeps everything written before the error, and the node goes on
simulating.  A file that loses its name while recorded (deleted, or its directory) is found
at the next :meth:`NodeRecorder.flush_if_due` (asked of the open file, never of its path) and
stops the recording the same way: the ``recording`` status of ``/diagnostics`` is then ERROR
with the reason; a stop message never names a file that no longer exists.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping, Optional

import rclpy.logging
from rclpy.qos import DurabilityPolicy
from rclpy.serialization import serialize_message

from mount_analysis import __version__
from mount_analysis.analysis import Analysis
from mount_analysis.documents import modes_document, tra_document
from mount_analysis.logs.format import INFO_RECORD, info_metadata, MODEL_RECORD
from mount_analysis.logs.format import MODEL_PARAMETERS_KEY, model_metadata
from mount_analysis.logs.format import model_parameters, RESET_RECORD
from mount_analysis.params import Configuration
from mount_analysis.logs.target import create_recording_file
from mount_analysis.logs.writer import McapRecorder, RecordingError
from mount_analysis.logs.schemas import offered_qos_profiles_yaml
from mount_analysis.simulation import header_stamp_ns, Simulation

MAX_CHUNK_AGE_S = 0.5


def type_name(message_type: Any) -> str:
    """
    Return ``pkg/msg/Type`` of an rclpy message class.

    Parameters
    ----------
    message_type : type
        A generated message class, e.g. ``sensor_msgs.msg.JointState``.

    Returns
    -------
    str
        e.g. ``sensor_msgs/msg/JointState``.

    """
    return f'{message_type.__module__.split(".")[0]}/msg/{message_type.__name__}'


def _header_stamp_ns(message: Any) -> Optional[int]:
    """Return a message's header stamp (ns), or None for a message without a header."""
    stamp = getattr(getattr(message, 'header', None), 'stamp', None)
    return None if stamp is None else header_stamp_ns(message)


class NodeRecorder:
    """
    Record the node's topics and model to MCAP files, one file per start.

    Parameters
    ----------
    node : rclpy.node.Node
        The node: its logger, clock and name are used.
    simulation : Simulation
        The node's simulation (its state is stored at every start).
    configuration : callable
        Returns the running :class:`~mount_analysis.params.Configuration`.
    analysis : callable
        Returns the running model's :class:`~mount_analysis.documents.Analysis`.
    topics : mapping of str to str
        Topic names by role for the ``mount_analysis/info`` record: ``torque_topic``,
        ``response_topic``, ``mount_force_prefix``, ``modes_topic``, ``diagnostics_topic``.

    """

    def __init__(self, node: Any, simulation: Simulation,
                 configuration: Callable[[], Configuration], analysis: Callable[[], Analysis],
                 topics: Mapping[str, str]) -> None:
        self._node = node
        self._simulation = simulation
        self._configuration = configuration
        self._analysis = analysis
        self._topics = dict(topics)
        self._recorder: Optional[McapRecorder] = None
        self._channels: dict[str, int] = {}
        self._latched: dict[str, tuple[Any, Any]] = {}
        self.files: list[str] = []
        self.last_error = ''
        self._recorded_parameters = ''  # the model of the last model record, as recorded
        self._removed = False

    # -- state -----------------------------------------------------------------------------

    @property
    def active(self) -> bool:
        """Whether a recording is running."""
        return self._recorder is not None

    @property
    def failed(self) -> bool:
        """Whether the last recording (or its start) failed; cleared by a good start."""
        return bool(self.last_error)

    @property
    def path(self) -> str:
        """Return the file being written, or the last one ('' before the first or removed)."""
        return self.files[-1] if self.files and not self._removed else ''

    def diagnostic_values(self) -> dict[str, str]:
        """Return the recording's key-values for ``/diagnostics``."""
        state = 'on' if self.active else ('failed' if self.failed else 'off')
        recorder = self._recorder
        return {
            'recording': state,
            'recording_file': self.path,
            'recording_messages': str(recorder.message_count if recorder else 0),
            'recording_error': self.last_error,
        }

    def _now_ns(self) -> int:
        return self._node.get_clock().now().nanoseconds

    def _logger(self) -> Any:
        if self._node.context.ok():
            return self._node.get_logger()
        # After shutdown (SIGINT, SIGTERM) the node's logger can no longer reach /rosout.
        return rclpy.logging.get_logger(f'{self._node.get_name()}.recording')

    # -- start and stop --------------------------------------------------------------------

    def start(self, path: Optional[str] = None) -> str:
        """
        Start a new recording and write the model metadata; return the file.

        Parameters
        ----------
        path : str, optional
            A file or a directory (a time-stamped file is made in it); default the running
            ``record.path``, or ``record.directory`` when that is empty.  The file is made
            by :func:`mount_analysis.logs.target.create_recording_file`: under
            ``record.directory`` only, never over an existing file (``NAME_2.mcap``, ... is
            used), never through a link, never a FIFO or device.

        Returns
        -------
        str
            The file being written (also when it was already recording).

        Raises
        ------
        RecordingError
            When the file cannot be made or written; logged and kept in :attr:`last_error`.

        """
        if self._recorder is not None:
            return self._recorder.path
        config = self._configuration()
        target = config.node.record.path if path is None else path
        try:
            target, stream = create_recording_file(target, config.node.record.directory)
            recorder = McapRecorder(target, max_chunk_age_s=MAX_CHUNK_AGE_S, stream=stream)
        except RecordingError as error:
            self._report(error, target)
            raise
        self._recorder = recorder
        self._channels = {}
        self._removed = False
        self.files.append(recorder.path)
        try:
            recorder.add_metadata(INFO_RECORD, info_metadata(
                __version__, self._node.get_fully_qualified_name(), self._now_ns(),
                self._topics))
            self._write_model('start', with_state=True)
            for entity, message in list(self._latched.values()):
                self._write(entity, message)
        except RecordingError as error:
            self._fail(error)
            raise
        self.last_error = ''
        self._logger().info(f'recording to {recorder.path}')
        return recorder.path

    def stop(self) -> str:
        """
        Finish and close the running recording; return a one-line result.

        Returns
        -------
        str
            What was recorded where, or that nothing was being recorded.

        """
        recorder = self._recorder
        if recorder is None:
            return 'not recording'
        self._recorder = None
        if recorder.file_removed():
            return self._lost(recorder)
        try:
            recorder.close()
        except RecordingError as error:
            self._report(error, recorder.path)
            return f'recording stopped with an error: {error.strerror}'
        text = f'recorded {recorder.message_count} messages to {recorder.path}'
        self._logger().info(text)
        return text

    def close(self) -> None:
        """Finish the running recording at shutdown (no-op when not recording)."""
        self.stop()

    def flush_if_due(self) -> None:
        """Write out the current chunk when it is old enough (call at 1 Hz); check the file."""
        recorder = self._recorder
        if recorder is not None:
            if recorder.file_removed():
                self._recorder = None
                self._lost(recorder)
                return
            try:
                recorder.flush_if_due()
            except RecordingError as error:
                self._fail(error)

    def _lost(self, recorder: McapRecorder) -> str:
        """Close a recording whose file was removed; report it and return the stop message."""
        self._removed = True
        try:
            recorder.close()
        except RecordingError:
            pass
        text = (f'the recording file was removed while recording (deleted, or its '
                f'directory): {recorder.message_count} messages lost')
        self.last_error = text
        self._logger().error(f'{text}; the node keeps simulating without recording')
        return f'recording stopped: {text}'

    # -- content ---------------------------------------------------------------------------

    def record(self, entity: Any, message: Any) -> None:
        """
        Record one message received or published by ``entity``.

        Parameters
        ----------
        entity : rclpy.publisher.Publisher or rclpy.subscription.Subscription
            Gives the topic name (resolved, after remapping), the type and the QoS.
        message : object
            The rclpy message.

        """
        qos = entity.qos_profile
        if getattr(qos, 'durability', None) == DurabilityPolicy.TRANSIENT_LOCAL:
            self._latched[entity.topic_name] = (entity, message)
        if self._recorder is None:
            return
        try:
            self._write(entity, message)
        except RecordingError as error:
            self._fail(error)

    def record_serialized(self, entity: Any, data: bytes, stamp_ns: int) -> None:
        """
        Record one message already in CDR bytes (the torque path's messages).

        Parameters
        ----------
        entity : rclpy.publisher.Publisher or rclpy.subscription.Subscription
            As for :meth:`record` (not a latched publisher).
        data : bytes
            The serialized message.
        stamp_ns : int
            Its header stamp (ns): the MCAP publish time.

        """
        if self._recorder is None:
            return
        try:
            self._write_bytes(entity, data, stamp_ns)
        except RecordingError as error:
            self._fail(error)

    def _write(self, entity: Any, message: Any) -> None:
        self._write_bytes(entity, serialize_message(message), _header_stamp_ns(message))

    def _write_bytes(self, entity: Any, data: bytes, stamp_ns: Optional[int]) -> None:
        recorder = self._recorder
        topic = entity.topic_name
        channel = self._channels.get(topic)
        if channel is None:
            channel = recorder.add_channel(
                topic, type_name(entity.msg_type),
                offered_qos_profiles_yaml=offered_qos_profiles_yaml([entity.qos_profile]))
            self._channels[topic] = channel
        log_time = self._now_ns()
        recorder.write(channel, data, log_time, log_time if stamp_ns is None else stamp_ns)

    def model_changed(self) -> None:
        """
        Record the model after an accepted parameter change, when it differs from the last.

        A change that leaves every model parameter as it was (``ros2 param load`` sets each
        parameter of a file, most to their current value) writes nothing; no-op when not
        recording.
        """
        if self._recorder is not None and \
                model_parameters(self._configuration()) != self._recorded_parameters:
            try:
                self._write_model('parameter_change', with_state=False)
            except RecordingError as error:
                self._fail(error)

    def reset(self) -> None:
        """Record a ``~/reset`` of the simulation (no-op when not recording)."""
        if self._recorder is not None:
            try:
                self._recorder.add_metadata(RESET_RECORD, {'time_ns': str(self._now_ns())})
            except RecordingError as error:
                self._fail(error)

    def _documents(self) -> dict[str, Any]:
        try:
            analysis = self._analysis()
            return {'modes': modes_document(analysis), 'tra': tra_document(analysis)}
        except Exception as error:  # noqa: B902 - a numerical failure must not stop recording
            return {'modes': {'error': str(error)}, 'tra': {'error': str(error)}}

    def _write_model(self, reason: str, with_state: bool) -> None:
        record = model_metadata(self._configuration(), self._documents(), self._now_ns(),
                                reason, __version__,
                                self._simulation if with_state else None)
        self._recorder.add_metadata(MODEL_RECORD, record)
        self._recorded_parameters = record[MODEL_PARAMETERS_KEY]

    # -- errors ----------------------------------------------------------------------------

    def _report(self, error: RecordingError, target: str) -> None:
        self.last_error = str(error.strerror or error)
        self._logger().error(f'recording to {target} failed: {self.last_error}; the node '
                             'keeps simulating without recording')

    def _fail(self, error: RecordingError) -> None:
        """Stop the recording after an I/O error; the file keeps what was written."""
        recorder, self._recorder = self._recorder, None
        path = recorder.path if recorder is not None else ''
        self._report(error, path)
        if recorder is not None:
            try:
                recorder.close()
            except RecordingError:
                pass
