"""
Tests of the tolerance studies: the box, the samples, failed designs, statistics and dask.

Perturbed designs are checked against systems rebuilt independently with
``reference_model.with_mount`` and solved with scipy; the dask run against the in-process one.
"""

from dataclasses import replace
import json
from pathlib import Path

from mount_analysis.cli import main as cli
from mount_analysis.studies import tolerance as studies
from mount_analysis.params import load_configuration
from mount_analysis.studies.statistics import robustness_document, statistics
from mount_analysis.studies.tolerance import analyse_designs, make_plan
from mount_analysis.studies.tolerance import run_study, Tolerances
import numpy as np
import pytest
from reference_model import with_mount
import scipy.linalg

CONFIG_DIR = Path(__file__).resolve().parents[1] / 'config'
FOCALIZED = CONFIG_DIR / 'focalized.yaml'
HYDRAULIC = CONFIG_DIR / 'focalized_hydraulic.yaml'
PNG_MAGIC = b'\x89PNG\r\n\x1a\n'


@pytest.fixture(scope='module')
def focalized():
    """Return the proportionally damped focalized engine of the paper (4 mounts)."""
    return load_configuration(FOCALIZED)


@pytest.fixture(scope='module')
def hydraulic():
    """Return the non-proportionally damped focalized engine (4 mounts)."""
    return load_configuration(HYDRAULIC)


def frequencies(system) -> np.ndarray:
    """Return the undamped natural frequencies in Hz, from scipy's generalised eigh."""
    matrices = system.matrices()
    return np.sqrt(scipy.linalg.eigh(matrices.K, matrices.M, eigvals_only=True)) / (2 * np.pi)


def test_factors_per_rate_and_per_mount(focalized):
    """Three stiffness factors per mount by default, one with per_mount; zero ones omitted."""
    names = focalized.system.mount_names
    per_rate = studies.tolerance_factors(names, Tolerances(0.1))
    assert [f.name for f in per_rate[:3]] == ['m1.k_a', 'm1.k_b', 'm1.k_c']
    assert len(per_rate) == 12
    per_mount = studies.tolerance_factors(names, Tolerances(0.1, per_mount=True,
                                                            position_m=0.002))
    assert [f.name for f in per_mount[:4]] == ['m1.stiffness', 'm2.stiffness', 'm3.stiffness',
                                               'm4.stiffness']
    assert len(per_mount) == 4 + 12
    with pytest.raises(ValueError, match='damping.model mount'):
        studies.tolerance_factors(names, Tolerances(0.1, damping=0.1), 'rayleigh')
    with pytest.raises(ValueError, match='empty'):
        studies.tolerance_factors(names, Tolerances(0.0))
    with pytest.raises(ValueError):
        Tolerances(1.5)


def test_corners_are_the_full_factorial(focalized):
    """The 2^k corners are every +-1 combination, each once; more than 2^20 is refused."""
    plan = make_plan(focalized, Tolerances(0.1), 'corners')
    assert plan.samples == 4096
    unit = plan.unit_samples(0, plan.samples)
    assert set(np.unique(unit)) == {-1.0, 1.0}
    assert len({tuple(row) for row in unit}) == 4096
    np.testing.assert_array_equal(plan.unit_samples(1000, 1010), unit[1000:1010])
    with pytest.raises(ValueError, match='2\\^24 corners'):
        make_plan(focalized, Tolerances(0.1, damping=0.1), 'corners')


def test_corner_designs_match_independently_built_systems(focalized):
    """A corner's frequencies equal those of the system rebuilt with the corner's rates."""
    plan = make_plan(focalized, Tolerances(0.1), 'corners')
    results = analyse_designs(plan.designs(0, plan.samples), plan.tra_tolerance)
    unit = plan.unit_samples(0, plan.samples)
    for row in (0, 1, 2, 1234, 4095):
        system = focalized.system
        for i, mount in enumerate(system.mounts):
            scale = 1.0 + 0.1 * unit[row, 3 * i:3 * i + 3]
            system = with_mount(system, i, stiffness=np.asarray(mount.stiffness) * scale)
        np.testing.assert_allclose(results.frequency_hz[row], frequencies(system), rtol=1e-10)
    # Corner 0 softens every rate by 10 %: every frequency drops by sqrt(0.9) exactly.
    nominal = frequencies(focalized.system)
    np.testing.assert_allclose(results.frequency_hz[0], nominal * np.sqrt(0.9), rtol=1e-10)


