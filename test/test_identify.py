"""
Model updating (identify): known perturbations recovered from the model's own frequencies.

The "measurements" are made by perturbing the parameters file by hand and solving its modes
with scipy's generalised eigensolvers, independently of the package's modal code.
"""

import json
import math
from pathlib import Path

from mount_analysis.design.variables import DesignError
from mount_analysis.design.identify import identify_document
from mount_analysis.design.measurements import load_shapes
from mount_analysis.params import configuration_from_parameters, load_parameters_file
import numpy as np
import pytest
import scipy.linalg

CONFIG_DIR = Path(__file__).resolve().parents[1] / 'config'
INERTIA = ['body.inertia[0]~10%', 'body.inertia[1]~10%', 'body.inertia[2]~10%']


@pytest.fixture
def flat() -> dict:
    """Return the hydraulic focalized engine's flat parameters."""
    return load_parameters_file(CONFIG_DIR / 'focalized_hydraulic.yaml')


def perturbed(flat: dict) -> dict:
    """Return the parameters with inertia +5/-3/+4 % and mount 1 inclined 33 instead of 30 deg."""
    params = {key: (list(value) if isinstance(value, list) else value)
              for key, value in flat.items()}
    params['body.inertia'][:3] = [1.65 * 1.05, 2.43 * 0.97, 2.54 * 1.04]
    params['mounts.m1.orientation_deg'] = [33.0, 0.0, 0.0]
    return params


