"""The augmented system of config/focalized_hydraulic_dynamic.yaml, built by hand for tests."""

import numpy as np


def track_axes(config):
    """Return, per mount with a track, (g, [k_t, c_t, m_t]); g^T q is its compression."""
    result = []
    for mount in config.system.mounts:
        if len(mount.track) == 0:
            continue
        theta, phi, psi = mount.orientation_deg
        assert phi == 0.0 and psi == 0.0
        angle = np.radians(theta)
        axis = np.array([0.0, np.sin(angle), np.cos(angle)])  # r = Theta[:, 2]
        lever = np.cross(mount.position, axis)  # compression = axis . (x + theta x r)
        result.append((np.concatenate([axis, lever]), np.asarray(mount.track)))
    return result


def augmented_system(config):
    """Return A (12 + 2 p, same), B (same, 6) and the summed mount wrench map W (6, same)."""
    matrices = config.system.matrices()
    tracks = track_axes(config)
    size = 12 + 2 * len(tracks)
    inverse = np.linalg.inv(matrices.M)
    system = np.zeros((size, size))
    system[:6, 6:12] = np.eye(6)
    stiffness = matrices.K.copy()
    wrench = np.zeros((6, size))
    wrench[:, 6:12] = matrices.C
    for index, (g, (k, c, m)) in enumerate(tracks):
        row = 12 + 2 * index
        stiffness += k * np.outer(g, g)
        system[6:12, row] = k * inverse @ g
        wrench[:, row] = -k * g
        system[row, row + 1] = 1.0
        system[row + 1, :6] = k * g / m
        system[row + 1, row:row + 2] = -k / m, -c / m
    system[6:12, :6] = -inverse @ stiffness
    system[6:12, 6:12] = -inverse @ matrices.C
    wrench[:, :6] = stiffness
    inputs = np.zeros((size, 6))
    inputs[6:12] = inverse
    return system, inputs, wrench
