"""Amplitude-dependent mounts: the decoupler's dead zone, Payne softening, harmonic balance."""

import json
from pathlib import Path

from mount_analysis import amplitude_response
from mount_analysis.amplitude_models import AmplitudeModels, dead_zone_describing_function
from mount_analysis.amplitude_response import harmonic_balance
from mount_analysis.analysis import analyse
from mount_analysis.cli.main import main
from mount_analysis.documents import amplitude_frf_document, frf_document, modes_document
from mount_analysis.documents import tra_document
from mount_analysis.model import Mount
from mount_analysis.mount_dynamics import axial_dynamic_stiffness, branch_stiffness
from mount_analysis.mount_dynamics import dynamic_frequency_response
from mount_analysis.params import configuration_from_parameters, load_parameters_file
from mount_analysis.params import ParameterError, parameters_from_configuration
from mount_analysis.zoh import zoh_discretise
import numpy as np
import pytest

CONFIG = Path(__file__).resolve().parents[1] / 'config'
SHIPPED = sorted(CONFIG.glob('*.yaml'))
WITH_MODELS = ('focalized_hydraulic_dynamic',)  # ships with decouplers
DYNAMIC = CONFIG / 'focalized_hydraulic_dynamic.yaml'
TRACK = (4.0e5, 4000.0, 100.0)  # k_t (N/m), c_t (N s/m), m_t (kg): the example's track
FREQUENCY = np.geomspace(1.0, 80.0, 120)


def track_stiffness(omega):
    """Return the track branch k_t Z / (k_t + Z), Z = i w c_t - w^2 m_t."""
    k, c, m = TRACK
    return branch_stiffness(k, 1j * omega * c - omega ** 2 * m)


def simulated_first_harmonic(amplitude, gap, frequency_hz, periods=40, steps=4000):
    """
    Return F_1 / X_1 of the track driven through a dead zone by x_a = X sin(w t), simulated.

    The track k_t (u - x_f) = m_t x_f'' + c_t x_f' is stepped exactly (the input u held at its
    value in the middle of each step) for ``periods`` periods from rest; the first harmonics
    of its force k_t (u - x_f) and of x_a are taken over the last period's samples.
    """
    k, c, m = TRACK
    omega = 2.0 * np.pi * frequency_hz
    dt = 1.0 / (frequency_hz * steps)
    system = np.array([[0.0, 1.0], [-k / m, -c / m]])
    inputs = np.array([[0.0], [k / m]])
    phi, gamma = zoh_discretise(system, inputs, dt)
    t = dt * np.arange(periods * steps)

    def dead_zone(time):
        drive = amplitude * np.sin(omega * time)
        return np.sign(drive) * np.maximum(np.abs(drive) - gap, 0.0)

    held = dead_zone(t + 0.5 * dt)
    state = np.zeros(2)
    fluid = np.empty(steps)
    for index, u in enumerate(held):
        if index >= (periods - 1) * steps:
            fluid[index - (periods - 1) * steps] = state[0]
        state = phi @ state + gamma[:, 0] * u
    last = t[-steps:]
    forces = k * (dead_zone(last) - fluid)
    basis = np.exp(-1j * omega * last)
    force = 2.0 / steps * np.sum(forces * basis)
    motion = 2.0 / steps * np.sum(amplitude * np.sin(omega * last) * basis)
    return force / motion


def decoupled(gap=3e-4, payne=()):
    """Return the example's parameters with a decoupler on m1 and m2 (and a Payne model)."""
    params = load_parameters_file(DYNAMIC)
    assert params['mounts.m1.decoupler_gap_m'] == 5e-4  # as shipped
    for name in ('m1', 'm2'):
        params[f'mounts.{name}.decoupler_gap_m'] = gap
        if payne:
            params[f'mounts.{name}.payne'] = list(payne)
    return params


def test_dead_zone_describing_function_limits():
    """N = 0 up to the gap, N(2) from its closed form, N -> 1 - 4 / (pi a) far above."""
    assert np.all(dead_zone_describing_function([0.0, 0.5, 1.0]) == 0.0)
    closed = 1.0 - 2.0 / np.pi * (np.pi / 6.0 + np.sqrt(0.75) / 2.0)
    assert dead_zone_describing_function(2.0) == pytest.approx(closed, rel=1e-14)
    large = np.array([1e3, 1e5])
    assert np.allclose(dead_zone_describing_function(large), 1.0 - 4.0 / (np.pi * large),
                       rtol=0.0, atol=1e-6 / large)
    values = dead_zone_describing_function(np.linspace(1.0, 50.0, 500))
    assert np.all(np.diff(values) > 0.0)