def measured(params: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return undamped frequencies and shapes, the complex poles (sorted by |s|) and ratios."""
    matrices = configuration_from_parameters(params).system.matrices()
    eigenvalues, shapes = scipy.linalg.eigh(matrices.K, matrices.M)
    undamped = np.sqrt(eigenvalues) / (2 * math.pi)
    zero, eye = np.zeros((6, 6)), np.eye(6)
    poles = scipy.linalg.eigvals(np.block([[zero, eye], [-matrices.K, -matrices.C]]),
                                 np.block([[eye, zero], [zero, matrices.M]]))
    poles = poles[poles.imag > 0]
    poles = poles[np.argsort(np.abs(poles))]
    return undamped, shapes.T, poles, -poles.real / np.abs(poles)


def fitted(document: dict) -> dict:
    """Return {name: new value} of the fitted variables."""
    return {v['name']: v['new'] for v in document['variables']}


def test_recovers_inertia_and_angle_from_undamped_frequencies(flat: dict) -> None:
    """5 % inertia and a 3 degree angle, back within 1e-4 relative."""
    frequencies, _, _, _ = measured(perturbed(flat))
    nominal = configuration_from_parameters(flat)
    document = identify_document(nominal, INERTIA + ['mounts.m1.orientation_deg[0]=25:35'],
                                 list(frequencies))
    values = fitted(document)
    assert values['body.inertia[0]'] == pytest.approx(1.65 * 1.05, rel=1e-4)
    assert values['body.inertia[1]'] == pytest.approx(2.43 * 0.97, rel=1e-4)
    assert values['body.inertia[2]'] == pytest.approx(2.54 * 1.04, rel=1e-4)
    assert values['mounts.m1.orientation_deg[0]'] == pytest.approx(33.0, rel=1e-4)
    assert document['success'] is True
    assert document['before']['max_frequency_error_percent'] > 1.0
    assert document['after']['max_frequency_error_percent'] < 1e-3
    assert document['frequencies'] == 'undamped'
    assert document['pairing']['method'] == 'order'
    assert document['time_s'] < 1.0
    json.dumps(document, allow_nan=False)


def test_recovers_scales_from_damped_frequencies_and_damping(flat: dict) -> None:
    """Stiffness and damping scales of one mount from damped frequencies and damping ratios."""
    truth = dict(flat)
    truth['mounts.m3.stiffness'] = [1.08 * v for v in flat['mounts.m3.stiffness']]
    truth['mounts.m1.damping'] = [0.9 * v for v in flat['mounts.m1.damping']]
    _, _, poles, zeta = measured(truth)
    nominal = configuration_from_parameters(flat)
    document = identify_document(
        nominal, ['mounts.m3.stiffness_scale=0.8:1.2', 'mounts.m1.damping_scale=0.5:1.5'],
        list(poles.imag / (2 * math.pi)), list(zeta))
    values = fitted(document)
    assert document['frequencies'] == 'damped'
    assert values['mounts.m3.stiffness_scale'] == pytest.approx(1.08, rel=1e-4)
    assert values['mounts.m1.damping_scale'] == pytest.approx(0.9, rel=1e-4)
    new = document['parameters']
    assert new['mounts.m3.stiffness'] == pytest.approx(truth['mounts.m3.stiffness'], rel=1e-4)


def test_missing_measurements_are_skipped(flat: dict) -> None:
    """A blank (like Table 2's fifth mode) leaves that mode out of the fit."""
    frequencies, _, _, _ = measured(perturbed(flat))
    given = [f'{f:.12g}' for f in frequencies]
    given[3] = '-'
    nominal = configuration_from_parameters(flat)
    document = identify_document(nominal, INERTIA + ['mounts.m1.orientation_deg[0]=25:35'],
                                 given)
    assert document['measured']['frequency_hz'][3] is None
    assert document['after']['frequency_error_hz'][3] is None
    paired = document['after']['paired_frequency_hz']
    assert paired[3] == pytest.approx(frequencies[3], rel=1e-4)
    assert fitted(document)['body.inertia[0]'] == pytest.approx(1.65 * 1.05, rel=1e-4)


def test_a_variable_the_measurements_miss_is_flagged(flat: dict) -> None:
    """Without the yaw mode (the fifth here) Izz is reported as poorly determined."""
    frequencies, _, _, _ = measured(perturbed(flat))
    given = [f'{f:.12g}' for f in frequencies]
    given[4] = 'nan'
    nominal = configuration_from_parameters(flat)
    document = identify_document(nominal, INERTIA + ['mounts.m1.orientation_deg[0]=25:35'],
                                 given)
    flags = {v['name']: v['poorly_determined'] for v in document['variables']}
    assert flags == {'body.inertia[0]': False, 'body.inertia[1]': False,
                     'body.inertia[2]': True, 'mounts.m1.orientation_deg[0]': False}
    assert 'hardly depend on body.inertia[2]' in document['message']


def test_pairing_by_shape(flat: dict, tmp_path: Path) -> None:
    """Measured modes listed out of order are paired with their own model modes by shape."""
    truth = perturbed(flat)
    frequencies, shapes, _, _ = measured(truth)
    order = [3, 0, 5, 1, 2, 4]
    path = tmp_path / 'shapes.json'
    rows = [list(shapes[k]) for k in order]
    rows[5] = None                                  # one without a shape: takes the rest
    path.write_text(json.dumps({'shapes': rows}))
    nominal = configuration_from_parameters(flat)
    document = identify_document(nominal, INERTIA + ['mounts.m1.orientation_deg[0]=25:35'],
                                 [frequencies[k] for k in order],
                                 measured_shapes=load_shapes(str(path), 6))
    pairs = document['pairing']['pairs']
    assert document['pairing']['method'] == 'shape'
    assert [p['mode'] for p in pairs] == order
    assert all(p['alignment_after'] > 0.999 for p in pairs[:5])
    assert pairs[5]['alignment_after'] is None
    assert fitted(document)['mounts.m1.orientation_deg[0]'] == pytest.approx(33.0, rel=1e-4)


@pytest.mark.parametrize('hz, zeta, words', [
    (['4', '5', '6', '7', '8', '9', '10'], None, 'at most 6'),
    (['4', 'abc'], None, 'not a number'),
    (['4', '0'], None, 'out of range'),
    (['-', 'nan'], None, 'at least one'),
    (['4', '5'], ['0.1'], 'needs 2 values'),
])
def test_bad_measurements(flat: dict, hz: list, zeta, words: str) -> None:
    """Unusable measurements are DesignError (a ValueError) naming the option."""
    nominal = configuration_from_parameters(flat)
    with pytest.raises(DesignError, match=words):
        identify_document(nominal, INERTIA, hz, zeta)


def test_damping_ratios_need_the_damped_model(flat: dict) -> None:
    """Measured damping ratios with --frequencies undamped is refused."""
    nominal = configuration_from_parameters(flat)
    with pytest.raises(DesignError, match='damped model'):
        identify_document(nominal, INERTIA, ['25'], ['0.05'], frequencies='undamped')
    with pytest.raises(DesignError, match='at least one variable'):
        identify_document(nominal, [], ['25'])


V6 = CONFIG_DIR / 'v6_diesel.yaml'


@pytest.mark.skipif(not V6.is_file(), reason='config/v6_diesel.yaml not there yet')
def test_v6_table_2_measurements() -> None:
    """The paper's Table 2: inertia within 5 %, angles phi within 12 %; the fit improves."""
    config = configuration_from_parameters(load_parameters_file(V6))
    specs = [f'body.inertia[{i}]~5%' for i in range(3)] + [
        f'mounts.{name}.orientation_deg[1]~12%' for name in config.system.mount_names]
    for kind in ('undamped', 'damped'):
        document = identify_document(config, specs,
                                     ['4.17', '5.66', '6.47', '8.76', '-', '12.47'], None, kind)
        before, after = document['before'], document['after']
        assert after['rms_frequency_error_percent'] < before['rms_frequency_error_percent']
        assert all(v['low'] <= v['new'] <= v['high'] for v in document['variables'])
        assert document['time_s'] < 2.0
    # Table 2's damped column is Im(lambda) / 2 pi: 4.43 ... 12.49 Hz with nominal values.
    assert before['frequency_hz'][5] == pytest.approx(12.49, rel=0.01)


def test_cli_identify(flat: dict, tmp_path: Path, capsys) -> None:
    """``identify`` prints the fit, writes --out, and --json is the document."""
    from mount_analysis.cli.main import main

    frequencies, _, _, _ = measured(perturbed(flat))
    given = [f'{f:.12g}' for f in frequencies]
    given[3] = '-'
    out = tmp_path / 'fitted.yaml'
    args = ['identify', str(CONFIG_DIR / 'focalized_hydraulic.yaml'), '--measured-hz', *given,
            '--vary', *INERTIA, 'mounts.m1.orientation_deg[0]=25:35']
    assert main(args + ['--out', str(out)]) == 0
    text = capsys.readouterr().out
    assert 'rms frequency error' in text and 'pairing by order' in text
    fitted_params = load_parameters_file(out)
    assert fitted_params['mounts.m1.orientation_deg'][0] == pytest.approx(33.0, rel=1e-4)
    assert out.read_text().startswith('# Made by mount-analysis identify from')
    assert main(args + ['--json']) == 0
    document = json.loads(capsys.readouterr().out)
    assert document['schema'] == 'mount_analysis/identify/1'
    assert document['measured']['frequency_hz'][3] is None


@pytest.mark.parametrize('extra, words', [
    (['--measured-hz', '25', 'x', '--vary', 'body.mass~5%'], 'not a number'),
    (['--measured-hz', '25', '--vary', 'body.mass=60:50'], 'LOW'),
    (['--measured-hz', '25', '--measured-zeta', '0.1', '0.2', '--vary', 'body.mass~5%'],
     'needs 1 values'),
    (['--measured-hz', '25', '--vary', 'body.mass~5%', '--shapes', '/nonexistent.json'],
     'cannot read measured shapes'),
])
def test_cli_identify_bad_input_is_one_line(capsys, extra: list, words: str) -> None:
    """Bad measurements or variables: exit status 2 and one line on stderr."""
    from mount_analysis.cli.main import main

    assert main(['identify', str(CONFIG_DIR / 'focalized.yaml'), *extra]) == 2
    error = capsys.readouterr().err
    assert error.count('\n') == 1 and words in error
