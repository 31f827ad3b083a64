"""
Tests of engine-order run-ups (``mount-analysis runup``) and their Campbell diagram.

The references are independent: M, K, C from the strain-energy assembly of ``reference_model``,
a direct complex solve at each excitation frequency, the inline four's second-order shaking
force written out by hand (4 m r lambda w^2, vertical, on the crank axis), each mount's force
as Theta^T (K_i + i w C_i) Q from its own element matrices, and the damped natural frequencies
from the eigenvalues of the first-order state matrix.
"""

import json
from pathlib import Path
from typing import Any

from mount_analysis.cli import main as cli
from mount_analysis.model import rotation_matrix
from mount_analysis.params import load_parameters_file
import numpy as np
import pytest
from reference_model import mount_matrices, reference_matrices

REPO_ROOT = Path(__file__).resolve().parents[1]
INLINE4 = REPO_ROOT / 'config' / 'inline4_focalized.yaml'
V6 = REPO_ROOT / 'config' / 'v6_diesel.yaml'
HYDRAULIC = REPO_ROOT / 'config' / 'focalized_hydraulic_dynamic.yaml'


def run_json(capsys: pytest.CaptureFixture, *argv: str) -> dict[str, Any]:
    """Run a ``--json`` command in-process; return the parsed document."""
    status = cli.main([*argv, '--json'])
    captured = capsys.readouterr()
    assert status == 0, captured.err
    return json.loads(captured.out)


def dynamic_stiffness(path: Path, omega: float) -> np.ndarray:
    """Return K - w^2 M + i w C of the independent assembly."""
    mass, stiffness, damping = reference_matrices(path)
    return stiffness - omega ** 2 * mass + 1j * omega * damping


def mount_local_forces(path: Path, response: np.ndarray, omega: float) -> dict[str, np.ndarray]:
    """Return Theta_i^T (K_i + i w C_i) Q, the force of each mount along its p, q, r axes."""
    params = load_parameters_file(path)
    return {name: rotation_matrix(np.asarray(params.get(f'mounts.{name}.orientation_deg',
                                                        [0.0] * 3))).T @ (matrix @ response)[:3]
            for name, matrix in mount_matrices(params, omega).items()}


def test_inline_four_second_order_shaking_is_frf_times_force(
        capsys: pytest.CaptureFixture, tmp_path: Path) -> None:
    """With no crank torque, order 2 is H(w) [0, 0, 4 m r lambda W^2, c x F]; order 1 is 0."""
    params = load_parameters_file(INLINE4)
    # The torque map of the example would add crank torque: use a copy without it.
    text = INLINE4.read_text(encoding='utf-8').replace(
        'torque_map: inline4_torque_map.csv', 'torque_amplitude: [0.0]')
    config = tmp_path / 'inline4_shaking.yaml'
    config.write_text(text, encoding='utf-8')
    document = run_json(capsys, 'runup', str(config), '--rpm', '600:6000', '--step', '100',
                        '--orders', '1,2')
    assert document['schema'] == 'mount_analysis/runup/1'
    assert document['orders'] == [1.0, 2.0]
    rpm = np.asarray(document['rpm'])
    np.testing.assert_allclose(rpm, np.arange(600.0, 6000.1, 100.0))
    radius = 0.5 * params['engine.stroke']
    ratio = radius / params['engine.rod_length']
    centre = np.asarray(params['engine.crank_center'])
    response = np.asarray(document['response']['2'])
    first = np.asarray(document['response']['1'])
    assert np.abs(first).max() <= 1e-12 * np.abs(response).max()
    for index, speed in enumerate(rpm):
        crank = 2.0 * np.pi * speed / 60.0
        force = np.array([0.0, 0.0, 4.0 * params['engine.reciprocating_mass'] * radius
                          * ratio * crank ** 2])
        load = np.concatenate([force, np.cross(centre, force)])
        omega = 2.0 * crank
        expected = np.linalg.solve(dynamic_stiffness(config, omega), load)
        np.testing.assert_allclose(response[index], np.abs(expected), rtol=1e-9,
                                   atol=1e-12 * np.abs(expected).max())
        for name, local in mount_local_forces(config, expected, omega).items():
            np.testing.assert_allclose(document['mount_forces_local']['2'][name][index],
                                       np.abs(local), rtol=1e-9,
                                       atol=1e-12 * np.abs(local).max())


