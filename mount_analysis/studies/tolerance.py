"""
Tolerance studies on the batched analyses: corners and Monte Carlo.

A study perturbs one nominal design within a tolerance box and runs the batched analyses
(undamped modes with KED, TRA decoupling status) on every perturbed design at once.

Tolerance box
-------------
Each tolerance gives one factor per perturbed quantity, with a unit value u in [-1, 1]:

- stiffness (relative): k <- k (1 + tol u). By default every rate of every mount (k_a, k_b,
  k_c) is its own factor (3 per mount: 2^(3n) corners, 4096 for 4 mounts); with
  ``per_mount`` one factor scales the three rates of a mount together (2^n corners).
- damping (relative, 'mount' damping model only): the same for c_a, c_b, c_c.
- position (absolute, m): r <- r + tol u, one factor per axis of each mount.
- angle (absolute, deg): each Euler angle of each mount, one factor each.

A mount whose damper sits at its spring (no separate ``damper_position`` or
``damper_orientation_deg``) carries its damper along when the spring moves or turns.

Samples
-------
- corners: all 2^k combinations of u = +-1 (corner i has u_j = +1 where bit j of i is set).
- Monte Carlo: u uniform in [-1, 1] (default), or normal with sigma = 1/3 (the tolerance is
  3 sigma; samples beyond the box are kept). Random samples are drawn in fixed blocks of
  :data:`SAMPLE_BLOCK` designs; block b uses the generator seeded with the b-th child of
  ``numpy.random.SeedSequence(seed)`` (``SeedSequence(seed).spawn(b + 1)[b]``), so a sample
  depends only on the seed and its index: never on the chunk size or on who evaluates it.

A design fails (is counted, not analysed) when a perturbed rate is negative, when its K is
not positive definite (a rigid-body or unstable mode: smallest w^2 <= 1e-9 of the largest) or
when a solver breaks down on it. Modes are numbered by ascending frequency in every design.

"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
import sys
from typing import Sequence

import numpy as np

from mount_analysis.damping_models import mount_damper_models
from mount_analysis.modal import undamped_modes
from mount_analysis.model import DesignArrays, SystemMatrices
from mount_analysis.mount_dynamics import evaluation_matrices
from mount_analysis.params import Configuration
from mount_analysis.studies.results import DesignResults
from mount_analysis.tra import tra_status

SAMPLE_BLOCK = 1000
DEFAULT_CHUNK_SIZE = 10000
MAX_CORNER_FACTORS = 20
DISTRIBUTIONS = ('uniform', 'normal')
RIGID_MODE_RATIO = 1e-9
STATIC = np.zeros(1)
RATE_NAMES = ('a', 'b', 'c')
AXIS_NAMES = ('x', 'y', 'z')
ANGLE_NAMES = ('theta', 'phi', 'psi')


@dataclass(frozen=True)
class Tolerances:
    """
    Half-widths of the tolerance box.

    Attributes
    ----------
    stiffness : float
        Relative stiffness tolerance, 0 to 1 (0.1: +-10 %).
    position_m : float
        Mount position tolerance per axis (m).
    angle_deg : float
        Mount orientation tolerance per Euler angle (deg).
    damping : float
        Relative damping tolerance, 0 to 1.
    per_mount : bool
        One stiffness (and damping) scale factor per mount instead of one per rate.
    track_frequency : float
        Relative tolerance, 0 to 1, of the inertia-track resonance sqrt(k_t / m_t) of every
        mount with a track (moved through m_t).

    """

    stiffness: float = 0.1
    position_m: float = 0.0
    angle_deg: float = 0.0
    damping: float = 0.0
    per_mount: bool = False
    track_frequency: float = 0.0

    def __post_init__(self) -> None:
        """Check the ranges."""
        for name in ('stiffness', 'damping', 'track_frequency'):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f'{name} tolerance must be in [0, 1], got {value:g}')
        for name in ('position_m', 'angle_deg'):
            if getattr(self, name) < 0.0:
                raise ValueError(f'{name} tolerance must not be negative')


@dataclass(frozen=True)
class Factor:
    """
    One perturbed quantity of the tolerance box.

    Attributes
    ----------
    name : str
        E.g. 'm1.k_a', 'm1.stiffness' (per-mount scale), 'm1.position.x', 'm1.angle.theta'.
    field : str
        The DesignArrays field: 'stiffness', 'damping', 'position' or 'orientation_deg'; or
        'track_frequency' (the track resonance, moved by m_t / (1 + tol u)^2).
    mount : int
    components : tuple of int
        Which of the field's three components the factor moves.
    tolerance : float
    relative : bool
        Scale by (1 + tol u) when true, else add tol u.

    """

    name: str
    field: str
    mount: int
    components: tuple[int, ...]
    tolerance: float
    relative: bool


def tolerance_factors(mount_names: Sequence[str], tolerances: Tolerances,
                      damping_model: str = 'mount',
                      track_mounts: Sequence[bool] = ()) -> tuple[Factor, ...]:
    """
    Return the factors of the tolerance box, in a fixed order (zero tolerances omitted).

    Raises
    ------
    ValueError
        For a damping tolerance when the damping model is not 'mount', or an empty box.

    """
    if tolerances.damping > 0.0 and damping_model not in mount_damper_models():
        raise ValueError(f'a damping tolerance needs damping.model '
                         f'{" or ".join(mount_damper_models())}, not {damping_model!r}')
    factors: list[Factor] = []
    for field_name, letter, tolerance in (('stiffness', 'k', tolerances.stiffness),
                                          ('damping', 'c', tolerances.damping)):
        if tolerance <= 0.0:
            continue
        for i, mount in enumerate(mount_names):
            if tolerances.per_mount:
                factors.append(Factor(f'{mount}.{field_name}', field_name, i, (0, 1, 2),
                                      tolerance, True))
            else:
                factors.extend(Factor(f'{mount}.{letter}_{rate}', field_name, i, (j,),
                                      tolerance, True) for j, rate in enumerate(RATE_NAMES))
    for field_name, label, names, tolerance in (
            ('position', 'position', AXIS_NAMES, tolerances.position_m),
            ('orientation_deg', 'angle', ANGLE_NAMES, tolerances.angle_deg)):
        if tolerance <= 0.0:
            continue
        for i, mount in enumerate(mount_names):
            factors.extend(Factor(f'{mount}.{label}.{axis}', field_name, i, (j,), tolerance,
                                  False) for j, axis in enumerate(names))
    if tolerances.track_frequency > 0.0:
        if not any(track_mounts):
            raise ValueError('a track-frequency tolerance needs a mount with a track')
        factors.extend(Factor(f'{mount}.track_frequency', 'track_frequency', i, (2,),
                              tolerances.track_frequency, True)
                       for i, (mount, has) in enumerate(zip(mount_names, track_mounts)) if has)
    if not factors:
        raise ValueError('the tolerance box is empty: give at least one non-zero tolerance')
    return tuple(factors)


@dataclass(frozen=True)
class StudyPlan:
    """
    Everything needed to generate and evaluate any slice of a study (picklable).

    Attributes
    ----------
    base : DesignArrays
        The nominal design (N = 1).
    factors : tuple of Factor
    method : {'corners', 'monte_carlo'}
    samples : int
        Number of designs (2^k for corners).
    seed : int
        Monte Carlo seed (unused by corners).
    distribution : {'uniform', 'normal'}
    tra_tolerance : float
        Largest TRA residual counted as decoupled.
    evaluation_hz : float
        Where frequency-dependent mounts are evaluated (see ``analysis.evaluation_hz``).

    """

    base: DesignArrays
    factors: tuple[Factor, ...]
    method: str
    samples: int
    seed: int
    distribution: str
    tra_tolerance: float
    evaluation_hz: float = 0.0

    def unit_samples(self, start: int, stop: int) -> np.ndarray:
        """Return the unit factor values u of designs start..stop-1, shape (stop-start, k)."""
        count = len(self.factors)
        if self.method == 'corners':
            index = np.arange(start, stop, dtype=np.int64)[:, None]
            bits = (index >> np.arange(count, dtype=np.int64)[None, :]) & 1
            return 2.0 * bits - 1.0
        first, last = start // SAMPLE_BLOCK, (stop - 1) // SAMPLE_BLOCK
        blocks = [self._block(b) for b in range(first, last + 1)]
        offset = start - first * SAMPLE_BLOCK
        return np.concatenate(blocks)[offset:offset + stop - start]

    def _block(self, block: int) -> np.ndarray:
        sequence = np.random.SeedSequence(self.seed, spawn_key=(block,))
        rng = np.random.default_rng(sequence)
        shape = (SAMPLE_BLOCK, len(self.factors))
        if self.distribution == 'normal':
            return rng.normal(0.0, 1.0 / 3.0, shape)
        return rng.uniform(-1.0, 1.0, shape)

    def designs(self, start: int, stop: int) -> DesignArrays:
        """Return designs start..stop-1 of the study as one batch."""
        return perturb(self.base, self.factors, self.unit_samples(start, stop))

    def chunks(self, chunk_size: int) -> list[tuple[int, int]]:
        """Split the study into (start, stop) ranges of at most ``chunk_size`` designs."""
        if chunk_size < 1:
            raise ValueError(f'chunk size must be positive, got {chunk_size}')
        return [(start, min(start + chunk_size, self.samples))
                for start in range(0, self.samples, chunk_size)]


def make_plan(config: Configuration, tolerances: Tolerances, method: str,
              samples: int | None = None, seed: int | None = None,
              distribution: str = 'uniform') -> StudyPlan:
    """
    Build a study of a configuration.

    Parameters
    ----------
    config : Configuration
        The nominal design and its TRA tolerance.
    tolerances : Tolerances
        The half-widths of the tolerance box.
    method : {'corners', 'monte_carlo'}
        Every corner of the box, or random samples.
    samples : int, optional
        Monte Carlo sample count (required for 'monte_carlo').
    seed : int, optional
        Monte Carlo seed; a fresh random one (reported in the result) when omitted.
    distribution : {'uniform', 'normal'}
        Monte Carlo distribution: uniform in the box, or normal with sigma = tolerance / 3.

    Returns
    -------
    StudyPlan

    """
    system = config.system
    factors = tolerance_factors(system.mount_names, tolerances, system.damping_model,
                                system.design().track_mounts)
    if method == 'corners':
        if len(factors) > MAX_CORNER_FACTORS:
            raise ValueError(f'{len(factors)} factors make 2^{len(factors)} corners (at most '
                             f'2^{MAX_CORNER_FACTORS}): use Monte Carlo samples or per-mount '
                             'scale factors')
        samples = 2 ** len(factors)
    elif method == 'monte_carlo':
        if samples is None or samples < 1:
            raise ValueError('a Monte Carlo study needs a positive sample count')
    else:
        raise ValueError(f'unknown study method {method!r}')
    if distribution not in DISTRIBUTIONS:
        raise ValueError(f'distribution must be one of {", ".join(DISTRIBUTIONS)}')
    if seed is None:
        seed = int(np.random.SeedSequence().generate_state(1)[0])
    if seed < 0:
        raise ValueError('the seed must not be negative')
    return StudyPlan(system.design(), factors, method, int(samples), int(seed), distribution,
                     float(config.settings.tolerance), float(config.settings.evaluation_hz))


def perturb(base: DesignArrays, factors: Sequence[Factor], unit: np.ndarray) -> DesignArrays:
    """
    Return ``len(unit)`` copies of ``base`` (N = 1) moved by the unit factor values.

    Parameters
    ----------
    base : DesignArrays
        The nominal design (N = 1).
    factors : sequence of Factor
        The k factors of the tolerance box.
    unit : numpy.ndarray, shape (S, k)
        Unit factor values u of each design.

    Returns
    -------
    DesignArrays
        S designs.

    """
    designs = base.repeat(unit.shape[0])  # fresh arrays: moved in place below
    arrays = {name: getattr(designs, name) for name in
              ('stiffness', 'damping', 'position', 'orientation_deg', 'damper_position',
               'damper_orientation_deg', 'track')}
    follower = {'position': 'damper_position', 'orientation_deg': 'damper_orientation_deg'}
    for j, factor in enumerate(factors):
        value = factor.tolerance * unit[:, j, None]
        columns = list(factor.components)
        if factor.field == 'track_frequency':  # sqrt(k_t / m_t) times (1 + value)
            arrays['track'][:, factor.mount, columns] /= (1.0 + value) ** 2
            continue
        if factor.relative:
            arrays[factor.field][:, factor.mount, columns] *= 1.0 + value
            continue
        arrays[factor.field][:, factor.mount, columns] += value
        damper = follower[factor.field]
        if np.array_equal(getattr(base, damper)[0, factor.mount],
                          getattr(base, factor.field)[0, factor.mount]):
            arrays[damper][:, factor.mount, columns] += value
    return replace(designs, **arrays)


def _analyse_matrices(matrices: SystemMatrices, damping_model: str,
                      tolerance: float) -> DesignResults:
    """Analyse a batch; rows whose K is not positive definite or give non-finite values fail."""
    modes = undamped_modes(matrices.M, matrices.K)
    eigenvalues = modes.eigenvalues
    scale = np.max(np.abs(eigenvalues), axis=-1)
    good = np.all(np.isfinite(eigenvalues), axis=-1) & (
        eigenvalues[:, 0] > RIGID_MODE_RATIO * scale)
    if not good.any():
        return DesignResults.failed(good.size)
    chosen = _select(matrices, good)
    modes = replace(modes, **{item.name: _rows_of(getattr(modes, item.name), good)
                              for item in fields(modes)})
    status = tra_status(chosen, damping_model, tolerance, STATIC, modes=modes)
    part = DesignResults(
        valid=np.ones(chosen.M.shape[0], dtype=bool),
        frequency_hz=modes.frequency_hz,
        ked_purity_percent=modes.ked_percent.max(axis=-2),
        dominant_dof=np.argmax(modes.ked_percent, axis=-2),
        stiffness_residual=status.stiffness_residual,
        damping_residual=status.damping_residual,
        static_coupling_ratio=status.coupling_ratio,
        tra_mode_index=status.mode_index,
        tra_mode_alignment=status.mode_alignment,
        decoupled=status.decoupled,
        tra_etra_angle_deg=status.elastic.angle_deg,
    )
    finite = np.all(np.isfinite(part.frequency_hz), axis=-1) & np.isfinite(
        part.stiffness_residual) & np.isfinite(part.damping_residual)
    return _spread(part, good, finite)


def _rows_of(array: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Return the rows of ``array`` where ``mask`` holds (the array itself when all do)."""
    return array if mask.all() else array[mask]


