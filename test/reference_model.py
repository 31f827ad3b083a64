"""
An independent assembly of M, K and C from a parameters file, for the tests to compare with.

It shares no code with the package's assembly except the rotation matrix of Eq. (4): each
mount element is summed from its strain energy, sum_j k_j g_j g_j^T with g_j = [e_j; r x e_j]
and e_j the mount's p, q, r axes (k_b, k_c, k_a). ``with_mount`` changes one mount of a
system, as the tests that vary a design need.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from mount_analysis.model import MountingSystem, rotation_matrix
from mount_analysis.params import load_parameters_file
import numpy as np


def element(rates, angles, position) -> np.ndarray:
    """Return a tri-axial element's 6x6 matrix: sum_j k_j g_j g_j^T, g_j = [e_j; r x e_j]."""
    theta = rotation_matrix(angles)
    k_a, k_b, k_c = rates
    matrix = np.zeros((6, 6))
    for rate, axis in zip((k_b, k_c, k_a), theta.T):
        g = np.concatenate([axis, np.cross(position, axis)])
        matrix += rate * np.outer(g, g)
    return matrix


def body_frame_rates(rates, angles) -> np.ndarray:
    """Return a mount's 3x3 rates in the body frame: sum_j k_j e_j e_j^T over its p, q, r axes."""
    k_a, k_b, k_c = rates
    matrix = np.zeros((3, 3))
    for rate, axis in zip((k_b, k_c, k_a), rotation_matrix(angles).T):
        matrix += rate * np.outer(axis, axis)
    return matrix


def with_mount(system: MountingSystem, index: int, **changes) -> MountingSystem:
    """Return a copy of ``system`` with mount ``index`` changed (dataclasses.replace)."""
    mounts = list(system.mounts)
    mounts[index] = replace(mounts[index], **changes)
    return replace(system, mounts=tuple(mounts))


def reference_matrices(config_path: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Assemble M, K, C from the file's parameters by strain energy (independent assembly)."""
    params = load_parameters_file(config_path)
    ixx, iyy, izz, ixy, ixz, iyz = params['body.inertia']
    mass = np.zeros((6, 6))
    mass[:3, :3] = params['body.mass'] * np.eye(3)
    mass[3:, 3:] = [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]
    stiffness = np.zeros((6, 6))
    damping = np.zeros((6, 6))
    for name in params['mount_names']:
        position = np.array(params[f'mounts.{name}.position'])
        angles = np.array(params.get(f'mounts.{name}.orientation_deg', [0.0, 0.0, 0.0]))
        damper = np.array(params.get(f'mounts.{name}.damper_position') or position)
        damper_angles = np.array(params.get(f'mounts.{name}.damper_orientation_deg') or angles)
        stiffness += element(params[f'mounts.{name}.stiffness'], angles, position)
        damping += element(params[f'mounts.{name}.damping'], damper_angles, damper)
    return mass, stiffness, damping


def branch_stiffness(params: dict[str, Any], name: str, omega: float) -> complex:
    """Return the Maxwell and track branches' K*(w) along the compression axis (N/m)."""
    total = 0j
    for k, c in zip(params.get(f'mounts.{name}.maxwell_stiffness', []),
                    params.get(f'mounts.{name}.maxwell_damping', [])):
        if k > 0.0 and c > 0.0:
            total += 1.0 / (1.0 / k + 1.0 / (1j * omega * c))
    track = params.get(f'mounts.{name}.track', [])
    if track and track[0] > 0.0 and (track[1] > 0.0 or track[2] > 0.0):
        k, c, m = track
        total += 1.0 / (1.0 / k + 1.0 / (1j * omega * c - omega ** 2 * m))
    return total


def mount_matrices(params: dict[str, Any], omega: float) -> dict[str, np.ndarray]:
    """Return each mount's complex 6x6 K_i + i w C_i + K*_branches g g^T."""
    matrices = {}
    for name in params['mount_names']:
        position = np.asarray(params[f'mounts.{name}.position'])
        angles = np.asarray(params.get(f'mounts.{name}.orientation_deg', [0.0] * 3))
        damper = np.asarray(params.get(f'mounts.{name}.damper_position') or position)
        damper_angles = np.asarray(params.get(f'mounts.{name}.damper_orientation_deg')
                                   or angles)
        axis = rotation_matrix(angles)[:, 2]
        g = np.concatenate([axis, np.cross(position, axis)])
        matrices[name] = (element(params[f'mounts.{name}.stiffness'], angles, position)
                          + 1j * omega * element(params[f'mounts.{name}.damping'],
                                                 damper_angles, damper)
                          + branch_stiffness(params, name, omega) * np.outer(g, g))
    return matrices