def test_torque_map_orders_are_the_torque_frf_times_the_map(
        capsys: pytest.CaptureFixture, tmp_path: Path) -> None:
    """A torque-only run-up is A_k(rpm) H(k W) T, A_k interpolated linearly in the map."""
    torque_map = tmp_path / 'map.csv'
    torque_map.write_text('rpm,1.5,3\n800,10,40\n1600,30,20\n', encoding='utf-8')
    document = run_json(capsys, 'runup', str(V6), '--rpm', '800:1600', '--step', '200',
                        '--orders', '1.5,3', '--torque-map', str(torque_map))
    amplitude = {'1.5': [10.0, 15.0, 20.0, 25.0, 30.0], '3': [40.0, 35.0, 30.0, 25.0, 20.0]}
    torque = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0])
    for key, order in (('1.5', 1.5), ('3', 3.0)):
        for index, speed in enumerate(document['rpm']):
            omega = 2.0 * np.pi * order * speed / 60.0
            expected = amplitude[key][index] * np.linalg.solve(dynamic_stiffness(V6, omega),
                                                               torque)
            np.testing.assert_allclose(document['response'][key][index], np.abs(expected),
                                       rtol=1e-9, atol=1e-12 * np.abs(expected).max())


def state_space_damped_frequencies(path: Path) -> np.ndarray:
    """Return the damped natural frequencies (Hz) from the 12x12 state matrix, ascending."""
    mass, stiffness, damping = reference_matrices(path)
    inverse = np.linalg.inv(mass)
    system = np.block([[np.zeros((6, 6)), np.eye(6)],
                       [-inverse @ stiffness, -inverse @ damping]])
    poles = np.linalg.eigvals(system)
    return np.sort(poles.imag[poles.imag > 0.0]) / (2.0 * np.pi)


@pytest.mark.parametrize('path, low, high, orders', [
    (INLINE4, 600.0, 6000.0, (2.0, 4.0)), (V6, 300.0, 3000.0, (1.0, 2.0, 3.0))],
    ids=['inline4', 'v6'])
def test_campbell_crossings_are_sixty_f_over_the_order(
        capsys: pytest.CaptureFixture, path: Path, low: float, high: float,
        orders: tuple[float, ...]) -> None:
    """Every crossing in the range, and only those, is at rpm = 60 f_d / k."""
    document = run_json(capsys, 'runup', str(path), '--rpm', f'{low:g}:{high:g}', '--step',
                        '50', '--orders', ','.join(f'{o:g}' for o in orders))
    frequencies = state_space_damped_frequencies(path)
    campbell = document['campbell']
    np.testing.assert_allclose(campbell['damped_frequencies_hz'], frequencies, rtol=1e-9)
    expected = sorted((order, mode + 1, 60.0 * f / order)
                      for order in orders for mode, f in enumerate(frequencies)
                      if low <= 60.0 * f / order <= high)
    assert expected
    found = sorted((c['order'], c['mode'], c['rpm']) for c in campbell['crossings'])
    assert [(o, m) for o, m, _ in found] == [(o, m) for o, m, _ in expected]
    np.testing.assert_allclose([r for _, _, r in found], [r for _, _, r in expected],
                               rtol=1e-9)


def hydraulic_variant(tmp_path: Path, name: str, torque_nm: float = 1.0,
                      gap_m: float | None = None, track: bool = True) -> Path:
    """Write the hydraulic example at a constant torque, its decouplers or track changed."""
    from mount_analysis.params import parameters_to_yaml

    params = load_parameters_file(HYDRAULIC)
    params['excitation.torque_amplitude'] = [torque_nm]
    for mount in ('m1', 'm2'):
        if gap_m is None or not track:
            params.pop(f'mounts.{mount}.decoupler_gap_m')
        else:
            params[f'mounts.{mount}.decoupler_gap_m'] = gap_m
        if not track:
            params.pop(f'mounts.{mount}.track')
    path = tmp_path / f'{name}.yaml'
    path.write_text(parameters_to_yaml(params), encoding='utf-8')
    return path


def order_2_response(capsys: pytest.CaptureFixture, path: Path) -> dict[str, Any]:
    """Return the run-up of order 2 over 600-3000 rpm in steps of 600."""
    return run_json(capsys, 'runup', str(path), '--rpm', '600:3000', '--step', '600',
                    '--orders', '2')


def test_frequency_dependent_mounts_use_their_exact_stiffness(
        capsys: pytest.CaptureFixture, tmp_path: Path) -> None:
    """
    The run-up of a constant torque follows the exact FRF of ``frf`` at the same w.

    Without decouplers the linear FRF; with them (as shipped) the FRF at that torque
    amplitude (``frf --torque-amplitude``: the harmonic balance of a unit-torque FRF).
    """
    low, high = 2.0 * 600.0 / 60.0, 2.0 * 3000.0 / 60.0
    for path, torque in ((hydraulic_variant(tmp_path, 'linear'), None), (HYDRAULIC, 1.0),
                         (hydraulic_variant(tmp_path, 'shake', 300.0, 5e-4), 300.0)):
        document = order_2_response(capsys, path)
        assert ('amplitude' in document) == (torque is not None)
        frf = run_json(capsys, 'frf', str(path), '--f-min', str(low), '--f-max', str(high),
                       '--points', '2', '--torque-amplitude', str(torque or 0.0))
        for index, response in ((0, document['response']['2'][0]),
                                (1, document['response']['2'][-1])):
            unit = np.asarray(frf['real'][index]) + 1j * np.asarray(frf['imag'][index])
            np.testing.assert_allclose(response, (torque or 1.0) * np.abs(unit), rtol=1e-9)
        if torque is not None:
            amplitudes = document['amplitude']['mount_amplitude_m']['2']['m1']
            expected = frf['amplitude']['mount_amplitude_m']['m1']
            np.testing.assert_allclose([amplitudes[0], amplitudes[-1]], expected, rtol=1e-9)


