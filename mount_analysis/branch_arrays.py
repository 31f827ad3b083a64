"""
The branches of frequency-dependent mounts as the padded arrays of a batch of designs.

Mounts have different numbers of Maxwell branches; a batch stores them as (N, n, B) arrays
padded with zeros to the longest list B (a zero branch transmits nothing), the tracks as
(N, n, 3) with zeros where a mount has none, and the structure (branches per mount, which
mounts have a track) once for the batch.
"""

from __future__ import annotations

from typing import Protocol, Sequence

import numpy as np


class BranchedMount(Protocol):
    """What this module reads of a mount (:class:`mount_analysis.model.Mount` has it)."""

    maxwell_stiffness: np.ndarray
    maxwell_damping: np.ndarray
    track: np.ndarray


class MountList(Protocol):
    """A design as this module sees it: its mounts (a ``MountingSystem`` is one)."""

    @property
    def mounts(self) -> Sequence[BranchedMount]:
        """Return the design's mounts."""


def branch_structure(system: MountList) -> tuple[tuple[int, bool], ...]:
    """Return (number of Maxwell branches, has a track) of each mount."""
    return tuple((len(m.maxwell_stiffness), len(m.track) > 0) for m in system.mounts)


def branch_arrays(systems: Sequence[MountList]) -> dict:
    """Return the padded Maxwell and track arrays of a batch and their shared structure."""
    structure = branch_structure(systems[0])
    count, width = len(structure), max([b for b, _ in structure] + [0])
    maxwell = np.zeros((2, len(systems), count, width))
    track = np.zeros((len(systems), count, 3))
    for n, system in enumerate(systems):
        for i, mount in enumerate(system.mounts):
            branches = len(mount.maxwell_stiffness)
            maxwell[0, n, i, :branches] = mount.maxwell_stiffness
            maxwell[1, n, i, :branches] = mount.maxwell_damping
            if len(mount.track):
                track[n, i] = mount.track
    return {'maxwell_stiffness': maxwell[0], 'maxwell_damping': maxwell[1], 'track': track,
            'branch_counts': tuple(b for b, _ in structure),
            'track_mounts': tuple(t for _, t in structure)}