def _select(matrices: SystemMatrices, mask: np.ndarray) -> SystemMatrices:
    """Return the designs of a batch where ``mask`` holds."""
    if mask.all():
        return matrices
    return SystemMatrices(matrices.M[mask], matrices.K[mask], matrices.C[mask],
                          matrices.T[mask])


def _spread(part: DesignResults, chosen: np.ndarray, keep: np.ndarray) -> DesignResults:
    """Return results of all rows of ``chosen``: rows kept from ``part``, the others failed."""
    if chosen.all() and keep.all():
        return part
    results = DesignResults.failed(chosen.size)
    index = np.flatnonzero(chosen)[keep]
    results.put(index, DesignResults(**{item.name: getattr(part, item.name)[keep]
                                        for item in fields(DesignResults)}))
    return results


def _analyse_robustly(matrices: SystemMatrices, damping_model: str,
                      tolerance: float) -> DesignResults:
    """Analyse a batch; when a solver raises, split it in halves to isolate the failures."""
    try:
        return _analyse_matrices(matrices, damping_model, tolerance)
    except np.linalg.LinAlgError:
        count = matrices.M.shape[0]
        if count == 1:
            return DesignResults.failed(1)
    half = count // 2
    parts = [_analyse_robustly(SystemMatrices(matrices.M[s], matrices.K[s], matrices.C[s],
                                              matrices.T[s]), damping_model, tolerance)
             for s in (slice(0, half), slice(half, count))]
    return DesignResults.concatenate(parts)


