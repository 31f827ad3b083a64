"""
The 3-D scene of a mounting system: the geometry shared by ``~/markers`` and the animations.

Frames
------
The scene is drawn in a fixed frame (``visualization.fixed_frame``, default ``chassis``) that
coincides with the body frame at rest: origin at the centre of gravity, the body axes, z up.
The body frame moves with the powertrain; the mounts' chassis sides, the dampers, the TRA and
the elastic centre are drawn where they are at rest, the box and its principal axes move.

Motion
------
A displacement q = [x, y, z, theta_x, theta_y, theta_z] moves the box to the position q[:3]
and turns it by the rotation vector q[3:] (exactly, so a magnified rotation is not distorted).
The live view shows ``visualization.scale`` times the simulated q. A mode animation shows
q(t) = A Im(u exp(2 pi i f t / time_scale)), which is A u sin(2 pi f t / time_scale) for an
undamped (real) mode shape u of natural frequency f; for a complex mode the dofs keep their
phases. A is the mode's display amplitude (:func:`mode_amplitude`): the largest motion of a
mount point or the CG is :data:`MODE_MOTION_FRACTION` of the box's largest side.

Nothing here imports ROS or matplotlib.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
from scipy.spatial.transform import Rotation

from mount_analysis.analysis import Analysis
from mount_analysis.model import point_transfer_matrix, rotation_matrix

MODE_MOTION_FRACTION = 0.15
ELASTIC_CENTRE_TOLERANCE = 1e-3
MIN_SIDE_FRACTION = 0.05
# Drawn sizes, as fractions of the box's largest side: a mount's length, a principal axis's
# length, half the TRA line's length.
MOUNT_LENGTH_FRACTION = 0.2
AXIS_LENGTH_FACTOR = 0.75
TRA_LENGTH_FACTOR = 0.8
COLOURS = {
    'body': (0.55, 0.6, 0.65, 0.6),
    'mount': (0.15, 0.35, 0.85, 1.0),
    'damper': (0.6, 0.2, 0.7, 1.0),
    'label': (0.1, 0.1, 0.1, 1.0),
    'decoupled': (0.1, 0.7, 0.2, 1.0),
    'coupled': (1.0, 0.55, 0.0, 1.0),
    'elastic_centre': (0.85, 0.1, 0.1, 1.0),
    'principal_axes': ((0.8, 0.2, 0.2, 1.0), (0.2, 0.6, 0.2, 1.0), (0.2, 0.3, 0.8, 1.0)),
}


@dataclass(frozen=True)
class Element:
    """
    A mount's spring or a separately placed damper.

    Attributes
    ----------
    name : str
        The mount's name.
    position : numpy.ndarray, shape (3,)
        Elastic centre (spring) or damper position in the fixed frame (m).
    axis : numpy.ndarray, shape (3,)
        Unit compression axis r: the third column of Theta.

    """

    name: str
    position: np.ndarray
    axis: np.ndarray


@dataclass(frozen=True)
class Scene:
    """
    Everything drawn of one mounting system, at rest.

    Attributes
    ----------
    fixed_frame : str
        Frame of the scene (see the module docstring).
    body_size : numpy.ndarray, shape (3,)
        Sides of the box along the principal axes (m).
    body_axes : numpy.ndarray, shape (3, 3)
        Principal axes of inertia as columns (right-handed), ascending moments.
    mounts : tuple of Element
        One per mount, in order.
    dampers : tuple of Element
        The dampers placed or oriented elsewhere than their springs.
    tra_axis : numpy.ndarray, shape (3,)
        Unit direction of the torque roll axis (through the CG).
    decoupled : bool
        The TRA decoupling status (colours the TRA line).
    elastic_centre : numpy.ndarray, shape (3,), or None
        Where a force gives pure translation, when such a point exists.

    """

    fixed_frame: str
    body_size: np.ndarray
    body_axes: np.ndarray
    mounts: tuple[Element, ...]
    dampers: tuple[Element, ...]
    tra_axis: np.ndarray
    decoupled: bool
    elastic_centre: Optional[np.ndarray]

    @property
    def length(self) -> float:
        """Return the scene's length scale: the box's largest side (m)."""
        return float(np.max(self.body_size))


@dataclass(frozen=True)
class BodyPose:
    """Pose of the powertrain box: centre (m) and rotation (columns: its axes)."""

    position: np.ndarray
    rotation: np.ndarray

    def quaternion(self) -> np.ndarray:
        """Return the rotation as a unit quaternion [x, y, z, w]."""
        return Rotation.from_matrix(self.rotation).as_quat()

    def corners(self, size: np.ndarray) -> np.ndarray:
        """Return the 8 corners of a box of sides ``size`` at this pose, shape (8, 3)."""
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        return self.position + (signs * 0.5 * np.asarray(size)) @ self.rotation.T


def principal_axes(inertia: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the principal moments (ascending) and axes (columns, right-handed) of J.

    Each axis is signed so that its largest component is positive, then the third is flipped
    if needed to make the frame right-handed.
    """
    moments, axes = np.linalg.eigh(np.asarray(inertia, dtype=float))
    largest = np.argmax(np.abs(axes), axis=0)
    axes = axes * np.sign(axes[largest, np.arange(3)])
    if np.linalg.det(axes) < 0.0:
        axes[:, 2] = -axes[:, 2]
    return moments, axes


