"""
The baseline of the benches: a straightforward per-design implementation with scipy.

This is what one would write for one design at a time (as the usual per-design scripts do):
assemble M, K, C mount by mount with 6x6 numpy arrays, ``scipy.linalg.eigh(K, M)`` for the
undamped modes, ``scipy.linalg.eig`` of the 12x12 state matrix for the complex modes, and the
TRA residuals of Eqs. (30a,b) from their definition. It shares no code with the package.
"""

from dataclasses import dataclass

import numpy as np
import scipy.linalg


def rotation(angles_deg: np.ndarray) -> np.ndarray:
    """Return Theta of the paper's Eq. (4) for Euler angles (theta, phi, psi) in degrees."""
    theta, phi, psi = np.radians(angles_deg)
    ct, st, cf, sf, cp, sp = (np.cos(theta), np.sin(theta), np.cos(phi), np.sin(phi),
                              np.cos(psi), np.sin(psi))
    return np.array([[cf * cp, ct * sp + st * sf * cp, st * sp - ct * sf * cp],
                     [-cf * sp, ct * cp - st * sf * sp, st * cp + ct * sf * sp],
                     [sf, -st * cf, ct * cf]])


def element(rates: np.ndarray, angles_deg: np.ndarray, position: np.ndarray) -> np.ndarray:
    """Return the 6x6 matrix T^T Theta diag(b, c, a) Theta^T T of one tri-axial element."""
    theta = rotation(angles_deg)
    local = theta @ np.diag([rates[1], rates[2], rates[0]]) @ theta.T
    x, y, z = position
    transfer = np.hstack([np.eye(3), np.array([[0, z, -y], [-z, 0, x], [y, -x, 0]])])
    return transfer.T @ local @ transfer


@dataclass(frozen=True)
class Design:
    """One design as plain arrays: mass, inertia and per-mount (n, 3) arrays."""

    mass: float
    inertia: np.ndarray
    torque_axis: np.ndarray
    position: np.ndarray
    orientation_deg: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    damper_position: np.ndarray
    damper_orientation_deg: np.ndarray


def design_of(designs, index: int) -> Design:
    """Return design ``index`` of a package DesignArrays batch as plain arrays."""
    return Design(float(designs.mass[index]), designs.inertia[index],
                  designs.torque_axis[index], designs.position[index],
                  designs.orientation_deg[index], designs.stiffness[index],
                  designs.damping[index], designs.damper_position[index],
                  designs.damper_orientation_deg[index])


def assemble(design: Design) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return M, K, C (mount damping model) and the unit torque vector T."""
    mass = np.zeros((6, 6))
    mass[:3, :3] = design.mass * np.eye(3)
    mass[3:, 3:] = design.inertia
    stiffness = np.zeros((6, 6))
    damping = np.zeros((6, 6))
    for i in range(design.position.shape[0]):
        stiffness += element(design.stiffness[i], design.orientation_deg[i],
                             design.position[i])
        damping += element(design.damping[i], design.damper_orientation_deg[i],
                           design.damper_position[i])
    torque = np.concatenate([np.zeros(3), design.torque_axis])
    return mass, stiffness, damping, torque


def residual(mass: np.ndarray, matrix: np.ndarray, q: np.ndarray) -> float:
    """Return the sine of the angle between M^-1/2 X q and M^1/2 q."""
    image = matrix @ q
    image_norm2 = image @ np.linalg.solve(mass, image)
    along = q @ image
    cosine2 = along * along / (image_norm2 * (q @ mass @ q))
    return float(np.sqrt(max(0.0, 1.0 - cosine2)))


def undamped(mass: np.ndarray, stiffness: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the natural frequencies (Hz) and the KED (%) from scipy.linalg.eigh(K, M)."""
    eigenvalues, shapes = scipy.linalg.eigh(stiffness, mass)
    energy = shapes * (mass @ shapes)
    return np.sqrt(eigenvalues) / (2.0 * np.pi), 100.0 * energy / energy.sum(axis=0)


def damped(mass: np.ndarray, stiffness: np.ndarray,
           damping: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the upper-half-plane poles (by |pole|) and the damping ratios."""
    inverse = np.linalg.inv(mass)
    system = np.block([[np.zeros((6, 6)), np.eye(6)], [-inverse @ stiffness, -inverse @ damping]])
    poles = scipy.linalg.eig(system, right=True)[0]
    poles = poles[np.argsort(-poles.imag)][:6]
    poles = poles[np.argsort(np.abs(poles))]
    return poles, -poles.real / np.abs(poles)


def tra(mass: np.ndarray, stiffness: np.ndarray, damping: np.ndarray, torque: np.ndarray,
        tolerance: float) -> tuple[float, float, bool]:
    """Return the stiffness and damping residuals of Eqs. (30a,b) and the decoupled flag."""
    q = np.linalg.solve(mass, torque)
    q = q / np.sqrt(q @ mass @ q)
    stiffness_residual = residual(mass, stiffness, q)
    damping_residual = residual(mass, damping, q)
    return stiffness_residual, damping_residual, bool(
        stiffness_residual < tolerance and damping_residual < tolerance)


def full_analysis(design: Design, tolerance: float = 0.01) -> dict:
    """Return the modes, KED, complex modes and TRA status of one design."""
    mass, stiffness, damping, torque = assemble(design)
    frequency, ked = undamped(mass, stiffness)
    poles, ratio = damped(mass, stiffness, damping)
    stiffness_residual, damping_residual, decoupled = tra(mass, stiffness, damping, torque,
                                                          tolerance)
    return {'frequency_hz': frequency, 'ked_percent': ked, 'poles': poles,
            'damping_ratio': ratio, 'stiffness_residual': stiffness_residual,
            'damping_residual': damping_residual, 'decoupled': decoupled}


def study_analysis(design: Design, tolerance: float = 0.01) -> dict:
    """Return what a tolerance study needs: frequencies, KED purity, TRA residuals."""
    mass, stiffness, damping, torque = assemble(design)
    frequency, ked = undamped(mass, stiffness)
    stiffness_residual, damping_residual, decoupled = tra(mass, stiffness, damping, torque,
                                                          tolerance)
    return {'frequency_hz': frequency, 'ked_purity_percent': ked.max(axis=0),
            'stiffness_residual': stiffness_residual, 'damping_residual': damping_residual,
            'decoupled': decoupled}