def test_position_moves_a_coincident_damper_only(random_system):
    """A position factor moves the damper with the spring unless the damper sits apart."""
    coincident = random_system(3)
    separate = random_system(3, separate_dampers=True)
    factors = studies.tolerance_factors(['m1', 'm2', 'm3'], Tolerances(0.0, position_m=0.01))
    unit = np.zeros((1, len(factors)))
    unit[0, 0] = 1.0  # m1.position.x + 10 mm
    for system, follows in ((coincident, True), (separate, False)):
        base = system.design()
        moved = studies.perturb(base, factors, unit)
        np.testing.assert_allclose(moved.position[0, 0] - base.position[0, 0], [0.01, 0, 0])
        np.testing.assert_array_equal(moved.position[0, 1:], base.position[0, 1:])
        shift = moved.damper_position[0, 0] - base.damper_position[0, 0]
        np.testing.assert_allclose(shift, [0.01, 0, 0] if follows else [0, 0, 0])


def test_monte_carlo_distributions(focalized):
    """Uniform samples fill [-1, 1] (variance 1/3); normal ones have sigma 1/3."""
    uniform = make_plan(focalized, Tolerances(0.1), 'monte_carlo', 20000, seed=5)
    u = uniform.unit_samples(0, 20000)
    assert u.min() >= -1.0 and u.max() <= 1.0
    assert abs(u.mean()) < 0.01 and abs(u.var() - 1.0 / 3.0) < 0.01
    normal = make_plan(focalized, Tolerances(0.1), 'monte_carlo', 20000, seed=5,
                       distribution='normal')
    assert abs(normal.unit_samples(0, 20000).std() - 1.0 / 3.0) < 0.005
    other = make_plan(focalized, Tolerances(0.1), 'monte_carlo', 20000, seed=6)
    assert not np.array_equal(other.unit_samples(0, 10), u[:10])


def test_samples_do_not_depend_on_the_chunking(focalized):
    """Any slice of a Monte Carlo study holds the same samples as the whole."""
    plan = make_plan(focalized, Tolerances(0.1), 'monte_carlo', 5000, seed=11)
    whole = plan.unit_samples(0, 5000)
    parts = np.concatenate([plan.unit_samples(a, b) for a, b in plan.chunks(777)])
    np.testing.assert_array_equal(parts, whole)
    first = np.random.default_rng(np.random.SeedSequence(11).spawn(2)[1])
    np.testing.assert_array_equal(whole[1000:1010], first.uniform(-1, 1, (1000, 12))[:10])


def test_statistics_are_those_of_numpy():
    """min, max, mean, population std, p5 and p95 of the finite values."""
    values = np.array([3.0, 1.0, np.nan, 2.0, 10.0])
    stats = statistics(values)
    finite = np.array([3.0, 1.0, 2.0, 10.0])
    assert stats == {'min': 1.0, 'max': 10.0, 'mean': 4.0, 'std': pytest.approx(finite.std()),
                     'p5': pytest.approx(np.percentile(finite, 5)),
                     'p95': pytest.approx(np.percentile(finite, 95))}
    assert statistics(np.array([np.nan])) is None


def test_document_statistics_and_decoupled_fraction(hydraulic):
    """The document's statistics are those of the per-design results."""
    plan = make_plan(hydraulic, Tolerances(0.1, damping=0.2), 'monte_carlo', 3000, seed=2)
    results = run_study(plan, chunk_size=1000)
    document = robustness_document(plan, results)
    assert document['schema'] == 'mount_analysis/robustness/1'
    assert document['designs'] == 3000 and document['failed'] == 0
    for r, mode in enumerate(document['modes']):
        column = results.frequency_hz[:, r]
        assert mode['frequency_hz']['mean'] == pytest.approx(column.mean())
        assert mode['frequency_hz']['p95'] == pytest.approx(np.percentile(column, 95))
        assert mode['frequency_hz']['min'] <= mode['nominal_frequency_hz'] * 1.0001
        assert 0.0 < mode['ked_purity_percent']['max'] <= 100.0 + 1e-9
    tra = document['tra']
    expected = np.mean((results.stiffness_residual < 0.01) & (results.damping_residual < 0.01))
    assert tra['decoupled_fraction'] == pytest.approx(expected)
    assert tra['nominal_damping_residual'] > 0.1  # the hydraulic design is coupled by C
    json.dumps(document, allow_nan=False)


def test_uniform_scaling_keeps_the_residual(focalized):
    """Per-mount corners where all mounts scale alike keep the nominal TRA residual."""
    plan = make_plan(focalized, Tolerances(0.2, per_mount=True), 'corners')
    results = run_study(plan)
    nominal = analyse_designs(plan.base, plan.tra_tolerance)
    for corner in (0, 15):  # all softer, all stiffer
        assert results.stiffness_residual[corner] == pytest.approx(
            nominal.stiffness_residual[0], rel=1e-8)
    assert np.ptp(results.stiffness_residual) > 1e-3