def analyse_designs(designs: DesignArrays, tolerance: float,
                    evaluation_hz: float = 0.0) -> DesignResults:
    """
    Run the study's analyses on a batch of designs.

    Parameters
    ----------
    designs : DesignArrays
        The batch.
    tolerance : float
        Largest TRA residual counted as decoupled.
    evaluation_hz : float
        Where frequency-dependent mounts are evaluated (K = Re K*, C = Im K* / w).

    Returns
    -------
    DesignResults

    """
    physical = np.all(designs.stiffness >= 0.0, axis=(1, 2)) & np.all(
        designs.damping >= 0.0, axis=(1, 2))
    if not physical.any():
        return DesignResults.failed(designs.size)
    chosen = _select(evaluation_matrices(designs, evaluation_hz), physical)
    part = _analyse_robustly(chosen, designs.damping_model, tolerance)
    return _spread(part, physical, np.ones(chosen.M.shape[0], dtype=bool))


def evaluate_chunk(plan: StudyPlan, start: int, stop: int) -> DesignResults:
    """Generate and analyse designs start..stop-1 of a study (the unit of distributed work)."""
    return analyse_designs(plan.designs(start, stop), plan.tra_tolerance, plan.evaluation_hz)


def progress_bar(total: int, enabled: bool):
    """Return a tqdm progress bar on stderr (inert when not enabled or stderr is no tty)."""
    from tqdm import tqdm

    return tqdm(total=total, unit='design', unit_scale=True, file=sys.stderr,
                disable=not (enabled and sys.stderr.isatty()), leave=False)


def run_study(plan: StudyPlan, chunk_size: int = DEFAULT_CHUNK_SIZE,
              progress: bool = False) -> DesignResults:
    """
    Evaluate a whole study in this process, chunk by chunk.

    Parameters
    ----------
    plan : StudyPlan
        The study.
    chunk_size : int
        Designs per batched evaluation (bounds the memory).
    progress : bool
        Show a progress bar on stderr (when it is a terminal).

    Returns
    -------
    DesignResults
        All designs, in sample order.

    """
    parts = []
    with progress_bar(plan.samples, progress) as bar:
        for start, stop in plan.chunks(chunk_size):
            parts.append(evaluate_chunk(plan, start, stop))
            bar.update(stop - start)
    return DesignResults.concatenate(parts)
