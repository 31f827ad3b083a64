"""
The node's linear model at an operating amplitude, and the band where it holds.

The node ignored the amplitude models: at ``simulation.operating_amplitude_m`` its simulation
and analyses are the model linearised there (the track scaled by the dead-zone describing
function, k_a by the Payne factor), with an exact ZOH, and the band of amplitudes where that
linearisation holds is derived from the models.
"""

from dataclasses import replace
import json
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticStatus
from mount_analysis.amplitude_models import AmplitudeModels
from mount_analysis.amplitude_response import harmonic_balance
from mount_analysis.analysis import analyse
from mount_analysis.documents import modes_document, tra_document
from mount_analysis.model import Mount
from mount_analysis.mount_dynamics import axial_dynamic_stiffness, branch_dynamic_stiffness
from mount_analysis.mount_dynamics import compression_axes, dynamic_frequency_response
from mount_analysis.mount_dynamics import state_space_model
from mount_analysis.operating_point import linearisation_band, linearised_mount
from mount_analysis.operating_point import linearised_system, operating_system
from mount_analysis.params import configuration_from_parameters, load_configuration
from mount_analysis.params import ParameterError, parameters_from_configuration
from mount_analysis.response import dynamic_stiffness
from mount_analysis.ros.diagnostics import amplitude_status
from mount_analysis.simulation import NANOSECONDS, Simulation
import numpy as np
import pytest
from scipy.linalg import expm

CONFIG = Path(__file__).resolve().parents[1] / 'config'
HYDRAULIC = CONFIG / 'focalized_hydraulic_dynamic.yaml'
PAYNE = [0.55, 2e-4, 0.6]


def with_amplitude(path: Path, amplitude_m: float, payne: bool = False):
    """Return a shipped config at operating amplitude ``amplitude_m`` (and Payne on m1, m3)."""
    values = parameters_from_configuration(load_configuration(path))
    values['simulation.operating_amplitude_m'] = amplitude_m
    if payne:
        values['mounts.m1.payne'] = PAYNE
        values['mounts.m3.payne'] = PAYNE
    return configuration_from_parameters(values)


def test_the_track_scaled_by_n_has_n_times_its_complex_stiffness_at_every_frequency():
    """Scaling [k_t, c_t, m_t] by N scales the track's K_t*(w) by N (mount_dynamics' K*)."""
    mount = load_configuration(HYDRAULIC).system.mounts[0]
    mount = replace(mount, payne=np.array(PAYNE))
    omega = np.geomspace(1e-2, 1e5, 300)
    models = AmplitudeModels.of_mounts([mount])
    track = branch_dynamic_stiffness(np.zeros(0), np.zeros(0), mount.track, omega)
    for amplitude in (4e-4, 5.2e-4, 1e-3, 7e-3):
        linear = linearised_mount(mount, amplitude)
        factor = float(models.track_factor(np.array([amplitude]))[0])
        rate = float(models.rate_change(np.array([amplitude]))[0]) + mount.stiffness[0]
        assert linear.decoupler_gap_m == 0.0 and not len(linear.payne)
        scaled = branch_dynamic_stiffness(np.zeros(0), np.zeros(0), linear.track, omega)
        np.testing.assert_allclose(scaled, factor * track, rtol=1e-13, atol=0.0)
        # The whole axial K* is K*(w, X) of the describing functions.
        wanted = axial_dynamic_stiffness(rate, mount.damping[0], [], [], mount.track, omega) \
            + (factor - 1.0) * track
        got = axial_dynamic_stiffness(linear.stiffness[0], linear.damping[0], [], [],
                                      linear.track, omega)
        np.testing.assert_allclose(got, wanted, rtol=1e-12)
    # Below the gap the track transmits nothing and adds no state.
    closed = linearised_system(load_configuration(HYDRAULIC).system, 4e-4)
    assert state_space_model(closed.design()).size == 12


def state_space_frf(design, omega):
    """Return q(w) per unit torque of the state space: [I 0] (i w I - A)^-1 B T."""
    model = state_space_model(design)
    torque = design.matrices().single().T
    eye = np.eye(model.size)
    return np.array([np.linalg.solve(1j * w * eye - model.system, model.inputs @ torque)[:6]
                     for w in omega])