@pytest.mark.parametrize('ratio, frequency_hz', [(1.5, 8.0), (3.0, 25.0), (12.0, 4.0)])
def test_decoupler_stiffness_is_the_simulated_first_harmonic(ratio, frequency_hz):
    """N(X / delta) K_t*(w) equals the first harmonic of the dead-zone-driven track (1e-3)."""
    gap = 2e-4
    models = AmplitudeModels.of_mounts([Mount('m', np.zeros(3), np.zeros(3),
                                              np.array([1e5, 0.0, 0.0]), track=np.array(TRACK),
                                              decoupler_gap_m=gap)])
    omega = 2.0 * np.pi * frequency_hz
    track = track_stiffness(np.array([omega]))[:, None]
    described = track + models.stiffness_change(np.array([[ratio * gap]]), track)
    simulated = simulated_first_harmonic(ratio * gap, gap, frequency_hz)
    assert abs(described[0, 0] - simulated) <= 1e-3 * abs(simulated)


def test_below_the_gap_nothing_far_above_the_linear_track():
    """Below the gap the track carries nothing; at 10^6 gaps K* is the linear one (1e-5)."""
    gap = 3e-4
    mount = Mount('m', np.zeros(3), np.zeros(3), np.array([3e5, 0.0, 0.0]),
                  np.array([150.0, 0.0, 0.0]), track=np.array(TRACK), decoupler_gap_m=gap)
    models = AmplitudeModels.of_mounts([mount])
    omega = 2.0 * np.pi * FREQUENCY
    linear = axial_dynamic_stiffness(3e5, 150.0, [], [], TRACK, omega)
    without = axial_dynamic_stiffness(3e5, 150.0, [], [], [], omega)
    track = track_stiffness(omega)[:, None]
    for amplitude in (0.0, 1e-6, 0.999 * gap):
        change = models.stiffness_change(np.full((omega.size, 1), amplitude), track)[:, 0]
        assert np.allclose(linear + change, without, rtol=1e-12, atol=0.0)
    change = models.stiffness_change(np.full((omega.size, 1), 1e6 * gap), track)[:, 0]
    assert np.allclose(linear + change, linear, rtol=1e-5, atol=0.0)


def test_every_amplitude_is_passive():
    """Im K*(w, X) >= 0 at every frequency and amplitude, decoupler and Payne together."""
    mount = Mount('m', np.zeros(3), np.zeros(3), np.array([3e5, 0.0, 0.0]),
                  np.array([150.0, 0.0, 0.0]), maxwell_stiffness=np.array([2e5]),
                  maxwell_damping=np.array([300.0]), track=np.array(TRACK),
                  decoupler_gap_m=3e-4, payne=np.array([0.55, 2e-4, 0.6]))
    models = AmplitudeModels.of_mounts([mount])
    omega = 2.0 * np.pi * np.geomspace(0.1, 500.0, 300)
    linear = axial_dynamic_stiffness(3e5, 150.0, [2e5], [300.0], TRACK, omega)
    track = track_stiffness(omega)
    for amplitude in np.geomspace(1e-7, 1e-1, 40):
        change = models.stiffness_change(np.full((omega.size, 1), amplitude), track[:, None])
        stiffness = linear + change[:, 0]
        assert np.all(stiffness.imag >= 0.0)
        assert np.all(stiffness.real > 0.0)


def test_payne_softens_the_static_rate_between_its_limits():
    """k_a at small amplitudes, ratio_inf k_a at large ones, half-way at x_c."""
    mount = Mount('m', np.zeros(3), np.zeros(3), np.array([4e5, 0.0, 0.0]),
                  payne=np.array([0.5, 1e-4, 0.6]))
    models = AmplitudeModels.of_mounts([mount])
    change = models.rate_change(np.array([[1e-9], [1e-4], [1.0]]))[:, 0]
    assert change[0] == pytest.approx(0.0, abs=1e-3 * 4e5)
    assert change[1] == pytest.approx(-0.25 * 4e5, rel=1e-12)
    assert change[2] == pytest.approx(-0.5 * 4e5, rel=1e-4)


