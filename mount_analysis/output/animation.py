"""
The 3-D scene with matplotlib: stills and mode animations (GIF through the pillow writer).

:func:`frame_data` turns a :class:`~mount_analysis.output.scene.Scene` and a displacement into
the lines and points drawn (the data tests check); :func:`draw_frame` draws them on a 3-D
axes. Matplotlib is used through :class:`matplotlib.figure.Figure` and its Agg canvas only
(no pyplot, no display), like :mod:`mount_analysis.output.plots`.
"""

from __future__ import annotations

from dataclasses import dataclass
import os
from typing import Any, Optional, Sequence

from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
import numpy as np

from mount_analysis.analysis import Analysis
from mount_analysis.output.scene import body_pose, build_scene, COLOURS, mode_motion
from mount_analysis.output.scene import ModeMotion, Scene
from mount_analysis.output.scene import AXIS_LENGTH_FACTOR, MOUNT_LENGTH_FRACTION
from mount_analysis.output.scene import TRA_LENGTH_FACTOR

# The corners of each face of a box, as indices into BodyPose.corners().
BOX_FACES = ((0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5))
DPI = 90


@dataclass(frozen=True)
class FrameData:
    """
    What one frame draws, in the fixed frame (m).

    Attributes
    ----------
    box : numpy.ndarray, shape (8, 3)
        Corners of the powertrain box.
    principal_axes : numpy.ndarray, shape (3, 2, 3)
        Start and end of each principal axis (moving with the box).
    mounts : numpy.ndarray, shape (n, 2, 3)
        Each mount as a segment along its compression axis, centred on its elastic centre.
    mount_names : tuple of str
    dampers : numpy.ndarray, shape (d, 2, 3)
        Separately placed dampers, likewise.
    tra : numpy.ndarray, shape (2, 3)
        The TRA line through the CG.
    elastic_centre : numpy.ndarray, shape (3,), or None

    """

    box: np.ndarray
    principal_axes: np.ndarray
    mounts: np.ndarray
    mount_names: tuple[str, ...]
    dampers: np.ndarray
    tra: np.ndarray
    elastic_centre: Optional[np.ndarray]


def _segments(elements: Sequence[Any], length: float) -> np.ndarray:
    half = 0.5 * length
    return np.array([[e.position - half * e.axis, e.position + half * e.axis]
                     for e in elements]).reshape(-1, 2, 3)


def frame_data(scene: Scene, displacement: np.ndarray) -> FrameData:
    """Return the geometry drawn for a (magnified) displacement q."""
    pose = body_pose(scene, displacement)
    reach = AXIS_LENGTH_FACTOR * scene.length
    mount_length = MOUNT_LENGTH_FRACTION * scene.length
    return FrameData(
        box=pose.corners(scene.body_size),
        principal_axes=np.array([[pose.position, pose.position + reach * axis]
                                 for axis in pose.rotation.T]),
        mounts=_segments(scene.mounts, mount_length),
        mount_names=tuple(mount.name for mount in scene.mounts),
        dampers=_segments(scene.dampers, mount_length),
        tra=np.array([-1.0, 1.0])[:, None] * TRA_LENGTH_FACTOR * scene.length * scene.tra_axis,
        elastic_centre=scene.elastic_centre,
    )


def _limits(scene: Scene) -> float:
    points = [mount.position for mount in scene.mounts] + [0.5 * scene.body_size]
    return 0.9 * max(float(np.max(np.abs(points))), TRA_LENGTH_FACTOR * scene.length)


