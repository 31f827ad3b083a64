"""
The ``mount_analysis`` ROS 2 node: torque in, simulated response and mount forces out.

Run it as ``ros2 run mount_analysis node [--ros-args --params-file FILE]`` or
``python -m mount_analysis.ros.node [--ros-args ...]``. Without a parameters file it runs the
built-in default engine. Interface (docs/ros_interface.md):

- subscribes ``torque`` (geometry_msgs/WrenchStamped, [force; torque] about the CG in the body
  frame; reliable or best-effort per ``torque_qos``, keep-last ``stream.depth``, default 1000);
- publishes ``~/response`` (sensor_msgs/JointState: q, dq/dt and the applied generalised force
  as effort), ``~/mounts/<name>/force`` (WrenchStamped: what mount <name> puts into the chassis,
  body frame), ``~/mounts/<name>/local_force`` (the same force along the mount's own p, q, r
  axes, zero moment, frame ``<frame_id>/<name>``; all three reliable or best-effort per
  ``publish.reliability``), ``~/modes``
  (std_msgs/String, the modes JSON, transient-local) and ``/diagnostics`` at 1 Hz (a status
  per concern: :mod:`mount_analysis.ros.diagnostics`), and
  ``~/markers`` (visualization_msgs/MarkerArray, the 3-D scene of
  :mod:`mount_analysis.ros.markers`, transient-local);
- services ``~/get_modes``, ``~/get_tra_status``, ``~/get_static``, ``~/decouple``, ``~/reset``
  (std_srvs/Trigger)
  and ``~/record`` (std_srvs/SetBool), each with a request queue of 100 (a burst of requests
  from one client is answered in full).

Every torque message is simulated exactly (see :mod:`mount_analysis.simulation`). A parameter
change is validated as a whole (:mod:`mount_analysis.ros.parameters`) and applied from the next
message on; the simulation state is kept.

A torque message is checked before anything else touches it (the recording included): one that
would be dropped is counted and never recorded; an error while processing one drops and counts
it (``failed``), never the node.  Messages lost on the way (publication sequence gaps) are
counted as ``lost_in_transport``.  ``~/decouple`` runs in a worker process
(:mod:`mount_analysis.ros.worker`) and is answered when done, so the stream is simulated
meanwhile.  SIGINT and SIGTERM stop the node within
:data:`~mount_analysis.ros.spinning.SHUTDOWN_GRACE_S` even when a callback is still busy.
"""

from __future__ import annotations

import contextlib
import sys
import time
from typing import Any, Awaitable, Callable

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import String
from threadpoolctl import ThreadpoolController

from mount_analysis.analysis import analyse, Analysis
from mount_analysis.analysis_budget import check_change_budget
from mount_analysis.documents import json_text, modes_document
from mount_analysis.model import DOF_NAMES
from mount_analysis.mount_axes import mount_frames
from mount_analysis.operating_point import operating_system
from mount_analysis.ros.analysis_cache import RunningAnalysis
from mount_analysis.ros.cdr import (decode_wrench_stamped, joint_state_encoder,
                                    wrench_stamped_encoder)
from mount_analysis.ros.diagnostics import NodeDiagnostics
from mount_analysis.ros.markers import MarkerPublisher
from mount_analysis.ros.parameters import NodeParameters, normalise, range_refusals
from mount_analysis.ros.params_file_check import unused_params_file_warnings
from mount_analysis.ros.interfaces import interface_class
from mount_analysis.ros.service_server import create_services
from mount_analysis.ros.qos import latched_qos, QUIET, stream_qos
from mount_analysis.ros.recorder import NodeRecorder
from mount_analysis.ros.spinning import (shut_down, SHUTDOWN_GRACE_S, spin_until_stopped,
                                         stop_on_signals)
from mount_analysis.ros.throttle import Throttle
from mount_analysis.ros.transport import SequenceGaps, take_queued
from mount_analysis.ros.usage import node_usage, print_usage_if_asked
from mount_analysis.ros.worker import AnalysisWorker
from mount_analysis.params import Configuration, NODE_NAME
from mount_analysis.params import ParameterError
from mount_analysis.logs.target import check_record_path
from mount_analysis.logs.writer import RecordingError
from mount_analysis.topic_table import MOUNT_FORCE_PREFIX_KEY, NODE_TOPICS
from mount_analysis.simulation import DropReason, NANOSECONDS, Simulation
from mount_analysis.simulation import StepResult
from mount_analysis.simulation import stamp_drop_reason