def test_small_excitation_is_the_linear_frf_without_the_track():
    """Every compression below the gap: the harmonic balance is the FRF without the tracks."""
    config = configuration_from_parameters(decoupled())
    omega = 2.0 * np.pi * FREQUENCY
    balance = harmonic_balance(config.system, omega, 1.0)
    assert balance.mount_amplitude_m.max() < 3e-4
    without = load_parameters_file(DYNAMIC)
    without['mounts.m1.track'] = without['mounts.m2.track'] = []
    without['mounts.m1.decoupler_gap_m'] = without['mounts.m2.decoupler_gap_m'] = 0.0
    reference = dynamic_frequency_response(configuration_from_parameters(without).system
                                           .design(), omega)[0]
    assert np.allclose(balance.response, reference, rtol=1e-9, atol=0.0)
    assert not np.allclose(balance.response, dynamic_frequency_response(
        config.system.design(), omega)[0], rtol=1e-2, atol=0.0)


def test_large_excitation_is_the_linear_frf_with_the_track():
    """Compressions above 10^5 gaps: the harmonic balance is the linear FRF with the tracks."""
    config = configuration_from_parameters(decoupled(gap=1e-9))
    omega = 2.0 * np.pi * FREQUENCY
    balance = harmonic_balance(config.system, omega, 1000.0)
    assert balance.mount_amplitude_m[:, :2].min() > 1e5 * 1e-9
    reference = dynamic_frequency_response(config.system.design(), omega)[0]
    assert np.allclose(balance.response, reference, rtol=1e-4, atol=0.0)


def test_harmonic_balance_solves_its_own_equations():
    """At the fixed point X = T0 |g^T Q| and the axial forces are K*(w, X) g^T Q."""
    config = configuration_from_parameters(decoupled(payne=(0.6, 2e-4, 0.6)))
    omega = 2.0 * np.pi * FREQUENCY
    torque = 60.0
    balance = harmonic_balance(config.system, omega, torque)
    assert balance.residual.max() < 1e-9
    design = config.system.design()
    linear = dynamic_frequency_response(design, omega)[0]
    assert not np.allclose(balance.response, linear, rtol=1e-2, atol=0.0)
    # Equilibrium: the mounts' wrenches balance the unit torque less the inertia force.
    inertia = -omega[:, None] ** 2 * (balance.response @ design.matrices().M[0].T)
    total = balance.wrenches.sum(axis=1)
    torque_vector = design.matrices().T[0]
    assert np.allclose(inertia + total, torque_vector, rtol=0.0, atol=1e-9)


@pytest.mark.parametrize('path', SHIPPED, ids=lambda path: path.stem)
def test_empty_models_change_nothing(path):
    """Shipped configs: no amplitude keys, linear documents unchanged, T0 > 0 exactly linear."""
    params = load_parameters_file(path)
    if path.stem in WITH_MODELS:  # compared without its models
        params = {name: value for name, value in params.items()
                  if not name.endswith('.decoupler_gap_m')}
    config = configuration_from_parameters(params)
    written = parameters_from_configuration(config)
    assert not [name for name in written if name.endswith(('.decoupler_gap_m', '.payne'))]
    linear = frf_document(config, FREQUENCY)
    assert amplitude_frf_document(config, FREQUENCY, 0.0) == linear
    assert 'amplitude' not in linear
    at_amplitude = amplitude_frf_document(config, FREQUENCY, 50.0)
    for key in ('real', 'imag'):
        assert np.array_equal(at_amplitude[key], linear[key])
    assert at_amplitude['mount_force_magnitude'] == linear['mount_force_magnitude']
    assert at_amplitude['amplitude']['iterations'] == [0] * FREQUENCY.size
    # With models, the documents that are not at an amplitude are those without them.
    with_models = dict(params)
    for name in params['mount_names']:
        with_models[f'mounts.{name}.payne'] = [0.5, 1e-4, 0.6]
        if params.get(f'mounts.{name}.track'):
            with_models[f'mounts.{name}.decoupler_gap_m'] = 2e-4
    modelled = configuration_from_parameters(with_models)
    analysis, modelled_analysis = analyse(config), analyse(modelled)
    assert json.dumps(modes_document(modelled_analysis)) == json.dumps(modes_document(analysis))
    # The verdict of amplitude-dependent mounts says where it holds; the rest is unchanged.
    modelled_tra, tra = tra_document(modelled_analysis), tra_document(analysis)
    assert modelled_tra.pop('holds')['torque_amplitude_nm'] == 0.0
    assert ('holds' in tra) == config.system.design().has_internal_states
    tra.pop('holds', None)
    assert json.dumps(modelled_tra) == json.dumps(tra)
    assert json.dumps(frf_document(modelled, FREQUENCY)) == json.dumps(linear)


