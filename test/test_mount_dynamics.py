"""Frequency-dependent mounts (Maxwell branches, inertia track) against independent results."""

import json
from pathlib import Path

from dynamic_utils import augmented_system
from mount_analysis.analysis import analyse
from mount_analysis.documents import frf_document, impulse_document, matrices_document
from mount_analysis.documents import modes_document, tra_document
from mount_analysis.mount_dynamics import axial_dynamic_stiffness, state_space_model
from mount_analysis.params import configuration_from_parameters, load_parameters_file
from mount_analysis.params import ParameterError, parameters_from_configuration
from mount_analysis.simulation import Simulation
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

CONFIG = Path(__file__).resolve().parents[1] / 'config'
SHIPPED = sorted(path for path in CONFIG.glob('*.yaml') if 'dynamic' not in path.stem)
DYNAMIC = CONFIG / 'focalized_hydraulic_dynamic.yaml'


def all_documents(params):
    """Return every JSON document of a parameter set, as text."""
    config = configuration_from_parameters(params)
    analysis = analyse(config)
    documents = [matrices_document(config), modes_document(analysis), tra_document(analysis),
                 frf_document(config, np.geomspace(1.0, 100.0, 300)),
                 impulse_document(config, 0.2, 1e-3), parameters_from_configuration(config)]
    return [json.dumps(document) for document in documents]


@pytest.mark.parametrize('path', SHIPPED, ids=lambda path: path.stem)
def test_empty_branch_lists_change_no_document(path):
    """Empty maxwell/track lists and evaluation_hz 0 give byte-identical documents."""
    params = load_parameters_file(path)
    explicit = dict(params, **{'analysis.evaluation_hz': 0.0})
    for name in params['mount_names']:
        for field in ('maxwell_stiffness', 'maxwell_damping', 'track'):
            explicit[f'mounts.{name}.{field}'] = []
    assert all_documents(explicit) == all_documents(params)


def one_mount(**mount):
    """Return the parameters of a body on one mount at (0, 0.2, 0) acting along z only."""
    params = {
        'body.mass': 40.0, 'body.inertia': [1.5, 2.0, 2.5, 0.0, 0.0, 0.0],
        'mount_names': ['m'], 'analysis.allow_rigid_body_modes': True,
        'mounts.m.position': [0.0, 0.2, 0.0], 'mounts.m.stiffness': [2.0e5, 0.0, 0.0],
        'mounts.m.damping': [40.0, 0.0, 0.0],
    }
    params.update({f'mounts.m.{key}': value for key, value in mount.items()})
    return params


def test_single_maxwell_branch_is_the_standard_linear_solid():
    """Heave and roll of a body on one standard-linear-solid mount, solved by hand (2 dof)."""
    k0, c0, k1, c1 = 2.0e5, 40.0, 3.0e5, 900.0
    config = configuration_from_parameters(one_mount(maxwell_stiffness=[k1],
                                                     maxwell_damping=[c1]))
    frequency = np.geomspace(0.5, 200.0, 97)
    document = frf_document(config, frequency)
    response = np.array(document['real']) + 1j * np.array(document['imag'])
    w = 2.0 * np.pi * frequency
    # Zener solid: k0 + i w c0 in parallel with k1 in series with c1.
    zener = (k0 * (k1 + 1j * w * c1) + 1j * w * c1 * k1) / (k1 + 1j * w * c1) + 1j * w * c0
    mass, inertia, lever = 40.0, 1.5, 0.2
    # Compression z + lever * theta_x; the torque about x drives theta_x.
    determinant = w ** 4 * mass * inertia - w ** 2 * zener * (inertia + mass * lever ** 2)
    roll = (zener - w ** 2 * mass) / determinant
    heave = -zener * lever / determinant
    np.testing.assert_allclose(response[:, 3], roll, rtol=1e-10)
    np.testing.assert_allclose(response[:, 2], heave, rtol=1e-10)
    assert np.all(response[:, [0, 1, 4, 5]] == 0.0)
    force = np.array(document['mount_force_magnitude']['m'])
    np.testing.assert_allclose(force[:, 2], np.abs(zener * (heave + lever * roll)), rtol=1e-9)