def test_invalid_designs_fail_without_crashing(focalized):
    """With +-100 % per-mount scales, corners keeping fewer than 3 mounts fail (singular K)."""
    plan = make_plan(focalized, Tolerances(1.0, per_mount=True), 'corners')
    results = run_study(plan, chunk_size=5)
    kept = np.array([bin(i).count('1') for i in range(16)])
    np.testing.assert_array_equal(results.valid, kept >= 3)
    assert np.all(np.isnan(results.frequency_hz[~results.valid]))
    assert not np.any(results.decoupled[~results.valid])
    document = robustness_document(plan, results)
    assert document['failed'] == 11 and document['valid'] == 5
    # The full-stiffness corner (all mounts at 2x) still has sqrt(2) times the frequencies.
    np.testing.assert_allclose(results.frequency_hz[15],
                               np.sqrt(2.0) * frequencies(focalized.system), rtol=1e-10)


def test_negative_samples_and_solver_failures_count_as_failed(focalized):
    """Normal samples beyond -100 % stiffness fail; a design whose solver raises fails alone."""
    plan = make_plan(focalized, Tolerances(1.0), 'monte_carlo', 2000, seed=3,
                     distribution='normal')
    results = run_study(plan)
    negative = np.any(plan.unit_samples(0, 2000) < -1.0, axis=1)
    assert negative.any()
    np.testing.assert_array_equal(results.valid[negative], False)
    # A non-positive-definite mass makes the batched Cholesky raise: only that design fails.
    designs = focalized.system.design().repeat(9)
    mass = designs.mass.copy()
    mass[4] = -1.0
    results = analyse_designs(replace(designs, mass=mass), 0.01)
    np.testing.assert_array_equal(results.valid, np.arange(9) != 4)
    np.testing.assert_allclose(results.frequency_hz[0], frequencies(focalized.system),
                               rtol=1e-10)


def test_in_process_results_do_not_depend_on_the_chunk_size(hydraulic):
    """Chunk sizes 10000 and 333 give the same document."""
    tolerances = Tolerances(0.1, damping=0.1, position_m=0.003, angle_deg=2.0)
    plan = make_plan(hydraulic, tolerances, 'monte_carlo', 2500, seed=8)
    one = robustness_document(plan, run_study(plan, chunk_size=10000))
    many = robustness_document(plan, run_study(plan, chunk_size=333))
    assert one == many


def test_dask_local_cluster_gives_the_in_process_statistics(hydraulic):
    """A chunked run on an in-process dask cluster gives the in-process statistics."""
    distributed = pytest.importorskip('distributed')
    from mount_analysis.studies.cluster import run_study_dask

    plan = make_plan(hydraulic, Tolerances(0.1, damping=0.2), 'monte_carlo', 4000, seed=21)
    expected = robustness_document(plan, run_study(plan, chunk_size=4000))
    with distributed.Client(processes=False, n_workers=2, threads_per_worker=1,
                            dashboard_address=None) as client:
        results = run_study_dask(plan, client, chunk_size=350)
    assert robustness_document(plan, results) == expected
    corners = make_plan(hydraulic, Tolerances(0.1, per_mount=True), 'corners')
    with distributed.Client(processes=False, dashboard_address=None) as client:
        dask_corners = run_study_dask(corners, client, chunk_size=3)
    assert robustness_document(corners, dask_corners) == robustness_document(
        corners, run_study(corners))


def test_cli_robustness_json_text_and_plot(capsys, tmp_path):
    """The command prints the robustness/1 document, a text summary and writes the plot."""
    status = cli.main(['robustness', str(FOCALIZED), '--tolerance', '0.1', '--corners',
                       '--per-mount', '--json', '--quiet'])
    out = capsys.readouterr().out
    assert status == 0
    document = json.loads(out)
    assert document['schema'] == 'mount_analysis/robustness/1'
    assert document['designs'] == 16 and document['method'] == 'corners'
    plot = tmp_path / 'hist.png'
    status = cli.main(['robustness', str(HYDRAULIC), '--tolerance', '0.1', '--samples', '500',
                       '--seed', '1', '--damping-tolerance', '0.2', '--plot', str(plot)])
    out = capsys.readouterr().out
    assert status == 0
    assert 'Natural frequencies' in out and 'decoupled:' in out and 'seed 1' in out
    assert plot.read_bytes()[:8] == PNG_MAGIC


def test_cli_robustness_bad_input(capsys):
    """Too many corners and a tolerance out of range exit with status 2 and one line."""
    status = cli.main(['robustness', str(FOCALIZED), '--tolerance', '0.1', '--corners',
                       '--damping-tolerance', '0.1'])
    err = capsys.readouterr().err
    assert status == 2 and '2^24 corners' in err and len(err.strip().splitlines()) == 1
    status = cli.main(['robustness', str(FOCALIZED), '--tolerance', '1.5', '--samples', '10'])
    assert status == 2
    status = cli.main(['robustness', str(FOCALIZED), '--tolerance', '0.1'])
    assert status == 2