def describing_function_frf(system, amplitude, omega):
    """Return the FRF with every mount's K*(w, X) from the amplitude models, per unit torque."""
    design = system.design()
    matrices = design.matrices()
    axes = compression_axes(design)[0]
    models = AmplitudeModels.of_mounts(system.mounts)
    branches = branch_dynamic_stiffness(design.maxwell_stiffness[0], design.maxwell_damping[0],
                                        design.track[0], omega)
    track = branch_dynamic_stiffness(np.zeros((len(axes), 0)), np.zeros((len(axes), 0)),
                                     design.track[0], omega).T
    change = models.stiffness_change(np.full((omega.size, len(axes)), amplitude), track)
    matrix = dynamic_stiffness(matrices.M, matrices.K, matrices.C, omega)[0]
    matrix = matrix + np.einsum('mf,mi,mj->fij', branches, axes, axes)
    matrix = matrix + np.einsum('fm,mi,mj->fij', change, axes, axes)
    torque = np.broadcast_to(matrices.T[0][:, None], (omega.size, 6, 1)).astype(complex)
    return np.linalg.solve(matrix, torque)[..., 0]


@pytest.mark.parametrize('amplitude', [3e-4, 8e-4, 2e-3])
def test_the_linearised_state_space_has_the_describing_function_frf(amplitude):
    """The ZOH's state space at X_op has the FRF of K*(w, X_op) at every mount."""
    system = with_amplitude(HYDRAULIC, amplitude, payne=True).system
    omega = 2.0 * np.pi * np.geomspace(0.5, 200.0, 60)
    linear = linearised_system(system, amplitude)
    expected = describing_function_frf(system, amplitude, omega)
    np.testing.assert_allclose(state_space_frf(linear.design(), omega), expected, rtol=1e-9,
                               atol=1e-12 * np.abs(expected).max())


def test_linearised_at_the_harmonic_balance_amplitudes_gives_the_harmonic_balance_response():
    """At each frequency, the model at the balance's X_i(w) responds as the balance says."""
    system = with_amplitude(HYDRAULIC, 1e-3, payne=True).system
    omega = 2.0 * np.pi * np.array([3.0, 9.0, 17.0, 25.0, 40.0])
    balance = harmonic_balance(system, omega, 300.0)
    assert np.ptp(balance.mount_amplitude_m[:, 0]) > 0.0  # amplitudes differ with w
    for index, w in enumerate(omega):
        linear = linearised_system(system, balance.mount_amplitude_m[index])
        response = dynamic_frequency_response(linear.design(), np.array([w]))[0, 0]
        np.testing.assert_allclose(response, balance.response[index], rtol=1e-7,
                                   atol=1e-9 * np.abs(balance.response[index]).max())


def test_the_zoh_step_of_the_linearised_model_is_the_matrix_exponential():
    """The simulation at X_op steps exactly: Phi, Gamma of expm([[A, B], [0, 0]] h)."""
    config = with_amplitude(HYDRAULIC, 1.5e-3, payne=True)
    design = operating_system(config).design()
    model = state_space_model(design)
    simulation = Simulation(design, 'powertrain')
    assert simulation.stepping == 'modal'
    rng = np.random.default_rng(5)
    stamps = NANOSECONDS + np.cumsum(rng.choice([250_000, 1_000_000, 3_333_333], size=200))
    forces = rng.normal(scale=[20.0, 20.0, 20.0, 80.0, 10.0, 10.0], size=(stamps.size, 6))
    size = model.size
    augmented = np.zeros((size + 6, size + 6))
    augmented[:size, :size], augmented[:size, size:] = model.system, model.inputs
    state = np.zeros(size)
    simulation.accept(int(NANOSECONDS), 'powertrain', forces[0])
    previous, held = NANOSECONDS, forces[0]
    for stamp, force in zip(stamps, forces[1:]):
        step = expm(augmented * ((int(stamp) - previous) * 1e-9))
        state = step[:size, :size] @ state + step[:size, size:] @ held
        result = simulation.accept(int(stamp), 'powertrain', force)
        previous, held = int(stamp), force
        np.testing.assert_allclose(result.position, state[:6], rtol=1e-9,
                                   atol=1e-12 * np.abs(state[:6]).max())
    # Both tracks are open at 1.5 mm (half-gap 0.5 mm): two states each.
    assert model.size == 16


