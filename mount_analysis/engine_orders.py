"""
Engine-order excitation: the generalised force of each engine order at a crank speed.

An engine order k excites the body at k times the crank frequency, f = k rpm / 60. Each order
carries, as a complex amplitude F_k (the time signal is Re(F_k e^(i k theta)), theta the crank
angle of throw 1 from top dead centre):

- a crank torque about the torque axis, amplitude A_k(rpm) (N m) from a torque map or a
  constant, with phase 0; and
- for k = 1 and 2, the shaking forces and rocking couples of the reciprocating masses.

The reciprocating (shaking) forces follow the standard first- and second-order balance
formulas of the slider crank, truncated after the second harmonic (e.g. C. F. Taylor, The
Internal-Combustion Engine in Theory and Practice, Vol. 2, rev. ed., MIT Press, 1985, the
chapter on engine balance): cylinder j, with reciprocating mass m, crank radius
r = stroke / 2 and rod ratio lambda = r / l, pushes along its own axis e_j with

    F_j = m r w^2 [cos(a_j) + lambda cos(2 a_j)],   a_j = theta - phi_j - beta_j,

where w is the crank speed, phi_j the angle of the cylinder's throw behind throw 1 and beta_j
the angle of the cylinder's axis from the body's up direction about the crank axis (the bank
angle: 0 inline, +/- V / 2 in a V). The force acts on the crank axis at the cylinder's
station, so about the CG it adds the couple (c + x_j a) x e_j F_j. The rotating masses are
taken as balanced by counterweights, and the reciprocating inertia torque is part of the crank
torque (the torque map).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LAYOUTS = ('inline', 'v')
# Throw angles (deg) of the usual inline cranks, cylinder by cylinder.
STANDARD_INLINE_CRANKS = {
    1: (0.0,),
    2: (0.0, 180.0),
    3: (0.0, 120.0, 240.0),
    4: (0.0, 180.0, 180.0, 0.0),
    5: (0.0, 144.0, 288.0, 72.0, 216.0),
    6: (0.0, 120.0, 240.0, 240.0, 120.0, 0.0),
}
SHAKING_ORDERS = (1.0, 2.0)


@dataclass(frozen=True)
class EngineGeometry:
    """
    Crank geometry of a reciprocating engine (no cylinders: no shaking forces).

    Attributes
    ----------
    cylinders : int
        Number of cylinders (0: none modelled).
    layout : {'inline', 'v'}
        Inline, or a V whose cylinders alternate between the banks (1 left, 2 right, ...),
        the two cylinders of a pair at the same station along the crank.
    bank_angle_deg : float
        Angle between the banks of a V (deg).
    crank_angles_deg : tuple of float
        Throw angle phi_j of each cylinder behind throw 1 (deg).
    reciprocating_mass : float
        Reciprocating mass per cylinder (piston, pin, small end of the rod) (kg).
    stroke, rod_length : float
        Stroke 2 r and connecting-rod length l (m).
    cylinder_spacing : float
        Distance between neighbouring stations along the crank (m).
    crank_center : tuple of float
        Midpoint of the crank axis in the body frame (m).

    """

    cylinders: int = 0
    layout: str = 'inline'
    bank_angle_deg: float = 90.0
    crank_angles_deg: tuple[float, ...] = ()
    reciprocating_mass: float = 0.0
    stroke: float = 0.09
    rod_length: float = 0.15
    cylinder_spacing: float = 0.09
    crank_center: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def bank_angles_deg(self) -> np.ndarray:
        """Return beta_j, each cylinder's axis from the up direction (deg), shape (cylinders,)."""
        if self.layout == 'inline':
            return np.zeros(self.cylinders)
        half = 0.5 * self.bank_angle_deg
        return np.where(np.arange(self.cylinders) % 2 == 0, half, -half)

    def stations(self) -> np.ndarray:
        """Return each cylinder's station x_j along the crank from its midpoint (m)."""
        rows = self.cylinders if self.layout == 'inline' else (self.cylinders + 1) // 2
        row = np.arange(self.cylinders) if self.layout == 'inline' \
            else np.arange(self.cylinders) // 2
        return (row - 0.5 * (rows - 1)) * self.cylinder_spacing


def crank_frame(torque_axis: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Return the crank axis a, the up direction u and a x u, unit vectors in the body frame.

    ``u`` is the body z axis made perpendicular to the crank axis (the cylinders of an inline
    engine point along it).

    Raises
    ------
    ValueError
        When the crank axis is along body z (no up direction across it).

    """
    axis = np.asarray(torque_axis, dtype=float) / np.linalg.norm(torque_axis)
    up = np.array([0.0, 0.0, 1.0]) - axis[2] * axis
    norm = np.linalg.norm(up)
    if norm < 1e-6:
        raise ValueError('the crank (torque) axis is along body z: the cylinders have no up '
                         'direction across it')
    up = up / norm
    return axis, up, np.cross(axis, up)


def shaking_amplitude(geometry: EngineGeometry, torque_axis: np.ndarray,
                      order: float) -> np.ndarray:
    """
    Return the shaking force and couple per (rad/s)^2 of crank speed, complex, shape (6,).

    Multiplied by w^2 (w the crank speed in rad/s) it is the complex generalised force
    [F; M about the CG] of the reciprocating masses at engine order ``order``: nonzero for
    orders 1 and 2 only (see the module notes for the formula and its source).
    """
    if geometry.cylinders == 0 or order not in SHAKING_ORDERS:
        return np.zeros(6, dtype=complex)
    axis, up, across = crank_frame(torque_axis)
    beta = np.radians(geometry.bank_angles_deg())
    phase = np.radians(np.asarray(geometry.crank_angles_deg, dtype=float)) + beta
    directions = np.cos(beta)[:, None] * up + np.sin(beta)[:, None] * across
    radius = 0.5 * geometry.stroke
    scale = geometry.reciprocating_mass * radius
    if order == 2.0:
        scale *= radius / geometry.rod_length
    phasors = scale * np.exp(-1j * order * phase)
    forces = phasors[:, None] * directions
    points = np.asarray(geometry.crank_center, dtype=float) + geometry.stations()[:, None] * axis
    couples = np.cross(points, directions) * phasors[:, None]
    return np.concatenate([forces.sum(axis=0), couples.sum(axis=0)])
