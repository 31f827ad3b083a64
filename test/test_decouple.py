"""
Design synthesis (decouple) on the paper's focalized engine (section 3.4, Table 4).

The reference answers are derived by hand: a mount pair inclined by theta with rates k_a along
its compression axis and k_c across it is focalized at z = -|y| (k_a - k_c) s c / (k_c c^2 +
k_a s^2) (s = sin theta, c = cos theta); the same formula with the damper rates gives the
damper line of the non-proportional design (Eq. 30b).
"""

import json
import math
from pathlib import Path

from mount_analysis.design.decouple import apply_result, decouple_document, result_yaml, solve
from mount_analysis.design.decouple import tra_conditions
from mount_analysis.design.variables import DesignError
from mount_analysis.params import configuration_from_parameters, load_configuration
from mount_analysis.params import load_parameters_file, parameters_from_yaml
from mount_analysis.tra import eigen_residual, tra_direction
import numpy as np
import pytest

CONFIG_DIR = Path(__file__).resolve().parents[1] / 'config'
MOUNTS = ('m1', 'm2', 'm3', 'm4')
# Designs the synthesis evaluates on these examples: 21 (tied heights), 247 and 334 (dampers).
# The bound, not a wall-clock limit, says it stays cheap (a timed assertion fails under load).
MAX_EVALUATIONS = 1000
SIN, COS = math.sin(math.radians(30.0)), math.cos(math.radians(30.0))
TIED_Z = ['mounts.m1.position[2]=-0.15:-0.05'] + [
    f'mounts.{m}.position[2]=mounts.m1.position[2]' for m in MOUNTS[1:]]
DAMPERS = ['mounts.m1.damper_position[1]=-0.3:0', 'mounts.m1.damper_position[2]=-0.3:0',
           'mounts.m2.damper_position[2]=-0.3:0',
           'mounts.m2.damper_position[1]=-mounts.m1.damper_position[1]']


def assert_effort_is_bounded(document: dict) -> None:
    """Check the synthesis's effort by its evaluation count, not by a clock."""
    assert document['time_s'] >= 0.0
    assert 0 < document['evaluations'] <= MAX_EVALUATIONS


def line_slope(along: float, across: float) -> float:
    """Return z/y of the focal line of a 30-degree pair with rates along/across its axis."""
    return (along - across) * SIN * COS / (across * COS ** 2 + along * SIN ** 2)


@pytest.fixture
def lowered():
    """Return config/focalized.yaml with all four mounts 20 mm higher (z = -0.074)."""
    flat = load_parameters_file(CONFIG_DIR / 'focalized.yaml')
    for mount in MOUNTS:
        flat[f'mounts.{mount}.position'][2] = -0.074
    return configuration_from_parameters(flat)


@pytest.fixture
def hydraulic():
    """Return config/focalized_hydraulic.yaml."""
    return load_configuration(CONFIG_DIR / 'focalized_hydraulic.yaml')


def test_condition_vectors_match_the_residual_sines(hydraulic) -> None:
    """The vector form's norms are tra.eigen_residual's sines (an independent formula)."""
    matrices = hydraulic.system.design().matrices()
    residuals = tra_conditions(matrices, True).residuals[0]
    direction = tra_direction(matrices.M, matrices.T)
    assert residuals[0] == pytest.approx(eigen_residual(matrices.M, matrices.K, direction)[0])
    assert residuals[1] == pytest.approx(eigen_residual(matrices.M, matrices.C, direction)[0])


def test_tied_heights_return_the_focalization_height(lowered) -> None:
    """Four tied z positions: the exact focal height -0.0935 m (Table 4 rounds to -94 mm)."""
    document = decouple_document(lowered, TIED_Z)
    expected = -0.198 * line_slope(840000.0, 336000.0)
    assert expected == pytest.approx(-0.0935, abs=5e-5)
    assert document['success'] is True
    new = document['variables'][0]['new']
    assert new == pytest.approx(expected, abs=1e-6)
    params = document['parameters']
    assert {params[f'mounts.{m}.position'][2] for m in MOUNTS} == {new}
    assert document['after']['tra']['stiffness_residual'] < 1e-4
    assert document['after']['tra']['decoupled'] is True
    assert document['before']['tra']['decoupled'] is False
    assert_effort_is_bounded(document)


