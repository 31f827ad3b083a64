"""
``~/markers``: the 3-D scene of :mod:`mount_analysis.output.scene` as a MarkerArray.

:class:`MarkerPublisher` is all the node knows of it. The node calls
:meth:`MarkerPublisher.model_changed` at start-up and after every accepted parameter change
(the whole scene is published at once, with a DELETEALL first, on a transient-local topic so a
late RViz or Foxglove gets it), :meth:`MarkerPublisher.step` after each simulated step and
:meth:`MarkerPublisher.reset` after ``~/reset``. A timer at ``visualization.rate_hz`` then
republishes the scene with the box at ``visualization.scale`` times the latest q, only when a
step came in since the last frame (stamped with that step's stamp), or, with
``visualization.mode`` != 0, animates that mode (stamped with the node clock).

Markers (namespace: ids): ``body`` 0 (CUBE, the powertrain box at the CG), ``principal_axes``
0 (LINE_LIST, moving with the box), ``mounts`` 0..n-1 (CYLINDER at each elastic centre, its
z axis along the compression axis r), ``mount_labels`` 0..n-1 (TEXT_VIEW_FACING), ``dampers``
(CYLINDER, only for dampers placed or oriented elsewhere than their springs; id = the mount's
index), ``tra`` 0 (LINE_LIST through the CG, green when decoupled, orange when not) and
``elastic_centre`` 0 (SPHERE, when it exists). Every pose is in ``visualization.fixed_frame``.

The publisher guards its own maths: a displacement that cannot be drawn (not finite once
magnified) is skipped, a rotation beyond one turn is drawn as the same rotation within one
(:func:`drawable`), and an error while drawing a frame is logged (at most once per
:data:`~mount_analysis.ros.throttle.WARNING_PERIOD_S`) and skips only that frame.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Optional, Sequence

from geometry_msgs.msg import Point, Pose
import numpy as np
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.time import Time
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from mount_analysis.analysis import Analysis
from mount_analysis.output.scene import body_pose, build_scene, COLOURS, Element
from mount_analysis.output.scene import mode_motion, ModeMotion, Scene
from mount_analysis.output.scene import AXIS_LENGTH_FACTOR, MOUNT_LENGTH_FRACTION
from mount_analysis.output.scene import TRA_LENGTH_FACTOR
from mount_analysis.parameter_specs import finite_norm
from mount_analysis.ros.throttle import Throttle
from mount_analysis.topic_table import NODE_TOPICS

DAMPER_WIDTH_FRACTION = 0.5
LINE_WIDTH_FRACTION = 0.01


def markers_qos() -> QoSProfile:
    """Return the QoS of ``~/markers``: reliable, transient-local, depth 1."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _colour(rgba: Sequence[float]) -> ColorRGBA:
    return ColorRGBA(r=float(rgba[0]), g=float(rgba[1]), b=float(rgba[2]), a=float(rgba[3]))


def _point(values: Sequence[float]) -> Point:
    return Point(x=float(values[0]), y=float(values[1]), z=float(values[2]))


def _pose(position: Sequence[float], quaternion: Sequence[float] = (0, 0, 0, 1)) -> Pose:
    pose = Pose()
    pose.position = _point(position)
    (pose.orientation.x, pose.orientation.y, pose.orientation.z,
     pose.orientation.w) = (float(v) for v in quaternion)
    return pose


def axis_quaternion(axis: np.ndarray) -> np.ndarray:
    """Return the quaternion (x, y, z, w) of the shortest turn of +z onto a unit ``axis``."""
    z = np.array([0.0, 0.0, 1.0])
    axis = np.asarray(axis, dtype=float)
    half = z + axis
    if np.linalg.norm(half) < 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0])
    half = half / np.linalg.norm(half)
    return np.concatenate([np.cross(z, half), [np.dot(z, half)]])


def drawable(displacement: np.ndarray) -> Optional[np.ndarray]:
    """
    Return a displacement q the scene can draw, or None when it has no finite pose.

    Parameters
    ----------
    displacement : numpy.ndarray, shape (6,)
        A (magnified) q: translation (m) and rotation vector (rad) of the CG.

    Returns
    -------
    numpy.ndarray or None
        ``q`` with its rotation vector reduced to the same rotation by an angle within one
        turn; None when a component or the rotation angle is not finite.

    """
    q = np.array(displacement, dtype=float)
    if q.shape != (6,) or not np.isfinite(q).all():
        return None
    angle = finite_norm([float(v) for v in q[3:]])
    if not math.isfinite(angle):
        return None
    if angle > 2.0 * math.pi:
        scale = float(np.max(np.abs(q[3:])))
        direction = q[3:] / scale
        direction /= np.linalg.norm(direction)
        q[3:] = direction * math.fmod(angle, 2.0 * math.pi)
    return q