def random_branches(rng):
    """Return random nonnegative (k_a, c_a, maxwell k, maxwell c, track) with zeros mixed in."""
    count = int(rng.integers(0, 4))
    values = rng.uniform(0.0, 1.0, size=(2 * count + 5))
    values[rng.uniform(size=values.size) < 0.15] = 0.0
    return (1e5 * values[0], 1e3 * values[1], 1e6 * values[2:2 + count],
            1e4 * values[2 + count:2 + 2 * count], [1e6, 1e4, 300.0] * values[-3:])


def test_passive_in_the_frequency_domain():
    """Im K*(w) >= 0 for every w >= 0, for random nonnegative parameters (zeros included)."""
    rng = np.random.default_rng(7)
    omega = np.concatenate([[0.0], np.geomspace(1e-3, 1e5, 2000)])
    for _ in range(300):
        stiffness = axial_dynamic_stiffness(*random_branches(rng), omega)
        assert np.all(np.isfinite(stiffness))
        assert np.all(stiffness.imag >= -1e-12 * np.abs(stiffness))


def branch_force(maxwell, track, times, displacement):
    """Integrate the branch equations from rest at t = 0 under x(t); return F at ``times``."""
    def rhs(t, z):
        x = displacement(t)
        rates = [k / c * (x - y) for (k, c), y in zip(maxwell, z)]
        k, c, m = track
        x_f, v_f = z[len(maxwell):]
        return rates + [v_f, (k * (x - x_f) - c * v_f) / m]

    solution = solve_ivp(rhs, (0.0, times[-1]), np.zeros(len(maxwell) + 2), t_eval=times,
                         method='DOP853', rtol=1e-12, atol=1e-16)
    x = displacement(times)
    force = sum(k * (x - y) for (k, _), y in zip(maxwell, solution.y))
    return force + track[0] * (x - solution.y[len(maxwell)])


def test_energy_input_over_a_cycle_is_positive():
    """Time domain: the work into the branches over a steady cycle is pi X^2 Im K*(w) >= 0."""
    maxwell = [(4.0e5, 2.0e3), (1.0e5, 400.0)]
    track = (4.0e5, 4.0e3, 100.0)
    amplitude, frequency = 1e-3, 8.0
    w = 2.0 * np.pi * frequency
    period = 1.0 / frequency
    times = np.linspace(30 * period, 31 * period, 4001)
    force = branch_force(maxwell, track, times, lambda t: amplitude * np.sin(w * t))
    power = force * amplitude * w * np.cos(w * times)
    work = np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(times))
    stiffness = axial_dynamic_stiffness(0.0, 0.0, [k for k, _ in maxwell],
                                        [c for _, c in maxwell], track, [w])[0]
    assert work > 0.0
    assert work == pytest.approx(np.pi * amplitude ** 2 * stiffness.imag, rel=1e-6)


def test_parameters_are_checked():
    """Negative, mismatched or malformed branches are refused naming the parameter."""
    with pytest.raises(ParameterError, match='maxwell_damping: must have as many'):
        configuration_from_parameters(one_mount(maxwell_stiffness=[1.0], maxwell_damping=[]))
    with pytest.raises(ParameterError, match='track: must have 3 elements or none'):
        configuration_from_parameters(one_mount(track=[1.0, 2.0]))
    with pytest.raises(ParameterError, match=r'mounts.m.track: element 1 must not be negative'):
        configuration_from_parameters(one_mount(track=[1.0, -2.0, 3.0]))
    with pytest.raises(ParameterError, match='evaluation_hz'):
        configuration_from_parameters(dict(one_mount(), **{'analysis.evaluation_hz': -1.0}))


@pytest.fixture(scope='module')
def dynamic():
    """Return the hydraulic focalized example (tracks on mounts 1 and 2)."""
    return configuration_from_parameters(load_parameters_file(DYNAMIC))


def exosystem_response(config, frequencies_hz, amplitudes, phases, duration, dt):
    """Step the augmented system driven by sum a cos(w t + phi) T exactly (expm)."""
    design = config.system.design()
    model = state_space_model(design)
    torque = design.matrices().T[0]
    size, count = model.size, len(frequencies_hz)
    big = np.zeros((size + 2 * count, size + 2 * count))
    big[:size, :size] = model.system
    start = np.zeros(size + 2 * count)
    for j, (f, a, phi) in enumerate(zip(frequencies_hz, amplitudes, phases)):
        w, row = 2.0 * np.pi * f, size + 2 * j
        big[row:row + 2, row:row + 2] = [[0.0, -w], [w, 0.0]]  # (cos, sin)(w t + phi)
        big[:size, row] = a * (model.inputs @ torque)
        start[row:row + 2] = np.cos(phi), np.sin(phi)
    step = expm(big * dt)
    states = [start]
    for _ in range(int(round(duration / dt))):
        states.append(step @ states[-1])
    return np.array(states)[:, :6]


