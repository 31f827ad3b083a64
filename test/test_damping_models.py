"""
The damping-model table is the one place a damping model is declared.

A dummy model added in-process (C_i twice the mount dampers' C_i: non-proportional) is used by
the model, the TRA status, decouple, the tables and the report without any other change; the
same entry declared proportional is treated as proportional everywhere.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from mount_analysis import damping_models
from mount_analysis.analysis import analyse
from mount_analysis.damping_models import DampingModel, lookup_damping_model
from mount_analysis.design.decouple import decouple_document, default_variable_specs
from mount_analysis.documents import tra_document
from mount_analysis.output import tables
from mount_analysis.output.report import write_report
from mount_analysis.parameter_table import GLOBAL_PARAMETERS
from mount_analysis.params import load_configuration
from mount_analysis.tra import eigen_residual, tra_direction
import numpy as np
import pytest

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'focalized_hydraulic.yaml'
DAMPERS = ['mounts.m1.damper_position[1]=-0.3:0', 'mounts.m1.damper_position[2]=-0.3:0',
           'mounts.m2.damper_position[2]=-0.3:0',
           'mounts.m2.damper_position[1]=-mounts.m1.damper_position[1]']
NOT_NEEDED = 'not needed (proportional)'


def dummy_model(proportional: bool) -> DampingModel:
    """Return a model whose C_i are twice the mount dampers' (non-proportional in general)."""
    return DampingModel('twice_mount', proportional=proportional, from_mount_dampers=True,
                        mount_damping=lambda design: 2.0 * design.mount_damper_matrices(),
                        body_damping=None, parameter_help='twice_mount (2 c)',
                        describe=lambda rayleigh: 'twice the mount dampers (non-proportional)')


@pytest.fixture
def config_with(monkeypatch):
    """Return a function registering the dummy model and giving the hydraulic engine with it."""
    def configure(proportional: bool):
        model = dummy_model(proportional)
        monkeypatch.setitem(damping_models.DAMPING_MODELS, model.name, model)
        config = load_configuration(CONFIG)
        return replace(config, system=replace(config.system, damping_model=model.name))

    return configure


def damping_row(table: tables.Table) -> list[str]:
    """Return the row of Eq. (30b) of a TRA table."""
    return next(row for row in table.rows if row[0].startswith('damping residual'))


def test_a_new_non_proportional_model_is_served_everywhere(config_with, tmp_path) -> None:
    """C is built from the entry; Eq. (30b) is checked by tra_status, decouple and the report."""
    config = config_with(proportional=False)
    mount_config = load_configuration(CONFIG)
    design, reference = config.system.design(), mount_config.system.design()
    matrices = design.matrices()
    np.testing.assert_allclose(matrices.C, 2.0 * reference.matrices().C)
    np.testing.assert_allclose(design.mount_damping_matrices().sum(axis=1), matrices.C)
    analysis = analyse(config)
    direction = tra_direction(matrices.M, matrices.T)
    expected = eigen_residual(matrices.M, matrices.C, direction)[0]
    assert expected > 0.5
    assert analysis.tra.damping_residual[0] == pytest.approx(expected)
    assert not analysis.tra.decoupled[0]
    assert any('damper_position' in spec for spec in default_variable_specs(config))
    document = decouple_document(config, DAMPERS)
    assert document['before']['tra']['damping_residual'] > 0.5
    assert document['after']['tra']['damping_residual'] < 0.01
    assert document['success'] is True
    status = tra_document(analysis)
    assert damping_row(tables.tra_table(status))[2].endswith('FAILS')
    files = write_report(config, str(CONFIG), tmp_path, np.linspace(1.0, 50.0, 50),
                         duration=0.05)
    text = files.markdown.read_text(encoding='utf-8')
    assert 'twice the mount dampers (non-proportional)' in text
    assert 'not needed: proportional' not in text


def test_the_same_entry_declared_proportional_is_treated_as_proportional(config_with) -> None:
    """Flip the one flag: Eq. (30b) is checked nowhere (tra_status, decouple, tables)."""
    config = config_with(proportional=True)
    analysis = analyse(config)
    assert analysis.tra.damping_residual[0] == 0.0
    assert not any('damper_position' in spec for spec in default_variable_specs(config))
    assert damping_row(tables.tra_table(tra_document(analysis)))[2].endswith(NOT_NEEDED)


def test_the_parameter_table_lists_the_models() -> None:
    """damping.model accepts exactly the table's names and describes each of them."""
    spec = next(spec for spec in GLOBAL_PARAMETERS if spec.name == 'damping.model')
    assert tuple(spec.choices) == tuple(damping_models.DAMPING_MODELS)
    for model in damping_models.DAMPING_MODELS.values():
        assert model.parameter_help in spec.description


def test_an_unknown_model_is_a_clear_error() -> None:
    """A name outside the table names the known ones."""
    with pytest.raises(ValueError, match='expected one of mount, rayleigh, none'):
        lookup_damping_model('viscous')