DRAIN_LIMIT = 100
DIAGNOSTICS_PERIOD_S = 1.0
SIGNAL_POLL_S = 0.1


class MountAnalysisNode(Node):
    """
    Simulate the mounting system for streamed torque and answer analysis requests.

    Parameters
    ----------
    service_threads : list of dict, optional
        BLAS thread limits (``threadpoolctl`` info) to run the analyses and ``~/decouple``
        with, when the process limits BLAS to one thread for the stream (see :func:`main`):
        with the threads the process started with, their documents equal the CLI's.
    start : bool
        Build the model and start the stream at construction (the plain node); False leaves
        both to the lifecycle transitions (:mod:`mount_analysis.ros.lifecycle_node`).
    **node_options
        Passed to :class:`rclpy.node.Node` (for example ``context``).

    Raises
    ------
    ParameterError
        At construction, when the parameters do not make a valid model.

    """

    def __init__(self, service_threads: list[dict[str, Any]] | None = None,
                 start: bool = True, **node_options: Any) -> None:
        super().__init__(NODE_NAME, allow_undeclared_parameters=True,
                         automatically_declare_parameters_from_overrides=False, **node_options)
        self._service_threads = service_threads
        self._torque_subscription: Any = None
        self._diagnostics_timer: Any = None
        if start:
            self._configure_model()
            self._start_stream()

    def _configure_model(self) -> None:
        """Declare and check the parameters, build the model, its publishers and services."""
        self._parameter_set = NodeParameters(self)
        self._config = self._parameter_set.declare_all()
        self._analyses = RunningAnalysis(self, self._analyse_here, self._analysis_ready)
        self._analyses.set_model(self._config, background=False)
        self._simulation = Simulation(operating_system(self._config).design(),
                                      self._config.node.frame_id,
                                      time_jump_reset_ns=jump_threshold_ns(self._config))
        self._gaps = SequenceGaps()
        self._throttle = Throttle()
        self._callback_errors = 0
        self._torque_publishers = 1
        self._worker = AnalysisWorker(self)
        self._response_publisher = self._publisher(
            'response', stream_qos(self._config.node.publish.reliability))
        self._steps_to_publication = 0
        self._mount_publishers: dict[str, Any] = {}
        self._local_force_publishers: dict[str, Any] = {}
        self._refresh_outputs()
        self._modes_publisher = self._publisher('modes', latched_qos(), event_callbacks=QUIET)
        self._diagnostics_publisher = self._publisher('diagnostics', 10, event_callbacks=QUIET)
        self._diagnostics = NodeDiagnostics(self.get_fully_qualified_name(), self.get_name(),
                                            time.monotonic())
        self._recording = NodeRecorder(self, self._simulation, lambda: self._config,
                                       self.analysis, self._recorded_topics())
        self.create_timer(1.0, self._recording.flush_if_due)
        self._markers = MarkerPublisher(self, self._recording.record)
        self._services_by_name = create_services(self, self)
        self.add_pre_set_parameters_callback(self._prepare_parameters)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        for warning in self._config.warnings:
            self.get_logger().warning(warning)
        self._publish_modes()
        self._markers.model_changed(self.analysis)
        self.get_logger().info(
            f'simulating {len(self._config.system.mounts)} mounts '
            f'({", ".join(self._config.system.mount_names)}), '
            f'frame {self._config.node.frame_id!r}, '
            f'torque QoS {self._config.node.torque_qos}')

    def _start_stream(self) -> None:
        """Subscribe ``torque``, start ``/diagnostics`` and the recording of ``record.path``."""
        torque = NODE_TOPICS['torque']
        self._torque_subscription = self.create_subscription(
            interface_class(torque.msg_type), torque.name, self._on_torque,
            stream_qos(self._config.node.torque_qos, self._config.node.stream.depth), raw=True)
        self._diagnostics_timer = self.create_timer(DIAGNOSTICS_PERIOD_S,
                                                    self._publish_diagnostics)
        if self._config.node.record.path:
            try:
                self._recording.start(self._config.node.record.path)
            except RecordingError:
                pass  # logged by the recorder and reported in /diagnostics

    def _stop_stream(self) -> None:
        """Undo :meth:`_start_stream`: no torque is taken after it and the recording is closed."""
        self.destroy_subscription(self._torque_subscription)
        self._torque_subscription = None
        self.destroy_timer(self._diagnostics_timer)
        self._diagnostics_timer = None
        self._recording.stop()

    def _publisher(self, role: str, qos: Any, **options: Any) -> Any:
        """Create the publisher of the topic ``role`` of :data:`NODE_TOPICS`."""
        topic = NODE_TOPICS[role]
        return self.create_publisher(interface_class(topic.msg_type), topic.name, qos, **options)

    def _recorded_topics(self) -> dict[str, str]:
        """Return the resolved topic names by role, for the recording's metadata."""
        topics = {topic.info_key: self.resolve_topic_name(topic.name)
                  for topic in NODE_TOPICS.values() if topic.info_key}
        mounts = NODE_TOPICS['mount_force'].name.partition('/{}')[0]
        topics[MOUNT_FORCE_PREFIX_KEY] = self.resolve_topic_name(mounts) + '/'
        return topics

    def destroy_node(self) -> None:
        """Close the recording (SIGINT, SIGTERM, shutdown), then destroy the node."""
        self.close_recording()
        super().destroy_node()

    def close_recording(self) -> None:
        """Close the recording and stop the analysis workers (also from another thread)."""
        self._worker.shutdown()
        self._analyses.shutdown()
        self._recording.close()

    def stop_when_stuck(self) -> None:
        """Say that a callback outlived the stop request, and close the recording."""
        self.get_logger().warning(
            f'a callback is still running {SHUTDOWN_GRACE_S:g} s after the stop request: '
            'closing the recording and exiting without waiting for it')
        self.close_recording()

    def callback_failed(self, error: Exception) -> None:
        """Count and log (throttled) an exception a callback raised; the node goes on."""
        self._callback_errors += 1
        if self._throttle.due('callback'):
            self.get_logger().error(
                f'a callback failed ({type(error).__name__}: {error}); the node goes on '
                f'({self._callback_errors} callback errors in all)')

    # -- model ----------------------------------------------------------------------------

    @property
    def configuration(self) -> Configuration:
        """Return the model and settings the node runs."""
        return self._config

    def analysis(self) -> Analysis:
        """Return the modal and TRA analysis of the running model (blocks while computed)."""
        return self._analyses.current()

    def analysis_when_ready(self) -> Awaitable[Analysis]:
        """Return the running model's analysis once done (the stream is simulated meanwhile)."""
        return self._analyses.when_ready()

    def _analyse_here(self, config: Configuration) -> Analysis:
        """Analyse ``config`` in this process, with the services' BLAS threads."""
        with self._full_threads():
            return analyse(config)

    def _analysis_ready(self) -> None:
        """Publish ``~/modes`` and the ``~/markers`` scene once a new model's analysis is done."""
        self._publish_modes()
        self._markers.model_changed(self.analysis)

    # -- what the service handlers may ask (service_handlers.ServedNode) ------------------

    def run_in_worker(self, function: Any, *args: Any, **kwargs: Any) -> Any:
        """Run ``function(*args, **kwargs)`` in the analysis worker; await the future."""
        return self._worker.run(function, *args, **kwargs)

    def apply_parameters(self, values: dict[str, Any]) -> str | None:
        """Set parameters atomically; return None, or the reason they were rejected."""
        result = self.set_parameters_atomically(
            [Parameter(name, value=value) for name, value in values.items()])
        return None if result.successful else result.reason

    def reset_simulation(self) -> None:
        """Return the simulation, its publication count, recording and markers to rest."""
        self._simulation.reset()
        self._steps_to_publication = 0
        self._recording.reset()
        self._markers.reset()

    def start_recording(self) -> str:
        """Start recording to ``record.path``; return the file's path."""
        return self._recording.start()

    def stop_recording(self) -> str:
        """Stop recording; return what was written."""
        return self._recording.stop()

    def _prepare_parameters(self, parameters: list[Parameter]) -> list[Parameter]:
        """Give a change the declared types; log what rclpy's range check will refuse."""
        parameters = normalise(parameters)
        if not self._parameter_set.declaring:
            for reason in range_refusals(parameters):
                self.get_logger().warning(f'refused a parameter change: {reason}')
        return parameters

    def _full_threads(self) -> Any:
        """Return a context running BLAS with the service threads (no-op without them)."""
        if self._service_threads is None:
            return contextlib.nullcontext()
        return ThreadpoolController().limit(limits=self._service_threads)

    def _validate_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        """Accept a change only when the whole would-be set makes a valid model."""
        if self._parameter_set.declaring:
            return SetParametersResult(successful=True)
        try:
            config = self._parameter_set.validate(parameters)
            if config is not None:
                check_change_budget(config.system, config.settings.points)
            for parameter in parameters:
                if parameter.name == 'record.path' and isinstance(parameter.value, str):
                    check_record_path(parameter.value, self._config.node.record.directory)
        except RecordingError as error:
            return SetParametersResult(successful=False, reason=f'record.path: {error.strerror}')
        except ParameterError as error:
            reason = str(error)
        except Exception as error:  # noqa: B902 - a request must never stop the node
            reason = f'{type(error).__name__}: {error}'
        else:
            return SetParametersResult(successful=True)
        self.get_logger().warning(f'refused a parameter change: {reason}')
        return SetParametersResult(successful=False, reason=reason)

    def _apply_parameters(self, parameters: list[Parameter]) -> None:
        """Rebuild the model after an accepted change; the simulation state is kept."""
        if self._parameter_set.declaring:
            return
        try:
            config = self._parameter_set.apply(parameters)
            if config is not None:
                # What arrived while the change was validated is the old model's: simulated
                # before the switch, so that the stream waits for one of the two, not both.
                self._simulate_queued(self._config.node.stream.depth)
                self._rebuild(config)
        except Exception as error:  # noqa: B902 - a request must never stop the node
            self.get_logger().error(f'applying the parameter change failed: {error}')

    def _rebuild(self, config: Configuration) -> None:
        """Switch to the model ``config`` (after a change)."""
        self._config = config
        self._steps_to_publication = min(self._steps_to_publication,
                                         config.node.publish.decimation - 1)
        # The model record of a recording carries the analysis: then it is computed here.
        recording = self._recording.active
        self._analyses.set_model(config, background=not recording)
        self._simulation.rebuild(operating_system(config).design(), config.node.frame_id)
        self._simulation.time_jump_reset_ns = jump_threshold_ns(config)
        self._recording.model_changed()
        self._refresh_outputs()
        for warning in config.warnings:
            self.get_logger().warning(warning)
        if recording:
            self._analysis_ready()

    def _refresh_outputs(self) -> None:
        """
        Fit the outputs to the model: the encoders of its frame id, and the mount publishers.

        ``~/mounts/<name>/force`` and ``~/mounts/<name>/local_force`` are created for new
        mounts and dropped for removed ones.
        """
        config = self._config
        names = config.system.mount_names
        for publishers, role in ((self._mount_publishers, 'mount_force'),
                                 (self._local_force_publishers, 'mount_local_force')):
            topic = NODE_TOPICS[role]
            for name in list(publishers):
                if name not in names:
                    self.destroy_publisher(publishers.pop(name))
            for name in names:
                if name not in publishers:
                    publishers[name] = self.create_publisher(
                        interface_class(topic.msg_type), topic.name.format(name),
                        stream_qos(config.node.publish.reliability), event_callbacks=QUIET)
        self._mount_outputs = [self._mount_publishers[name] for name in names]
        self._local_force_outputs = [
            (self._local_force_publishers[name],
             wrench_stamped_encoder(f'{config.node.frame_id}/{name}').encode) for name in names]
        self._mount_frames = mount_frames(config.system.design())[0]
        self._response_encoder = joint_state_encoder(config.node.frame_id, DOF_NAMES)
        self._mount_force_encoder = wrench_stamped_encoder(config.node.frame_id)

    # -- streaming ------------------------------------------------------------------------

    def _on_torque(self, message: bytes, info: dict[str, Any]) -> None:
        """
        Simulate a torque message, then the ones already queued behind it (up to a limit).

        The subscription is raw: a message arrives as its CDR bytes, decoded here (rclpy's
        conversion to a message object would cost more than the simulation step) and recorded
        as it came. Taking the queued messages here, instead of one per executor wake-up, saves
        the executor's wait-set rebuild per message; the limit keeps services and timers served.
        """
        self._take(message, info)
        self._simulate_queued(DRAIN_LIMIT)

    def _simulate_queued(self, limit: int) -> None:
        """Simulate up to ``limit`` torque messages already queued (none when not streaming)."""
        if self._torque_subscription is None:
            return
        for _ in range(limit):
            taken = take_queued(self._torque_subscription)
            if taken is None:
                return
            self._take(*taken)

    def _take(self, message: bytes, info: dict[str, Any]) -> None:
        """Count transport losses, then simulate one message; an error drops only it."""
        try:
            lost = self._gaps.observe(info, self._torque_publishers)
            if lost and self._throttle.due('lost'):
                self.get_logger().warning(
                    f'{lost} torque message(s) lost in transport (publication sequence gap; '
                    f'{self._gaps.lost} in all)')
            self._simulate(message)
        except Exception as error:  # noqa: B902 - a bad message must never stop the node
            self._simulation.drop(DropReason.FAILED)
            if self._throttle.due('failed'):
                self.get_logger().error(f'dropped a torque message (failed: '
                                        f'{type(error).__name__}: {error})')

    def _simulate(self, message: bytes) -> None:
        """Check, record and simulate one torque message; publish the state at its stamp."""
        sec, nanosec, frame_id, wrench = decode_wrench_stamped(message)
        simulation = self._simulation
        stamp_ns = sec * NANOSECONDS + nanosec
        reason = stamp_drop_reason(sec, nanosec) or simulation.check(stamp_ns, frame_id, wrench)
        if reason is not None:
            simulation.drop(reason)
            if self._throttle.due(str(reason)):
                self.get_logger().warning(
                    f'dropped a torque message ({simulation.drop_description(reason, frame_id)})')
            return
        self._recording.record_serialized(self._torque_subscription, message, stamp_ns)
        jumps = simulation.time_jumps
        result = simulation.accept(stamp_ns, frame_id, wrench)
        if simulation.time_jumps != jumps and self._throttle.due('time_jump'):
            self.get_logger().warning(
                f'jump back in time by {simulation.last_time_jump_ns / NANOSECONDS:.9g} s: '
                f'simulation reset ({simulation.time_jumps} resets in all)')
        if isinstance(result, DropReason):  # the step itself would have left the range
            if self._throttle.due(str(result)):
                self.get_logger().warning(f'dropped a torque message ({result}): the '
                                          'simulation restarts from rest')
            return
        self._publish_step(sec, nanosec, result)

    def _publish_step(self, sec: int, nanosec: int, result: StepResult) -> None:
        """
        Publish ``~/response`` and every mount's ``force`` and ``local_force`` for one step.

        Only every ``publish.decimation``-th step is published, the mount forces only with
        ``publish.mount_forces`` (the local ones also with ``publish.local_forces``); a running
        recording still gets every step and every force
        (the body-frame forces: the local ones follow from them and the recorded model).
        The messages go out as CDR bytes (:mod:`mount_analysis.ros.cdr`).
        """
        published = self._publication_due()
        recording = self._recording
        if not (published or recording.active):
            return
        stamp_ns = result.stamp_ns
        response = self._response_encoder.encode(
            sec, nanosec, np.concatenate((result.position, result.velocity, result.effort)))
        if published:
            self._response_publisher.publish(response)
        recording.record_serialized(self._response_publisher, response, stamp_ns)
        forces = published and self._config.node.publish.mount_forces
        if forces or recording.active:
            encode = self._mount_force_encoder.encode
            for publisher, wrench in zip(self._mount_outputs, result.mount_wrenches):
                output = encode(sec, nanosec, wrench)
                if forces:
                    publisher.publish(output)
                recording.record_serialized(publisher, output, stamp_ns)
        if forces and self._config.node.publish.local_forces:
            local = np.zeros(6)
            for (publisher, encode), frame, wrench in zip(
                    self._local_force_outputs, self._mount_frames, result.mount_wrenches):
                local[:3] = wrench[:3] @ frame  # Theta^T f: along the mount's p, q, r
                publisher.publish(encode(sec, nanosec, local))
        self._markers.step(stamp_ns, result.position)

    def _publication_due(self) -> bool:
        """Count one simulated step; return whether it is published (publish.decimation)."""
        due = self._steps_to_publication == 0
        if due:
            self._steps_to_publication = self._config.node.publish.decimation
        self._steps_to_publication -= 1
        return due

    # -- outputs --------------------------------------------------------------------------

    def _publish_modes(self) -> None:
        """Publish the modes JSON on the latched ``~/modes``."""
        try:
            text = json_text(modes_document(self.analysis()))
        except Exception as error:  # noqa: B902 - a numerical failure must not stop the node
            self.get_logger().error(f'modal analysis failed: {error}')
            return
        message = String(data=text)
        self._modes_publisher.publish(message)
        self._recording.record(self._modes_publisher, message)

    def _publish_diagnostics(self) -> None:
        """Publish the statuses of :mod:`mount_analysis.ros.diagnostics` on /diagnostics."""
        self._torque_publishers = self._torque_subscription.get_publisher_count()
        array = DiagnosticArray(status=self._diagnostics.statuses(
            analysis=self._analyses.ready, tolerance=self._config.settings.tolerance,
            simulation=self._simulation, lost_in_transport=self._gaps.lost,
            publishers=self._torque_publishers,
            recording=self._recording.diagnostic_values(), worker=self._worker.activity(),
            callback_errors=self._callback_errors, now_s=time.monotonic(), config=self._config))
        array.header.stamp = self.get_clock().now().to_msg()
        self._diagnostics_publisher.publish(array)
        self._recording.record(self._diagnostics_publisher, array)