def test_time_response_equals_inverse_fft_of_exact_frf(dynamic):
    """Steady periodic torque: time stepping of the augmented state = irfft(H(w) F(w))."""
    base, samples, harmonics = 2.0, 256, np.arange(1, 9)
    rng = np.random.default_rng(3)
    amplitudes, phases = rng.uniform(1.0, 20.0, 8), rng.uniform(0, 2 * np.pi, 8)
    dt = 1.0 / (base * samples)
    periods = 30
    q = exosystem_response(dynamic, base * harmonics, amplitudes, phases, periods / base, dt)
    last = q[-samples - 1:-1]  # one period, from t = (periods - 1) / base
    frf = frf_document(dynamic, base * harmonics)
    response = np.array(frf['real']) + 1j * np.array(frf['imag'])
    spectrum = np.zeros((samples // 2 + 1, 6), dtype=complex)
    spectrum[harmonics] = response * (amplitudes * np.exp(1j * phases))[:, None] * samples / 2
    expected = np.fft.irfft(spectrum, n=samples, axis=0)
    scale = np.abs(expected).max()
    assert np.abs(last - expected).max() <= 1e-6 * scale


def test_simulation_steps_the_augmented_state(dynamic):
    """The event-driven simulation = an expm of the augmented system built here by hand."""
    system, inputs, wrench = augmented_system(dynamic)
    size = system.shape[0]
    rng = np.random.default_rng(5)
    stamps = np.cumsum(rng.choice([1_000_000, 2_000_000, 1_500_000], size=400)) + 10 ** 18
    forces = rng.normal(scale=[30, 30, 30, 20, 20, 20], size=(400, 6))
    simulation = Simulation(dynamic.system.design(), 'powertrain')
    results = [simulation.accept(int(s), '', f) for s, f in zip(stamps, forces)]
    state, expected = np.zeros(size), [np.zeros(size)]
    for k in range(1, 400):
        block = np.zeros((size + 6, size + 6))
        block[:size, :size], block[:size, size:] = system, inputs
        step = expm(block * (stamps[k] - stamps[k - 1]) * 1e-9)
        state = step[:size, :size] @ state + step[:size, size:] @ forces[k - 1]
        expected.append(state)
    expected = np.array(expected)
    position = np.array([r.position for r in results])
    scale = np.abs(expected[:, :6]).max(axis=0)
    assert np.all(np.abs(position - expected[:, :6]) <= 1e-9 * scale)
    total = np.array([r.mount_wrenches.sum(axis=0) for r in results])
    reaction = expected @ wrench.T
    assert np.all(np.abs(total - reaction) <= 1e-9 * np.abs(reaction).max(axis=0))
    assert simulation.state.shape == (size,)


def test_modes_split_body_and_internal(dynamic):
    """Six rigid-body modes and the two track modes (one per hydraulic mount pair)."""
    document = modes_document(analyse(dynamic))
    assert len(document['damped']) == 6
    internal = document['internal_modes']
    assert len(internal) == 2
    assert all('track' in mode['label'] for mode in internal)
    # The tracks' own resonance sqrt(k_t / m_t) is 10.07 Hz; loaded by the body it moves.
    assert all(4.0 < mode['natural_frequency_hz'] < 12.0 for mode in internal)
    assert document['augmented_stable'] is True
    assert document['evaluation_hz'] == 25.0


def test_residual_over_band_shows_where_roll_is_decoupled(dynamic):
    """Decoupled around the 25 Hz idle frequency, coupled at the track resonance and above."""
    from mount_analysis.dynamic_analysis import residuals_over_band

    band = residuals_over_band(dynamic.system.design(), np.array([10.0, 25.0, 50.0]), 0.01)
    assert band.decoupled.tolist() == [False, True, False]
    tra = tra_document(analyse(dynamic))
    assert tra['decoupled'] and tra['evaluation_hz'] == 25.0


def test_decouple_retunes_the_track(tmp_path):
    """Idle at 22 Hz: decouple moves m_t (and the rubber) of both hydraulic mounts to decouple."""
    from mount_analysis.design.decouple import solve
    from mount_analysis.design.variables import DesignError, DesignProblem

    params = dict(load_parameters_file(DYNAMIC), **{'analysis.evaluation_hz': 22.0})
    config = configuration_from_parameters(params)
    assert not tra_document(analyse(config))['decoupled']
    specs = ['mounts.m1.track[2]=-30%:+30%', 'mounts.m1.damping[0]=50:400',
             'mounts.m1.stiffness[0]=-30%:+30%', 'mounts.m2.track[2]=mounts.m1.track[2]',
             'mounts.m2.damping[0]=mounts.m1.damping[0]',
             'mounts.m2.stiffness[0]=mounts.m1.stiffness[0]']
    outcome = solve(config, specs)
    assert outcome.success
    changed = dict(params, **outcome.problem.parameter_changes(outcome.values))
    assert changed['mounts.m1.track'][2] != 100.0
    assert changed['mounts.m2.track'] == changed['mounts.m1.track']
    assert tra_document(analyse(configuration_from_parameters(changed)))['decoupled']
    with pytest.raises(DesignError, match='has no track'):
        DesignProblem(config, ['mounts.m3.track[0]'])
    with pytest.raises(DesignError, match='out of range'):
        DesignProblem(config, ['mounts.m1.track[3]'])


def test_robustness_moves_the_track_resonance(dynamic):
    """The track-frequency factor scales sqrt(k_t / m_t) by exactly 1 + tol u."""
    from mount_analysis.studies.tolerance import make_plan, perturb, Tolerances

    plan = make_plan(dynamic, Tolerances(stiffness=0.0, track_frequency=0.1), 'corners')
    assert [factor.name for factor in plan.factors] == ['m1.track_frequency',
                                                        'm2.track_frequency']
    designs = perturb(plan.base, plan.factors, np.array([[1.0, -1.0], [0.5, 0.0]]))
    resonance = np.sqrt(designs.track[:, :2, 0] / designs.track[:, :2, 2])
    nominal = np.sqrt(4.0e5 / 100.0)
    np.testing.assert_allclose(resonance / nominal, [[1.1, 0.9], [1.05, 1.0]], rtol=1e-12)


def test_cli_frf_json_is_the_exact_frf(capsys):
    """The frf --json of the example = C (i w I - A)^-1 B T of the hand-built state space."""
    from mount_analysis.cli import main as cli

    assert cli.main(['frf', str(DYNAMIC), '--json', '--f-min', '2', '--f-max', '60',
                     '--points', '300']) == 0
    document = json.loads(capsys.readouterr().out)
    config = configuration_from_parameters(load_parameters_file(DYNAMIC))
    system, inputs, _ = augmented_system(config)
    torque = config.system.matrices().T
    expected = np.array([np.linalg.solve(1j * w * np.eye(system.shape[0]) - system,
                                         inputs @ torque)[:6]
                         for w in 2 * np.pi * np.array(document['frequency_hz'])])
    response = np.array(document['real']) + 1j * np.array(document['imag'])
    assert np.abs(response - expected).max() <= 1e-9 * np.abs(expected).max()


def test_impulse_response_runs_on_the_augmented_state(dynamic):
    """The impulse document of the example = expm(A t) x(0+) of the hand-built system."""
    system, _, _ = augmented_system(dynamic)
    matrices = dynamic.system.matrices()
    document = impulse_document(dynamic, 0.3, 2e-3)
    start = np.zeros(system.shape[0])
    start[6:12] = np.linalg.solve(matrices.M, matrices.T)
    expected = np.array([(expm(system * t) @ start)[:6] for t in document['t']])
    q = np.array(document['q'])
    assert q.shape == (151, 6)
    assert np.abs(q - expected).max() <= 1e-9 * np.abs(expected).max()
    static = impulse_document(configuration_from_parameters(dict(
        load_parameters_file(DYNAMIC), **{'mounts.m1.track': [], 'mounts.m2.track': []})),
        0.3, 2e-3)
    assert np.abs(np.array(static['q']) - q).max() > 1e-3 * np.abs(q).max()