@pytest.mark.parametrize('name', ['focalized.yaml', 'focalized_hydraulic.yaml',
                                  'v6_decoupled.yaml'])
def test_empty_amplitude_models_or_a_zero_amplitude_change_nothing_bit_for_bit(name):
    """Without amplitude models X_op changes nothing; X_op = 0 is the linear model itself."""
    base = load_configuration(CONFIG / name)
    at = with_amplitude(CONFIG / name, 2e-3)
    assert operating_system(base) is base.system and operating_system(at) is at.system
    assert json.dumps(modes_document(analyse(at))) == json.dumps(modes_document(analyse(base)))
    assert json.dumps(tra_document(analyse(at))) == json.dumps(tra_document(analyse(base)))
    hydraulic = load_configuration(HYDRAULIC)
    assert operating_system(hydraulic) is hydraulic.system
    stamps = [NANOSECONDS + k * 1_000_000 for k in range(100)]
    runs = []
    for design in (operating_system(hydraulic).design(), hydraulic.system.design()):
        simulation = Simulation(design, 'powertrain')
        runs.append(np.array([simulation.accept(s, 'powertrain', [0, 0, 0, 50.0, 0, 0])
                              .mount_wrenches for s in stamps]))
    assert np.array_equal(runs[0], runs[1])


def test_the_node_analyses_are_at_the_operating_amplitude():
    """get_modes and get_tra_status analyse the linearised model; the idle regime differs."""
    small = analyse(with_amplitude(HYDRAULIC, 2e-4))  # decoupler open: no track
    large = analyse(with_amplitude(HYDRAULIC, 5e-2))  # nearly the linear model
    linear = analyse(load_configuration(HYDRAULIC))
    expected = analyse(replace(load_configuration(HYDRAULIC), system=linearised_system(
        load_configuration(HYDRAULIC).system, 2e-4)))
    np.testing.assert_array_equal(small.undamped.frequency_hz, expected.undamped.frequency_hz)
    assert not np.allclose(small.undamped.frequency_hz, linear.undamped.frequency_hz,
                           rtol=1e-3)
    np.testing.assert_allclose(large.undamped.frequency_hz, linear.undamped.frequency_hz,
                               rtol=0.05)


def relative_change(mount, reference_m, amplitude_m, omega):
    """Return max_w |K*(w, X) - K*(w, X_op)| / |K*(w, X_op)| of a mount, from its K*."""
    def stiffness(x):
        linear = linearised_mount(mount, x)
        return axial_dynamic_stiffness(linear.stiffness[0], linear.damping[0], [], [],
                                       linear.track, omega)

    reference = stiffness(reference_m)
    return float(np.max(np.abs(stiffness(amplitude_m) - reference) / np.abs(reference)))


@pytest.mark.parametrize('amplitude', [6e-4, 2e-3])
def test_the_band_edges_are_where_the_stiffness_changed_by_the_tolerance(amplitude):
    """At each edge K*(w, X) is 10 % from K*(w, X_op) somewhere in the band, inside less."""
    config = with_amplitude(HYDRAULIC, amplitude, payne=True)
    omega = config.settings.band_omega()
    band = linearisation_band(config.system, amplitude, omega)
    assert band.tolerance == pytest.approx(0.1)
    for index in (0, 2):  # a hydraulic mount with Payne, and a rubber one with Payne only
        mount = config.system.mounts[index]
        low, high = band.low_m[index], band.high_m[index]
        assert 0.0 < low < amplitude < high
        if high == np.inf:  # Payne's rate already near ratio_inf: it softens no further
            assert index == 2 and relative_change(mount, amplitude, 1.0, omega) < 0.1
            high = amplitude
        else:
            change = relative_change(mount, amplitude, high, omega)
            assert change == pytest.approx(0.1, rel=1e-6)
            assert relative_change(mount, amplitude, high * 1.01, omega) > 0.1
        assert relative_change(mount, amplitude, low, omega) == pytest.approx(0.1, rel=1e-6)
        assert relative_change(mount, amplitude, low * 1.001, omega) < 0.1
        assert relative_change(mount, amplitude, high / 1.001, omega) < 0.1
        assert relative_change(mount, amplitude, low / 1.01, omega) > 0.1
    # m4 has no amplitude models: it holds at every amplitude.
    assert band.low_m[3] == 0.0 and band.high_m[3] == np.inf
    assert list(band.outside([amplitude, band.low_m[1] / 2.0, amplitude, 1.0])) == [1]
    linear = linearisation_band(config.system, 0.0, omega)
    assert np.all(linear.low_m == 0.0) and np.all(linear.high_m == np.inf)