def jump_threshold_ns(config: Configuration) -> int:
    """Return ``stream.time_jump_reset_s`` in integer nanoseconds."""
    return int(round(config.node.stream.time_jump_reset_s * NANOSECONDS))


def run_node(make_node: Callable[[Any], MountAnalysisNode], usage: Callable[[], str],
             args: list[str] | None = None) -> int:
    """
    Run a node made by ``make_node`` until SIGINT or SIGTERM; return the exit code.

    The plain and the lifecycle node share this runner. ``make_node`` is given the BLAS
    thread settings the process started with (the services run with them).

    Returns 0 after a clean shutdown (and for ``-h/--help``, printing ``usage()`` without
    starting ROS), 1 when the parameters make no valid model and 2 when ROS cannot start
    (for example an unreadable parameters file).
    """
    if print_usage_if_asked(args, usage):
        return 0
    # The stream's matrices are small: more BLAS threads only spin. The services keep the
    # threads the process started with (their documents then equal the CLI's).
    blas = ThreadpoolController()
    service_threads = blas.info()
    blas.limit(limits=1)
    # SIGINT and SIGTERM only ask the spin loop below to stop. The callback running then
    # finishes: a step publishes its response and all its mount forces and the recording
    # stays consistent.
    stop = stop_on_signals()
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as error:  # noqa: B902 - rcl reports a bad --ros-args as RCLError
        print(f'[mount_analysis] cannot start ROS: {error}', file=sys.stderr)
        return 2
    node = None
    code = 0
    try:
        node = make_node(service_threads)
        for warning in unused_params_file_warnings(sys.argv if args is None else args,
                                                   node.get_fully_qualified_name()):
            node.get_logger().warning(warning)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        spin_until_stopped(executor, stop, SIGNAL_POLL_S, node.stop_when_stuck,
                           on_error=node.callback_failed)
    except ParameterError as error:
        rclpy.logging.get_logger(NODE_NAME).error(f'invalid parameters: {error}')
        code = 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:  # noqa: B902 - re-raised unless a signal stopped ROS
        if rclpy.ok():
            raise
        # SIGINT or SIGTERM shut ROS down while the node was being made: a clean stop too.
    finally:
        shut_down(node)
    return code


def main(args: list[str] | None = None) -> int:
    """Run the ``mount_analysis`` node until SIGINT or SIGTERM; return the exit code."""
    return run_node(MountAnalysisNode, node_usage, args)


if __name__ == '__main__':
    sys.exit(main())
