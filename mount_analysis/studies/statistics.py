"""
The statistics of a tolerance study: the ``mount_analysis/robustness/1`` document.

Per mode the spread of the natural frequency and of the KED purity and how often the nominal
dominant dof stays dominant; for the TRA the spread of the residuals, the coupling ratio and
the alignment, and the fraction of designs that stay decoupled (failed designs count as
coupled).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mount_analysis import __version__
from mount_analysis.model import DOF_NAMES
from mount_analysis.studies.results import DesignResults
from mount_analysis.studies.tolerance import analyse_designs, StudyPlan

SCHEMA = 'mount_analysis/robustness/1'


def statistics(values: np.ndarray) -> dict[str, float] | None:
    """Return min, max, mean, std (population), p5 and p95 of finite values (None if none)."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return None
    p5, p95 = np.percentile(values, [5.0, 95.0])
    return {'min': float(values.min()), 'max': float(values.max()),
            'mean': float(values.mean()), 'std': float(values.std()),
            'p5': float(p5), 'p95': float(p95)}


def robustness_document(plan: StudyPlan, results: DesignResults,
                        run: dict[str, Any] | None = None) -> dict[str, Any]:
    """
    Return ``mount_analysis/robustness/1``: the statistics of a study.

    Parameters
    ----------
    plan : StudyPlan
        The study.
    results : DesignResults
        Of every design of the plan, in sample order.
    run : dict, optional
        How it was run (engine, chunk size): stored under 'run', outside the statistics.

    Returns
    -------
    dict

    """
    nominal = analyse_designs(plan.base, plan.tra_tolerance, plan.evaluation_hz)
    valid = results.valid
    modes = []
    for r in range(6):
        nominal_dof = int(nominal.dominant_dof[0, r])
        kept = results.dominant_dof[valid, r] == nominal_dof
        modes.append({
            'mode': r + 1,
            'nominal_frequency_hz': float(nominal.frequency_hz[0, r]),
            'nominal_dominant_dof': DOF_NAMES[nominal_dof] if nominal_dof >= 0 else None,
            'frequency_hz': statistics(results.frequency_hz[valid, r]),
            'ked_purity_percent': statistics(results.ked_purity_percent[valid, r]),
            'nominal_ked_purity_percent': float(nominal.ked_purity_percent[0, r]),
            'dominant_dof_kept_fraction': float(kept.mean()) if kept.size else None,
        })
    count = results.size
    decoupled = int(np.count_nonzero(results.decoupled))
    return {
        'schema': SCHEMA,
        'version': __version__,
        'method': plan.method,
        'distribution': plan.distribution if plan.method == 'monte_carlo' else None,
        'seed': plan.seed if plan.method == 'monte_carlo' else None,
        'factors': [{'name': f.name, 'tolerance': f.tolerance,
                     'kind': 'relative' if f.relative else 'absolute'}
                    for f in plan.factors],
        'damping_model': plan.base.damping_model,
        'tra_tolerance': plan.tra_tolerance,
        'designs': count,
        'valid': int(np.count_nonzero(valid)),
        'failed': int(count - np.count_nonzero(valid)),
        'dof_names': list(DOF_NAMES),
        'modes': modes,
        'tra': {
            'nominal_stiffness_residual': float(nominal.stiffness_residual[0]),
            'nominal_damping_residual': float(nominal.damping_residual[0]),
            'nominal_decoupled': bool(nominal.decoupled[0]),
            'stiffness_residual': statistics(results.stiffness_residual[valid]),
            'damping_residual': statistics(results.damping_residual[valid]),
            'static_coupling_ratio': statistics(results.static_coupling_ratio[valid]),
            'tra_mode_alignment': statistics(results.tra_mode_alignment[valid]),
            'tra_etra_angle_deg': statistics(results.tra_etra_angle_deg[valid]),
            'decoupled_count': decoupled,
            'decoupled_fraction': decoupled / count,
        },
        'run': dict(run or {}),
    }