def test_parameters_round_trip_and_rules():
    """The models are written back when used; a decoupler without a track warns; bounds."""
    params = decoupled(payne=(0.6, 2e-4, 0.6))
    config = configuration_from_parameters(params)
    written = parameters_from_configuration(config)
    assert written['mounts.m1.decoupler_gap_m'] == 3e-4
    assert written['mounts.m2.payne'] == [0.6, 2e-4, 0.6]
    assert not config.warnings
    no_track = configuration_from_parameters(dict(params, **{'mounts.m3.decoupler_gap_m': 1e-4}))
    assert [w for w in no_track.warnings if w.startswith('mounts.m3.decoupler_gap_m') and
            'no track' in w]
    for bad in ([1.5, 1e-4, 0.6], [0.5, 0.0, 0.6], [0.5, 1e-4]):
        with pytest.raises(ParameterError, match='mounts.m1.payne'):
            configuration_from_parameters(dict(params, **{'mounts.m1.payne': bad}))
    with pytest.raises(ParameterError, match='mounts.m1.decoupler_gap_m'):
        configuration_from_parameters(dict(params, **{'mounts.m1.decoupler_gap_m': -1e-4}))


def write_decoupled(tmp_path):
    """Write the example with decouplers to a parameters file and return its path."""
    from mount_analysis.params import parameters_to_yaml

    path = tmp_path / 'decoupled.yaml'
    path.write_text(parameters_to_yaml(decoupled()))
    return path


def test_cli_frf_at_a_torque_amplitude(tmp_path, capsys):
    """The FRF at a torque amplitude adds its key, one entry per frequency and mount."""
    path = write_decoupled(tmp_path)
    assert main(['frf', str(path), '--json', '--points', '50', '--torque-amplitude', '20']) == 0
    document = json.loads(capsys.readouterr().out)
    amplitude = document['amplitude']
    assert amplitude['torque_nm'] == 20.0
    assert len(amplitude['iterations']) == 50
    assert set(amplitude['mount_amplitude_m']) == {'m1', 'm2', 'm3', 'm4'}
    assert amplitude['max_residual'] < 1e-9
    # The local forces are those of the balance: a rotation of each mount's force, so their
    # lengths equal the body-frame forces' lengths at every frequency.
    for name, magnitude in document['mount_force_magnitude'].items():
        local = document['mount_force_local'][name]['magnitude']
        np.testing.assert_allclose(np.linalg.norm(local, axis=1),
                                   np.linalg.norm(magnitude, axis=1), rtol=1e-12)
    assert main(['frf', str(path), '--json', '--points', '50']) == 0
    assert 'amplitude' not in json.loads(capsys.readouterr().out)


def test_cli_names_the_frequencies_that_do_not_converge(tmp_path, capsys, monkeypatch):
    """Without iterations the fixed point is not reached: one error line naming frequencies."""
    path = write_decoupled(tmp_path)
    monkeypatch.setattr(amplitude_response, 'MAX_ITERATIONS', 0)
    assert main(['frf', str(path), '--points', '20', '--torque-amplitude', '200']) == 2
    error = capsys.readouterr().err.strip()
    assert len(error.splitlines()) == 1
    assert 'does not converge at' in error and 'Hz' in error