def _marker(frame: str, stamp: Any, namespace: str, index: int, kind: int,
            rgba: Sequence[float]) -> Marker:
    marker = Marker(ns=namespace, id=index, type=kind, action=Marker.ADD)
    marker.header.frame_id = frame
    marker.header.stamp = stamp
    marker.color = _colour(rgba)
    marker.pose.orientation.w = 1.0
    return marker


def _cylinder(scene: Scene, stamp: Any, namespace: str, index: int, element: Element,
              width: float, rgba: Sequence[float]) -> Marker:
    marker = _marker(scene.fixed_frame, stamp, namespace, index, Marker.CYLINDER, rgba)
    marker.pose = _pose(element.position, axis_quaternion(element.axis))
    length = MOUNT_LENGTH_FRACTION * scene.length
    marker.scale.x = marker.scale.y = width * length
    marker.scale.z = length
    return marker


def _lines(scene: Scene, stamp: Any, namespace: str, segments: Sequence[tuple],
           rgba: Sequence[float]) -> Marker:
    """Return a LINE_LIST of (start, end, colour) segments."""
    marker = _marker(scene.fixed_frame, stamp, namespace, 0, Marker.LINE_LIST, rgba)
    marker.scale.x = LINE_WIDTH_FRACTION * scene.length
    for start, end, colour in segments:
        marker.points += [_point(start), _point(end)]
        marker.colors += [_colour(colour), _colour(colour)]
    return marker


def moving_markers(scene: Scene, displacement: np.ndarray, stamp: Any) -> list[Marker]:
    """Return the box and its principal axes moved by a (magnified) displacement q."""
    pose = body_pose(scene, displacement)
    body = _marker(scene.fixed_frame, stamp, 'body', 0, Marker.CUBE, COLOURS['body'])
    body.pose = _pose(pose.position, pose.quaternion())
    body.scale.x, body.scale.y, body.scale.z = (float(v) for v in scene.body_size)
    segments = [(pose.position, pose.position + AXIS_LENGTH_FACTOR * scene.length * axis,
                 colour)
                for axis, colour in zip(pose.rotation.T, COLOURS['principal_axes'])]
    return [body, _lines(scene, stamp, 'principal_axes', segments, COLOURS['body'])]


def static_markers(scene: Scene, stamp: Any) -> list[Marker]:
    """Return the mounts, their labels, the dampers, the TRA and the elastic centre."""
    markers = []
    for index, mount in enumerate(scene.mounts):
        markers.append(_cylinder(scene, stamp, 'mounts', index, mount, 1.0,
                                 COLOURS['mount']))
        label = _marker(scene.fixed_frame, stamp, 'mount_labels', index,
                        Marker.TEXT_VIEW_FACING, COLOURS['label'])
        label.pose = _pose(mount.position + MOUNT_LENGTH_FRACTION * scene.length * mount.axis)
        label.scale.z = 0.5 * MOUNT_LENGTH_FRACTION * scene.length
        label.text = mount.name
        markers.append(label)
    names = [mount.name for mount in scene.mounts]
    for damper in scene.dampers:
        markers.append(_cylinder(scene, stamp, 'dampers', names.index(damper.name), damper,
                                 DAMPER_WIDTH_FRACTION, COLOURS['damper']))
    colour = COLOURS['decoupled' if scene.decoupled else 'coupled']
    half = TRA_LENGTH_FACTOR * scene.length * scene.tra_axis
    markers.append(_lines(scene, stamp, 'tra', [(-half, half, colour)], colour))
    if scene.elastic_centre is not None:
        centre = _marker(scene.fixed_frame, stamp, 'elastic_centre', 0, Marker.SPHERE,
                         COLOURS['elastic_centre'])
        centre.pose = _pose(scene.elastic_centre)
        centre.scale.x = centre.scale.y = centre.scale.z = 0.04 * scene.length
        markers.append(centre)
    return markers


def scene_markers(scene: Scene, displacement: np.ndarray, stamp: Any, clear: bool = False,
                  static: Optional[list[Marker]] = None) -> MarkerArray:
    """
    Return the whole scene; ``clear`` puts a DELETEALL first (a new model).

    ``static`` are the scene's :func:`static_markers`, built once per model: they are stamped
    ``stamp`` and reused.
    """
    markers = []
    if clear:
        markers.append(Marker(action=Marker.DELETEALL))
        markers[0].header.frame_id = scene.fixed_frame
        markers[0].header.stamp = stamp
    if static is None:
        static = static_markers(scene, stamp)
    for marker in static:
        marker.header.stamp = stamp
    markers += moving_markers(scene, displacement, stamp) + static
    return MarkerArray(markers=markers)