def test_amplitude_runup_is_linear_without_the_track_below_the_gap_and_with_it_far_above(
        capsys: pytest.CaptureFixture, tmp_path: Path) -> None:
    """
    At 1 mN m the decouplers take every compression: the linear run-up without the tracks.

    With a gap of 1e-14 m a unit torque drives the decouplers to 10^4 gaps and more, where
    N = 1 - 4 / (pi a) is within 1e-4 of 1: the linear run-up with the tracks (to 1e-3).
    The mount forces follow the same limits.
    """
    cases = (('tiny', 1e-3, 5e-4, 'no_track', 1e-9), ('far_above', 1.0, 1e-14, 'track', 1e-3))
    for name, torque, gap, reference, rtol in cases:
        balanced = order_2_response(capsys, hydraulic_variant(tmp_path, name, torque, gap))
        linear = order_2_response(capsys, hydraulic_variant(
            tmp_path, reference, torque, track=reference == 'track'))
        assert 'amplitude' in balanced and 'amplitude' not in linear
        np.testing.assert_allclose(balanced['response']['2'], linear['response']['2'],
                                   rtol=rtol, atol=0.0)
        for mount in ('m1', 'm3'):
            np.testing.assert_allclose(balanced['mount_forces_local']['2'][mount],
                                       linear['mount_forces_local']['2'][mount], rtol=rtol,
                                       atol=1e-12 * torque)
        amplitude = np.asarray(balanced['amplitude']['mount_amplitude_m']['2']['m1'])
        assert np.all(amplitude < gap) if name == 'tiny' else np.all(amplitude > 1e4 * gap)


def test_runup_text_and_plot(capsys: pytest.CaptureFixture, tmp_path: Path) -> None:
    """The example's run-up prints the peak mount forces and crossings and draws the figure."""
    plot = tmp_path / 'runup.png'
    assert cli.main(['runup', str(INLINE4), '--rpm', '600:6000', '--plot', str(plot)]) == 0
    out = capsys.readouterr().out
    assert 'Campbell crossings' in out and '2 / m1' in out and '4 / m4' in out
    assert plot.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


@pytest.mark.parametrize('argv, message', [
    (['--rpm', '6000:600'], '--rpm'),
    (['--rpm', '600:6000', '--step', '0'], '--step'),
    (['--rpm', '600:6000', '--orders', '2,2'], '--orders'),
    (['--rpm', '600:6000', '--orders', '1'], 'order 1'),
    (['--rpm', '100:6000'], 'covers 600-6600 rpm'),
    (['--rpm', '600:6000', '--torque-map', 'missing.csv'], 'cannot read'),
])
def test_runup_bad_input_is_one_error_line(capsys: pytest.CaptureFixture, argv: list[str],
                                           message: str) -> None:
    """Bad options exit with status 2 and one ``error:`` line saying what is wrong."""
    assert cli.main(['runup', str(INLINE4), *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'error:' in err[0] and message in err[0], err


def test_per_order_torque_amplitudes(capsys: pytest.CaptureFixture, tmp_path: Path) -> None:
    """One amplitude per order scales each order; a count that fits no order is one error."""
    text = V6.read_text(encoding='utf-8')
    good = tmp_path / 'per_order.yaml'
    good.write_text(text.replace('      torque_axis: [1.0, 0.0, 0.0]', '      torque_axis: [1.0, '
                                 '0.0, 0.0]\n      orders: [1.5, 3.0]\n      torque_amplitude: '
                                 '[10.0, 0.0]'), encoding='utf-8')
    document = run_json(capsys, 'runup', str(good), '--rpm', '800:1600', '--step', '400')
    unit = run_json(capsys, 'runup', str(V6), '--rpm', '800:1600', '--step', '400', '--orders',
                    '1.5')
    np.testing.assert_allclose(document['response']['1.5'],
                               10.0 * np.asarray(unit['response']['1.5']), rtol=1e-12)
    assert not np.any(document['response']['3'])
    bad = tmp_path / 'bad.yaml'
    bad.write_text(good.read_text(encoding='utf-8').replace('[10.0, 0.0]', '[1.0, 2.0, 3.0]'),
                   encoding='utf-8')
    assert cli.main(['runup', str(bad), '--rpm', '800:1600']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'excitation.torque_amplitude: 3 values for the 2 orders' in err[0]