def test_hydraulic_dampers_decouple_both_conditions(hydraulic) -> None:
    """m1/m2 damper positions: both residuals below tolerance, FRF coupling down 10x."""
    document = decouple_document(hydraulic, DAMPERS)
    assert document['success'] is True
    after, before = document['after'], document['before']
    assert after['tra']['stiffness_residual'] < 0.01
    assert after['tra']['damping_residual'] < 0.01
    assert before['tra']['damping_residual'] > 0.5
    assert after['frf_coupling_ratio'] < 0.1 * before['frf_coupling_ratio']
    y1, z1 = document['parameters']['mounts.m1.damper_position'][1:]
    y2, z2 = document['parameters']['mounts.m2.damper_position'][1:]
    assert y2 == -y1
    # On the dampers' focal line (c_a = 3000, c_c = 120), within the margin left.
    assert z1 / y1 == pytest.approx(line_slope(3000.0, 120.0), rel=0.01)
    assert z2 == pytest.approx(z1, abs=1e-6)
    # No larger a change than the paper's own C_N design (y = -0.101, z = -0.150), which
    # also decouples: the smallest change is the point of the line nearest (-0.198, -0.094).
    ours = math.hypot(y1 + 0.198, z1 + 0.094)
    assert ours <= math.hypot(-0.101 + 0.198, -0.150 + 0.094)
    changed = document['changed_parameters']
    assert set(changed) == {'mounts.m1.damper_position', 'mounts.m2.damper_position'}
    assert changed['mounts.m1.damper_position']['old'] == []
    assert_effort_is_bounded(document)


def test_default_variables_for_the_hydraulic_engine(hydraulic) -> None:
    """Without variables: the dampers of the two high-damped mounts, decoupled."""
    document = decouple_document(hydraulic, [])
    names = {v['name'] for v in document['variables']}
    assert names == {f'mounts.{m}.damper_position[{i}]' for m in ('m1', 'm2') for i in (1, 2)}
    assert document['success'] is True
    assert_effort_is_bounded(document)


def test_infeasible_request_reports_the_best_residual(lowered) -> None:
    """Heights in [-0.03, -0.02] cannot focalize: success false, best residual, no exception."""
    specs = ['mounts.m1.position[2]=-0.03:-0.02'] + TIED_Z[1:]
    document = decouple_document(lowered, specs)
    assert document['success'] is False
    assert 'not decoupled' in document['message']
    grid = np.linspace(-0.03, -0.02, 201)
    brute = []
    for z in grid:
        flat = dict(document['parameters'])
        for mount in MOUNTS:
            flat[f'mounts.{mount}.position'] = [flat[f'mounts.{mount}.position'][0],
                                                flat[f'mounts.{mount}.position'][1], z]
        matrices = configuration_from_parameters(flat).system.design().matrices()
        brute.append(tra_conditions(matrices, True).residuals[0].max())
    best = max(document['residual_after'].values())
    assert best == pytest.approx(min(brute), rel=1e-3)
    assert document['variables'][0]['new'] == pytest.approx(-0.03, abs=1e-6)
    assert apply_result(document) == {}


def test_already_decoupled_changes_nothing() -> None:
    """The paper's decoupled design needs no change."""
    config = load_configuration(CONFIG_DIR / 'focalized_decoupled.yaml')
    document = decouple_document(config, DAMPERS[:2])
    assert document['success'] is True
    assert document['changed_parameters'] == {}
    assert document['method'].startswith('none')


def test_apply_result_and_out_file_decouple(hydraulic, tmp_path: Path) -> None:
    """The parameter changes and the --out file both give the decoupled design."""
    document = decouple_document(hydraulic, DAMPERS, source='focalized_hydraulic.yaml')
    json.dumps(document, allow_nan=False)
    flat = load_parameters_file(CONFIG_DIR / 'focalized_hydraulic.yaml')
    flat.update(apply_result(document))
    matrices = configuration_from_parameters(flat).system.design().matrices()
    assert np.all(tra_conditions(matrices, True).residuals < 0.01)
    text = result_yaml(document)
    assert text.startswith('# Made by mount-analysis decouple from focalized_hydraulic.yaml')
    reread = configuration_from_parameters(parameters_from_yaml(text))
    again = reread.system.design().matrices()
    assert np.array_equal(again.C, matrices.C)