def test_slopes_are_the_derivatives_of_the_models():
    """dK*(w, X) / dX (Newton's Jacobian) equals central differences of K*(w, X)."""
    mount = Mount('m', np.zeros(3), np.zeros(3), np.array([3e5, 0.0, 0.0]),
                  track=np.array(TRACK), decoupler_gap_m=2e-4, payne=np.array([0.5, 1e-4, 0.7]))
    models = AmplitudeModels.of_mounts([mount])
    track = track_stiffness(2.0 * np.pi * np.array([5.0, 12.0, 30.0]))[:, None]
    for amplitude in (5e-5, 2.5e-4, 1e-3, 4e-2):
        x = np.full((3, 1), amplitude)
        step = 1e-6 * amplitude
        numeric = (models.stiffness_change(x + step, track)
                   - models.stiffness_change(x - step, track)) / (2.0 * step)
        assert np.allclose(models.stiffness_slope(x, track), numeric, rtol=1e-5,
                           atol=1e-9 * np.abs(track).max() / amplitude)


def test_band_at_small_and_large_amplitudes_is_without_and_with_the_track():
    """Residuals and forced coupling over the band: small T0 = no tracks, large T0 = linear."""
    from mount_analysis.amplitude_band import amplitude_band

    frequency = np.geomspace(5.0, 60.0, 150)
    config = configuration_from_parameters(decoupled(gap=3e-4))
    without = load_parameters_file(DYNAMIC)
    without['mounts.m1.track'] = without['mounts.m2.track'] = []
    without['mounts.m1.decoupler_gap_m'] = without['mounts.m2.decoupler_gap_m'] = 0.0
    rubber = amplitude_band(configuration_from_parameters(without).system, frequency, 0.01)
    small = amplitude_band(config.system, frequency, 0.01, 1.0)
    linear = amplitude_band(config.system, frequency, 0.01)
    assert small.mount_amplitude_m[:, :2].max() < 3e-4
    assert np.allclose(small.residuals.stiffness_residual, rubber.residuals.stiffness_residual,
                       rtol=1e-7, atol=1e-12)
    assert np.allclose(small.residuals.damping_residual, rubber.residuals.damping_residual,
                       rtol=1e-7, atol=1e-12)
    assert np.allclose(small.forced_coupling, rubber.forced_coupling, rtol=1e-7, atol=1e-12)
    large = amplitude_band(configuration_from_parameters(decoupled(gap=1e-9)).system,
                           frequency, 0.01, 1000.0)
    assert np.allclose(large.residuals.stiffness_residual, linear.residuals.stiffness_residual,
                       rtol=1e-3, atol=1e-6)
    assert np.allclose(large.forced_coupling, linear.forced_coupling, rtol=1e-3, atol=1e-6)
    assert not np.allclose(small.forced_coupling, linear.forced_coupling, rtol=1e-2)


def test_cli_tra_over_band_at_a_torque_amplitude(tmp_path, capsys):
    """The band at a torque amplitude: its amplitudes and the forced-response window."""
    path = write_decoupled(tmp_path)
    assert main(['tra', str(path), '--over-band', '--json', '--points', '60',
                 '--torque-amplitude', '20']) == 0
    document = json.loads(capsys.readouterr().out)
    assert document['amplitude']['torque_nm'] == 20.0
    assert len(document['forced_coupling_ratio']) == 60
    assert len(document['amplitude']['mount_amplitude_m']['m1']) == 60
    assert main(['tra', str(path), '--over-band', '--points', '60']) == 0
    assert 'forced response coupled below' in capsys.readouterr().out
    assert main(['tra', str(path), '--torque-amplitude', '20']) == 2
    assert '--torque-amplitude: needs --over-band' in capsys.readouterr().err


def test_config_torque_amplitude_is_the_default(tmp_path, capsys):
    """analysis.torque_amplitude_nm is the default of --torque-amplitude; 0 overrides it."""
    from mount_analysis.params import parameters_to_yaml

    path = tmp_path / 'at_amplitude.yaml'
    path.write_text(parameters_to_yaml(dict(decoupled(), **{'analysis.torque_amplitude_nm':
                                                            20.0})))
    assert main(['frf', str(path), '--json', '--points', '30']) == 0
    assert json.loads(capsys.readouterr().out)['amplitude']['torque_nm'] == 20.0
    assert main(['frf', str(path), '--json', '--points', '30', '--torque-amplitude', '0']) == 0
    assert 'amplitude' not in json.loads(capsys.readouterr().out)
    assert main(['tra', str(path), '--over-band', '--json', '--points', '30']) == 0
    assert json.loads(capsys.readouterr().out)['amplitude']['torque_nm'] == 20.0
