"""
The per-design results of a tolerance study, one array per figure with a leading design axis.

:class:`DesignResults` is what :func:`mount_analysis.studies.tolerance.analyse_designs`
returns for a batch, what a chunk of a study (in process or on dask) sends back, and what
:func:`mount_analysis.studies.statistics.robustness_document` summarises.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Sequence

import numpy as np


@dataclass(frozen=True)
class DesignResults:
    """
    Per-design results of a study (failed designs hold NaN, -1 and False).

    Attributes
    ----------
    valid : numpy.ndarray of bool, shape (S,)
    frequency_hz : numpy.ndarray, shape (S, 6)
        Undamped natural frequencies, ascending.
    ked_purity_percent : numpy.ndarray, shape (S, 6)
        Largest kinetic-energy entry of each mode (100: a pure single-dof mode).
    dominant_dof : numpy.ndarray of int, shape (S, 6)
    stiffness_residual, damping_residual : numpy.ndarray, shape (S,)
        TRA decoupling residuals of Eqs. (30a,b).
    static_coupling_ratio : numpy.ndarray, shape (S,)
        |Q_perp|_M / |Q_par|_M of the static torque deflection K^-1 T.
    tra_mode_index : numpy.ndarray of int, shape (S,)
        The mode best aligned with the TRA.
    tra_mode_alignment : numpy.ndarray, shape (S,)
    decoupled : numpy.ndarray of bool, shape (S,)
    tra_etra_angle_deg : numpy.ndarray, shape (S,)
        Angle between the TRA and the elastic TRA (rotation part of K^-1 T), deg.

    """

    valid: np.ndarray
    frequency_hz: np.ndarray
    ked_purity_percent: np.ndarray
    dominant_dof: np.ndarray
    stiffness_residual: np.ndarray
    damping_residual: np.ndarray
    static_coupling_ratio: np.ndarray
    tra_mode_index: np.ndarray
    tra_mode_alignment: np.ndarray
    decoupled: np.ndarray
    tra_etra_angle_deg: np.ndarray

    @classmethod
    def failed(cls, count: int) -> 'DesignResults':
        """Return results of ``count`` failed designs."""
        def nan(*shape: int) -> np.ndarray:
            return np.full((count,) + shape, np.nan)

        def missing(*shape: int) -> np.ndarray:
            return np.full((count,) + shape, -1, dtype=np.int64)

        return cls(np.zeros(count, dtype=bool), nan(6), nan(6), missing(6), nan(), nan(),
                   nan(), missing(), nan(), np.zeros(count, dtype=bool), nan())

    @property
    def size(self) -> int:
        """Return the number of designs."""
        return int(self.valid.shape[0])

    def put(self, index: np.ndarray, other: 'DesignResults') -> None:
        """Write ``other`` (len(index) designs) into rows ``index`` of these results."""
        for item in fields(self):
            getattr(self, item.name)[index] = getattr(other, item.name)

    @staticmethod
    def concatenate(parts: Sequence['DesignResults']) -> 'DesignResults':
        """Join per-chunk results in order."""
        return DesignResults(**{item.name: np.concatenate([getattr(p, item.name) for p in parts])
                                for item in fields(DesignResults)})