def box_size(mass: float, moments: np.ndarray) -> np.ndarray:
    """
    Return the sides of the uniform box with this mass and principal moments (m).

    From I_i = m (a_j^2 + a_k^2) / 12: a_i^2 = 6 (I_j + I_k - I_i) / m. A side that would be
    (nearly) zero, a flat body, is drawn as :data:`MIN_SIDE_FRACTION` of the largest.
    """
    moments = np.asarray(moments, dtype=float)
    squares = 6.0 * (moments.sum() - 2.0 * moments) / mass
    sides = np.sqrt(np.clip(squares, 0.0, None))
    return np.maximum(sides, MIN_SIDE_FRACTION * np.max(sides))


def elastic_centre(stiffness: np.ndarray, length: float) -> Optional[np.ndarray]:
    """
    Return the elastic centre of a 6x6 stiffness matrix about the CG, or None.

    Moving the reference point to e changes the coupling block to K_tr - K_tt L(e) (L the
    lever matrix of Eq. 7); the elastic centre is the e that makes it zero. It exists when
    K_tt^-1 K_tr is a lever matrix, to :data:`ELASTIC_CENTRE_TOLERANCE` relative to the
    larger of its own size and ``length`` (m, the system's size: a centre at the CG has a
    lever matrix of round-off only); otherwise, and for a singular K_tt, None.
    """
    stiffness = np.asarray(stiffness, dtype=float)
    try:
        lever = np.linalg.solve(stiffness[:3, :3], stiffness[:3, 3:])
    except np.linalg.LinAlgError:
        return None
    # L(e) = [[0, ez, -ey], [-ez, 0, ex], [ey, -ex, 0]]: the skew part of the solution.
    centre = 0.5 * np.array([lever[1, 2] - lever[2, 1], lever[2, 0] - lever[0, 2],
                             lever[0, 1] - lever[1, 0]])
    rest = lever - point_transfer_matrix(centre)[:, 3:]
    size = max(float(np.linalg.norm(lever)), length)
    if np.linalg.norm(rest) > ELASTIC_CENTRE_TOLERANCE * size:
        return None
    return centre