def test_the_simulation_keeps_the_range_of_each_compression():
    """Half the range of g_i^T q over the steps since the last call, then a new window."""
    config = load_configuration(HYDRAULIC)
    simulation = Simulation(config.system.design(), 'powertrain')
    assert simulation.take_compression_amplitude() is None
    axes = compression_axes(config.system.design())[0]
    stamps = [NANOSECONDS + k * 1_000_000 for k in range(400)]
    compressions = []
    for k, stamp in enumerate(stamps):
        torque = 500.0 * np.sin(2.0 * np.pi * 10.0 * k * 1e-3)
        compressions.append(axes @ simulation.accept(stamp, '', [0, 0, 0, torque, 0, 0])
                            .position)
        if k == 199:
            first = simulation.take_compression_amplitude()
    second = simulation.take_compression_amplitude()
    compressions = np.array(compressions)
    np.testing.assert_allclose(first, 0.5 * np.ptp(compressions[:200], axis=0), rtol=1e-12)
    np.testing.assert_allclose(second, 0.5 * np.ptp(compressions[200:], axis=0), rtol=1e-12)
    assert simulation.take_compression_amplitude() is None and np.all(second > 0.0)


def test_the_amplitude_status_warns_naming_the_mounts_outside_their_band():
    """OK inside, WARN outside with the mounts, amplitudes and bands; 0 is the linear model."""
    config = with_amplitude(HYDRAULIC, 2e-3)
    band = linearisation_band(config.system, 2e-3, config.settings.band_omega())
    inside = amplitude_status('/n', 'n', band, np.array([2.1e-3, 1.9e-3, 1e-6, 1e-6]))
    assert inside.level == DiagnosticStatus.OK, inside.message
    assert inside.name == '/n: operating amplitude'
    outside = amplitude_status('/n', 'n', band, np.array([2e-5, 2.1e-3, 1e-6, 1e-6]))
    assert outside.level == DiagnosticStatus.WARN
    assert 'm1 at 0.02 mm' in outside.message and 'm2' not in outside.message
    found = {item.key: item.value for item in outside.values}
    assert found['mounts_outside'] == 'm1' and found['operating_amplitude_m'] == '0.002'
    assert float(found['m1_amplitude_m']) == 2e-5 and found['m4_band_m'] == '[0, inf]'
    idle = amplitude_status('/n', 'n', band, None)
    assert idle.level == DiagnosticStatus.OK and 'no step' in idle.message
    linear = load_configuration(HYDRAULIC)
    status = amplitude_status('/n', 'n', linearisation_band(
        linear.system, 0.0, linear.settings.band_omega()), np.array([1e-9] * 4))
    assert status.level == DiagnosticStatus.OK and 'linear model' in status.message


def test_a_negative_operating_amplitude_is_refused():
    """simulation.operating_amplitude_m is a compression amplitude: not below 0."""
    with pytest.raises(ParameterError, match='simulation.operating_amplitude_m'):
        with_amplitude(HYDRAULIC, -1e-3)


def test_mount_dataclass_unchanged_without_models():
    """A mount without amplitude models is returned as it is (the same object)."""
    mount = Mount('m', np.zeros(3), np.zeros(3), np.array([1e5, 1e5, 1e5]))
    assert linearised_mount(mount, 1e-3) is mount