def test_batched_and_scipy_jacobians_agree(hydraulic) -> None:
    """The batched central differences find the same design as scipy's 2-point ones."""
    batched = solve(hydraulic, DAMPERS)
    plain = solve(hydraulic, DAMPERS, batched=False)
    assert batched.success and plain.success
    assert batched.values == pytest.approx(plain.values, abs=1e-4)
    assert batched.calls < plain.calls


def test_bad_variables_raise_value_errors(hydraulic) -> None:
    """Unknown names and reversed bounds are DesignError (a ValueError), before any solve."""
    with pytest.raises(DesignError, match='no mount named'):
        decouple_document(hydraulic, ['mounts.m5.position[2]=-0.1:0'])
    with pytest.raises(ValueError, match='LOW'):
        decouple_document(hydraulic, ['mounts.m1.position[2]=0:-0.1'])


def test_cli_decouple_writes_a_loadable_design(tmp_path: Path, capsys) -> None:
    """``decouple --out`` writes a file that loads as decoupled; --json is the document."""
    from mount_analysis.cli.main import main

    out = tmp_path / 'new.yaml'
    args = ['decouple', str(CONFIG_DIR / 'focalized_hydraulic.yaml'), '--vary', *DAMPERS[:3],
            '--tie', DAMPERS[3], '--out', str(out)]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert 'decoupled: stiffness residual' in text and f'wrote {out}' in text
    config = load_configuration(out)
    matrices = config.system.design().matrices()
    assert np.all(tra_conditions(matrices, True).residuals < 0.01)
    assert main(args[:-2] + ['--json']) == 0
    document = json.loads(capsys.readouterr().out)
    assert document['schema'] == 'mount_analysis/decouple/1'
    assert document['success'] is True


def test_cli_decouple_infeasible_exits_1(tmp_path: Path, capsys) -> None:
    """Not decoupled: exit status 1, the best design reported, no --out file."""
    from mount_analysis.cli.main import main

    out = tmp_path / 'new.yaml'
    args = ['decouple', str(CONFIG_DIR / 'focalized_hydraulic.yaml'),
            '--vary', 'mounts.m1.damper_position[2]=0:0.01', '--out', str(out)]
    assert main(args) == 1
    assert 'not decoupled' in capsys.readouterr().out
    assert not out.exists()


@pytest.mark.parametrize('extra, words', [
    (['--vary', 'mounts.m9.position[2]=0:1'], "no mount named 'm9'"),
    (['--vary', 'mounts.m1.position[2]=0:-1'], 'LOW'),
    (['--vary', 'mounts.m1.position[2]~0.1',
      '--tie', 'mounts.m2.position[2]=mounts.m2.position[2]'], 'itself'),
    (['--vary', 'mounts.m1.position[2]~0.1', '--tie', 'mounts.m2.position[2]=-foo'],
     'not a design variable'),
    (['--vary', 'mounts.m2.position[2]=mounts.m1.position[2]'], 'give it with --tie'),
    (['--tie', 'mounts.m2.position[2]=mounts.m1.position[2]'], 'needs --vary'),
])
def test_cli_decouple_bad_input_is_one_line(capsys, extra: list, words: str) -> None:
    """Bad variables: exit status 2 and one line on stderr."""
    from mount_analysis.cli.main import main

    assert main(['decouple', str(CONFIG_DIR / 'focalized.yaml'), *extra]) == 2
    error = capsys.readouterr().err
    assert error.count('\n') == 1 and words in error


def test_default_variables_for_equally_damped_mounts(lowered) -> None:
    """Equal dampers that follow their springs: the defaults move only the springs' z."""
    document = decouple_document(lowered, [])
    names = [v['name'] for v in document['variables']]
    assert names == [f'mounts.{m}.position[2]' for m in MOUNTS]
    assert document['success'] is True
    expected = -0.198 * line_slope(840000.0, 336000.0)
    assert [v['new'] for v in document['variables']] == pytest.approx([expected] * 4, abs=1e-6)