def build_scene(analysis: Analysis) -> Scene:
    """Return the scene of an analysed configuration (its ``visualization`` settings too)."""
    config = analysis.config
    system = config.system
    moments, axes = principal_axes(system.body.inertia)
    given = config.node.visualization.body_size
    size = np.array(given, dtype=float) if given else box_size(system.body.mass, moments)
    mounts, dampers = [], []
    for mount in system.mounts:
        position = np.asarray(mount.position, dtype=float)
        mounts.append(Element(mount.name, position,
                              rotation_matrix(mount.orientation_deg)[:, 2]))
        damper_position = np.asarray(mount.effective_damper_position, dtype=float)
        damper_angles = np.asarray(mount.effective_damper_orientation_deg, dtype=float)
        if not (np.array_equal(damper_position, position)
                and np.array_equal(damper_angles, mount.orientation_deg)):
            dampers.append(Element(mount.name, damper_position,
                                   rotation_matrix(damper_angles)[:, 2]))
    rotation = analysis.tra.direction[0, 3:]
    return Scene(
        fixed_frame=config.node.visualization.fixed_frame,
        body_size=size,
        body_axes=axes,
        mounts=tuple(mounts),
        dampers=tuple(dampers),
        tra_axis=rotation / np.linalg.norm(rotation),
        decoupled=bool(analysis.tra.decoupled[0]),
        elastic_centre=elastic_centre(analysis.matrices.K[0], float(np.max(size))),
    )


def body_pose(scene: Scene, displacement: np.ndarray) -> BodyPose:
    """Return the box's pose for a (magnified) displacement q of the CG."""
    q = np.asarray(displacement, dtype=float)
    turn = Rotation.from_rotvec(q[3:]).as_matrix()
    return BodyPose(q[:3].copy(), turn @ scene.body_axes)


@dataclass(frozen=True)
class ModeMotion:
    """
    One mode as shown: q(t) = amplitude Im(shape exp(2 pi i frequency t / time_scale)).

    Attributes
    ----------
    label : str
        e.g. ``mode 2 (undamped), 7.81 Hz``.
    shape : numpy.ndarray, shape (6,), complex
        Mode shape (real for an undamped mode).
    frequency_hz : float
        Natural frequency of the mode.
    amplitude : float
        Display amplitude A (see :func:`mode_amplitude`).
    time_scale : float
        Slow-motion factor.

    """

    label: str
    shape: np.ndarray
    frequency_hz: float
    amplitude: float
    time_scale: float

    @property
    def period_s(self) -> float:
        """Return the period of the slowed-down animation (s)."""
        return self.time_scale / self.frequency_hz

    def displacement(self, time_s: float) -> np.ndarray:
        """Return q at animation time ``time_s`` (s), shape (6,)."""
        phase = 2.0 * np.pi * self.frequency_hz * time_s / self.time_scale
        return self.amplitude * np.imag(self.shape * np.exp(1j * phase))


def mode_amplitude(scene: Scene, shape: np.ndarray) -> float:
    """
    Return the display amplitude A of a mode shape.

    A makes the largest |[I L_i] u| over the mount points and the CG :data:`MODE_MOTION_FRACTION`
    of the box's largest side: for a real (undamped) shape that is the largest motion of those
    points; a complex shape's points, out of phase, never all peak at once, and move less.
    """
    points = np.array([mount.position for mount in scene.mounts] + [np.zeros(3)])
    motion = np.linalg.norm(point_transfer_matrix(points) @ np.asarray(shape), axis=-1)
    return MODE_MOTION_FRACTION * scene.length / max(float(np.max(motion)), 1e-300)


def mode_motion(analysis: Analysis, scene: Scene, mode: int,
                time_scale: Optional[float] = None) -> ModeMotion:
    """
    Return the motion of mode ``mode``: 1..6 undamped, -1..-6 complex (ascending frequency).

    Raises
    ------
    ValueError
        For a mode number outside -6..-1, 1..6.

    """
    if mode == 0 or abs(mode) > 6:
        raise ValueError(f'mode must be 1..6 (undamped) or -1..-6 (complex), got {mode}')
    index = abs(mode) - 1
    if mode > 0:
        shape = analysis.undamped.shapes[0, :, index].astype(complex)
        frequency = float(analysis.undamped.frequency_hz[0, index])
        kind = 'undamped'
    else:
        shape = analysis.damped.shapes[0, :, index]
        frequency = float(analysis.damped.natural_frequency_hz[0, index])
        kind = 'complex'
    slow = analysis.config.node.visualization.time_scale if time_scale is None else time_scale
    return ModeMotion(f'mode {abs(mode)} ({kind}), {frequency:.3g} Hz', shape, frequency,
                      mode_amplitude(scene, shape), float(slow))