def draw_frame(axes: Any, scene: Scene, data: FrameData, title: str = '') -> None:
    """Draw one frame on a 3-D axes (cleared first)."""
    axes.cla()
    faces = [[data.box[i] for i in face] for face in BOX_FACES]
    axes.add_collection3d(Poly3DCollection(faces, facecolor=COLOURS['body'][:3], alpha=0.35,
                                           edgecolor='0.3', linewidth=0.5))
    for segment, colour in zip(data.principal_axes, COLOURS['principal_axes']):
        axes.plot(*segment.T, color=colour[:3], linewidth=1.0)
    for segment, name in zip(data.mounts, data.mount_names):
        axes.plot(*segment.T, color=COLOURS['mount'][:3], linewidth=5.0, solid_capstyle='butt')
        axes.text(*segment[1], f' {name}', fontsize=7, color=COLOURS['label'][:3])
    for segment in data.dampers:
        axes.plot(*segment.T, color=COLOURS['damper'][:3], linewidth=2.5)
    tra_colour = COLOURS['decoupled' if scene.decoupled else 'coupled'][:3]
    axes.plot(*data.tra.T, color=tra_colour, linewidth=2.0, linestyle='--')
    if data.elastic_centre is not None:
        axes.scatter(*data.elastic_centre, color=COLOURS['elastic_centre'][:3], s=20)
    limit = _limits(scene)
    axes.set_xlim(-limit, limit)
    axes.set_ylim(-limit, limit)
    axes.set_zlim(-limit, limit)
    axes.set_box_aspect((1, 1, 1))
    axes.set_xlabel('x (m)', fontsize=7)
    axes.set_ylabel('y (m)', fontsize=7)
    axes.set_zlabel('z (m)', fontsize=7)
    axes.tick_params(labelsize=6)
    axes.set_title(title, fontsize=8)


def _figure(count: int) -> tuple[Figure, list[Any]]:
    rows, columns = (1, 1) if count == 1 else (2, (count + 1) // 2)
    size = (6.4, 5.6) if count == 1 else (3.6 * columns, 3.4 * rows)
    figure = Figure(figsize=size, dpi=DPI)
    FigureCanvasAgg(figure)
    axes = [figure.add_subplot(rows, columns, i + 1, projection='3d') for i in range(count)]
    figure.subplots_adjust(left=0.0, right=1.0, bottom=0.02, top=0.93, wspace=0.0)
    return figure, axes


def motions(analysis: Analysis, modes: Sequence[int]) -> tuple[Scene, list[ModeMotion]]:
    """Return the scene and the motion of each mode number (1..6, -1..-6)."""
    scene = build_scene(analysis)
    return scene, [mode_motion(analysis, scene, mode) for mode in modes]


def animation_displacements(motion: ModeMotion, frames: int) -> np.ndarray:
    """Return q at ``frames`` instants evenly over one period, from t = 0, shape (frames, 6)."""
    times = np.arange(frames) * motion.period_s / frames
    return np.array([motion.displacement(t) for t in times])


def still_figure(scene: Scene, motion: Optional[ModeMotion], title: str) -> Figure:
    """Return a still: the scene at rest, or a mode at its largest displacement."""
    figure, (axes,) = _figure(1)
    displacement = np.zeros(6) if motion is None else motion.displacement(
        motion.period_s / 4.0)
    draw_frame(axes, scene, frame_data(scene, displacement), title)
    return figure


def write_animation(scene: Scene, mode_motions: Sequence[ModeMotion], path: str | os.PathLike,
                    frames: int = 24, fps: int = 12) -> None:
    """
    Write a GIF of one or several modes (a grid), one period each, with the pillow writer.

    Raises
    ------
    OSError
        When the file cannot be written.

    """
    figure, axes = _figure(len(mode_motions))
    displacements = [animation_displacements(motion, frames) for motion in mode_motions]

    def update(frame: int) -> list[Any]:
        for axis, motion, series in zip(axes, mode_motions, displacements):
            draw_frame(axis, scene, frame_data(scene, series[frame]), motion.label)
        return []

    animation = FuncAnimation(figure, update, frames=frames, blit=False)
    animation.save(os.fspath(path), writer=PillowWriter(fps=fps), dpi=DPI)


def mode_file(number: int) -> str:
    """Return the file name of the still of undamped mode ``number`` (1..6) in a report."""
    return f'mode_{number}.png'


def mode_stills(analysis: Analysis, name: str) -> dict[str, Figure]:
    """Return a still of each undamped mode at its largest displacement, by file name."""
    scene, mode_motions = motions(analysis, range(1, 7))
    return {mode_file(number): still_figure(scene, motion, f'{name}: {motion.label}')
            for number, motion in enumerate(mode_motions, start=1)}
