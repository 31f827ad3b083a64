"""
Static load cases: the body's deflection under its weight and under steady crank torques.

Under a static generalised load f (force and moment about the CG, body frame) the body
settles at q = K^-1 f, with K the springs' static stiffness (Maxwell and inertia-track
branches carry no static load). Spring i then deflects by Theta_i^T [I L_i] q along its own
axes (p, q, r) and puts K_i q into the chassis; the mounts' wrenches sum to f.

A static twist q = [u, theta] (translation of the CG, rotation) is a screw motion (Chasles):
a rotation about an axis along theta through the point theta x u / |theta|^2 (the point of
the axis nearest the CG) with a slide along the axis of pitch theta . u / |theta|^2 (m/rad).
Under a crank torque the screw is the eTRA's: its direction is the eTRA, and the distance of
its axis from the CG and its pitch show the translational coupling that the direction alone
does not.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from mount_analysis.model import DesignArrays
from mount_analysis.mount_axes import local_deflections, local_forces

GRAVITY_CASE = 'gravity'


@dataclass(frozen=True)
class Screw:
    """
    The screw of a twist [u, theta] (batched over leading axes).

    Attributes
    ----------
    direction : numpy.ndarray, shape (..., 3)
        Unit vector along theta.
    point : numpy.ndarray, shape (..., 3)
        Point of the axis nearest the CG, theta x u / |theta|^2 (m, body frame).
    distance_m : numpy.ndarray, shape (...)
        Its distance from the CG (m).
    pitch_m_per_rad : numpy.ndarray, shape (...)
        Slide along the axis per radian of rotation, theta . u / |theta|^2.

    """

    direction: np.ndarray
    point: np.ndarray
    distance_m: np.ndarray
    pitch_m_per_rad: np.ndarray


def twist_screw(twist: np.ndarray) -> Screw:
    """
    Return the screw axis and pitch of twists q = [u, theta] (NaN for a pure translation).

    Parameters
    ----------
    twist : numpy.ndarray, shape (..., 6)
        Translation of the CG (m) and rotation (rad) in the body frame.

    Returns
    -------
    Screw

    """
    translation, rotation = twist[..., :3], twist[..., 3:]
    norm2 = np.einsum('...i,...i->...', rotation, rotation)
    safe = np.where(norm2 > 0.0, norm2, np.nan)
    point = np.cross(rotation, translation) / safe[..., None]
    return Screw(direction=rotation / np.sqrt(safe)[..., None], point=point,
                 distance_m=np.linalg.norm(point, axis=-1),
                 pitch_m_per_rad=np.einsum('...i,...i->...', rotation, translation) / safe)


@dataclass(frozen=True)
class LoadCase:
    """
    One static load case of one design, solved.

    Attributes
    ----------
    name : str
    load : numpy.ndarray, shape (6,)
        Generalised force f (N; N m about the CG).
    displacement : numpy.ndarray, shape (6,)
        q = K^-1 f (m, rad).
    deflection_local : numpy.ndarray, shape (n, 3)
        Each spring's deflection along its p, q, r axes (m).
    wrenches : numpy.ndarray, shape (n, 6)
        Each mount's wrench into the chassis, K_i q, in the body frame.
    force_local : numpy.ndarray, shape (n, 3)
        Its force along the mount's p, q, r axes (N, force on the chassis).
    weight_share : numpy.ndarray, shape (n,)
        Each mount's force along gravity as a fraction of the weight (the gravity case's sum
        to 1; a torque case's to 0: what the torque adds to or takes off each mount).

    """

    name: str
    load: np.ndarray
    displacement: np.ndarray
    deflection_local: np.ndarray
    wrenches: np.ndarray
    force_local: np.ndarray
    weight_share: np.ndarray

    @property
    def equilibrium_residual(self) -> float:
        """Return |sum_i K_i q - f| / |f|: how well the mounts' wrenches balance the load."""
        scale = np.linalg.norm(self.load)
        rest = np.linalg.norm(self.wrenches.sum(axis=0) - self.load)
        return float(rest / scale) if scale > 0.0 else float(rest)


def torque_case_name(torque: float) -> str:
    """Return the name of the load case of a static crank torque, e.g. ``torque_+200``."""
    return f'torque_{torque:+g}'


def static_loads(design: DesignArrays, gravity: Sequence[float],
                 torques: Sequence[float]) -> list[tuple[str, np.ndarray]]:
    """
    Return the named generalised loads: the weight (named ``gravity``), then each torque.

    Parameters
    ----------
    design : DesignArrays
        Design 0 is used.
    gravity : sequence of float, shape (3,)
        Gravity in the body frame (m/s^2).
    torques : sequence of float
        Static crank torques about the torque axis (N m).

    """
    weight = np.zeros(6)
    weight[:3] = design.mass[0] * np.asarray(gravity, dtype=float)
    unit_torque = design.torque_vector()[0]
    return [(GRAVITY_CASE, weight)] + [(torque_case_name(t), t * unit_torque) for t in torques]


def solve_load_cases(design: DesignArrays, loads: Sequence[tuple[str, np.ndarray]],
                     gravity: Sequence[float]) -> list[LoadCase]:
    """
    Solve static load cases with the springs' static stiffness.

    Parameters
    ----------
    design : DesignArrays
        A batch of one design.
    loads : sequence of (name, numpy.ndarray of shape (6,))
        Named generalised loads (:func:`static_loads`).
    gravity : sequence of float, shape (3,)
        Gravity (m/s^2): the direction and size of the weight the shares are fractions of.

    Returns
    -------
    list of LoadCase

    Raises
    ------
    ValueError
        When K is singular (the mounts leave a rigid-body mode: no static equilibrium).

    """
    stiffness = design.stiffness_matrix()[0]
    forces = np.array([load for _, load in loads], dtype=float)
    try:
        displacement = np.linalg.solve(stiffness, forces.T).T
    except np.linalg.LinAlgError:
        raise ValueError('the stiffness matrix is singular: the mounts leave a rigid-body '
                         'mode, so there is no static equilibrium') from None
    wrenches = np.einsum('mij,cj->cmi', design.mount_stiffness_matrices()[0], displacement)
    deflection = local_deflections(design, displacement[None])[0]
    force = local_forces(design, wrenches[None])[0]
    down = np.asarray(gravity, dtype=float)
    weight = design.mass[0] * np.linalg.norm(down)
    share = wrenches[..., :3] @ (down / np.linalg.norm(down)) / weight
    return [LoadCase(name, forces[c], displacement[c], deflection[c], wrenches[c], force[c],
                     share[c]) for c, (name, _) in enumerate(loads)]


def static_screw(design: DesignArrays) -> Screw:
    """Return the screw of the static twist K^-1 T under a crank torque (batched, (N,))."""
    twist = np.linalg.solve(design.stiffness_matrix(), design.torque_vector()[..., None])
    return twist_screw(twist[..., 0])
