"""
Each mount's own axes (p, q, r): the frame its deflections and forces are read in.

A mount's axes are the columns of its spring's Theta (Eq. 4): p and q the two shear
directions, r the compression axis. A vector v in the body frame has the components
Theta^T v along them.
"""

from __future__ import annotations

import numpy as np

from mount_analysis.model import DesignArrays, point_transfer_matrix, rotation_matrix


def mount_frames(design: DesignArrays) -> np.ndarray:
    """Return Theta of every mount's spring, shape (N, n, 3, 3) (columns p, q, r)."""
    return rotation_matrix(design.orientation_deg)


def to_local(frames: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """
    Return body-frame vectors in each mount's axes, Theta_i^T v.

    Parameters
    ----------
    frames : numpy.ndarray, shape (N, n, 3, 3)
        Theta of each mount (:func:`mount_frames`).
    vectors : numpy.ndarray, shape (N, ..., n, 3)
        One vector per mount (real or complex), any axes between design and mount.

    Returns
    -------
    numpy.ndarray, shape (N, ..., n, 3)
        Components along p, q, r.

    """
    extra = vectors.ndim - 3
    theta = frames.reshape(frames.shape[:1] + (1,) * extra + frames.shape[1:])
    return np.einsum('...ji,...j->...i', theta, vectors)


def local_forces(design: DesignArrays, wrenches: np.ndarray) -> np.ndarray:
    """
    Return the force each mount puts into the chassis along its p, q, r axes.

    Parameters
    ----------
    design : DesignArrays
        The batch (N designs, n mounts).
    wrenches : numpy.ndarray, shape (N, ..., n, 6)
        Each mount's wrench into the chassis (force; moment about the CG) in the body frame.

    Returns
    -------
    numpy.ndarray, shape (N, ..., n, 3)

    """
    return to_local(mount_frames(design), wrenches[..., :3])


def local_deflections(design: DesignArrays, displacement: np.ndarray) -> np.ndarray:
    """
    Return each spring's deflection along its p, q, r axes under body displacement q.

    Parameters
    ----------
    design : DesignArrays
        The batch (N designs, n mounts).
    displacement : numpy.ndarray, shape (N, ..., 6)
        Generalised displacements q of the CG.

    Returns
    -------
    numpy.ndarray, shape (N, ..., n, 3)
        Theta_i^T [I L_i] q: how far the body side of spring i moves, in its axes (m).

    """
    transfer = point_transfer_matrix(design.position)  # (N, n, 3, 6)
    extra = displacement.ndim - 2
    transfer = transfer.reshape(transfer.shape[:1] + (1,) * extra + transfer.shape[1:])
    points = np.einsum('...mij,...j->...mi', transfer, displacement)
    return to_local(mount_frames(design), points)


def local_force_maps(design: DesignArrays) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the maps from q and dq/dt to each mount's force along its axes.

    Theta_i^T K_i[:3] and Theta_i^T C_i[:3] (the force rows of the mount's matrices, turned
    into its axes), stacked as (N, 3 n, 6): rows 3 i .. 3 i + 2 are mount i's p, q, r, so that
    the local forces of a response Q(w) are (A_K + i w A_C) Q.
    """
    frames = mount_frames(design)

    def turned(matrices: np.ndarray) -> np.ndarray:
        rows = np.einsum('nmji,nmjk->nmik', frames, matrices[:, :, :3, :])
        return rows.reshape(design.size, -1, 6)

    return turned(design.mount_stiffness_matrices()), turned(design.mount_damping_matrices())