class MarkerPublisher:
    """
    Publish ``~/markers`` for the node (see the module docstring).

    Parameters
    ----------
    node : rclpy.node.Node
        The node: publisher, timer and clock.
    record : callable
        ``record(publisher, message)``: the node's recorder, called for every array published.

    """

    def __init__(self, node: Any, record: Callable[[Any, Any], None]) -> None:
        self._node = node
        self._record = record
        self.publisher = node.create_publisher(
            MarkerArray, NODE_TOPICS['markers'].name, markers_qos(),
            event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))
        self._timer: Any = None
        self._rate_hz = 0.0
        self._scene: Optional[Scene] = None
        self._static: list[Marker] = []
        self._scale = 0.0
        self._motion: Optional[ModeMotion] = None
        self._start_ns = 0
        self._q = np.zeros(6)
        self._stamp_ns = 0
        self._pending = False
        self._throttle = Throttle()

    def model_changed(self, analysis: Callable[[], Analysis]) -> None:
        """
        Rebuild the scene for a new model and publish it whole; restart the timer.

        Parameters
        ----------
        analysis : callable
            Returns the new model's analysis (a failure is logged, no scene is drawn).

        """
        try:
            result = analysis()
            settings = result.config.node.visualization
            self._scene = build_scene(result)
            self._static = static_markers(self._scene, Time().to_msg())
            self._motion = None if settings.mode == 0 else mode_motion(
                result, self._scene, settings.mode)
        except Exception as error:  # noqa: B902 - a numerical failure must not stop the node
            self._node.get_logger().error(f'cannot draw the scene: {error}')
            self._scene = None
            return
        self._scale = settings.scale
        self._set_rate(settings.rate_hz)
        now = self._node.get_clock().now()
        self._start_ns = now.nanoseconds
        displacement = self._scale * self._q if self._motion is None else \
            self._motion.displacement(0.0)
        self._draw(displacement, now.to_msg(), clear=True)

    def _set_rate(self, rate_hz: float) -> None:
        """Run the timer at ``rate_hz`` (0: none); a failure leaves no timer and is logged."""
        if rate_hz == self._rate_hz and (self._timer is not None or rate_hz == 0.0):
            return
        if self._timer is not None:
            self._node.destroy_timer(self._timer)
            self._timer = None
        self._rate_hz = 0.0
        if rate_hz > 0.0:
            try:
                self._timer = self._node.create_timer(1.0 / rate_hz, self._on_timer)
            except Exception as error:  # noqa: B902 - the markers must not stop the node
                self._node.get_logger().error(f'cannot run ~/markers at {rate_hz:g} Hz: '
                                              f'{error}')
                return
        self._rate_hz = rate_hz

    def step(self, stamp_ns: int, position: np.ndarray) -> None:
        """Keep the state of a simulated step, stamp in ns: it is published at the next tick."""
        self._q = np.array(position, dtype=float)
        self._stamp_ns = stamp_ns
        self._pending = True

    def reset(self) -> None:
        """Show the body at rest again (after ``~/reset``)."""
        self.step(self._node.get_clock().now().nanoseconds, np.zeros(6))

    def _on_timer(self) -> None:
        if self._scene is None:
            return
        if self._motion is not None:
            now = self._node.get_clock().now()
            elapsed = (now.nanoseconds - self._start_ns) * 1e-9
            self._draw(self._motion.displacement(elapsed), now.to_msg())
        elif self._pending:
            self._pending = False
            with np.errstate(over='ignore', invalid='ignore'):
                displacement = self._scale * self._q
            self._draw(displacement, Time(nanoseconds=self._stamp_ns).to_msg())

    def _draw(self, displacement: np.ndarray, stamp: Any, clear: bool = False) -> None:
        """Publish the scene at a displacement; skip (and log) one that cannot be drawn."""
        try:
            q = drawable(displacement)
            if q is None:
                raise ValueError('the displacement is not finite')
            self._publish(scene_markers(self._scene, q, stamp, clear=clear,
                                        static=self._static))
        except Exception as error:  # noqa: B902 - a frame must never stop the node
            if self._throttle.due('frame'):
                self._node.get_logger().warning(f'~/markers skipped a frame: {error}')

    def _publish(self, message: MarkerArray) -> None:
        self.publisher.publish(message)
        self._record(self.publisher, message)
