"""
Empty amplitude models change nothing, byte for byte, for every shipped config.

Each config is written twice, once as shipped without amplitude models (the hydraulic example's
decouplers taken out) and once with ``decoupler_gap_m: 0.0`` and ``payne: []`` set explicitly
on every mount; every command's output (exit status, stdout, stderr) and the report's text must
be the same bytes for the two.
"""

from __future__ import annotations

from pathlib import Path
import re

from mount_analysis.analysis import analyse
from mount_analysis.cli.main import main
from mount_analysis.output.report import render_markdown, report_blocks, report_documents
from mount_analysis.parameter_table import AMPLITUDE_MOUNT_FIELDS
from mount_analysis.params import load_configuration
from mount_analysis.params import load_parameters_file, parameters_to_yaml
import numpy as np
import pytest

CONFIG = Path(__file__).resolve().parents[1] / 'config'
SHIPPED = sorted(CONFIG.glob('*.yaml'))
POINTS = ['--points', '40']
COMMANDS = (
    ['modes', '--json'], ['modes'], ['tra', '--json'], ['tra'], ['matrices', '--json'],
    ['tra', '--over-band', '--json', *POINTS], ['tra', '--over-band', *POINTS],
    ['frf', '--json', *POINTS], ['frf', *POINTS],
    ['frf', '--json', *POINTS, '--torque-amplitude', '50'],
    ['tra', '--over-band', '--json', *POINTS, '--torque-amplitude', '50'],
    ['impulse', '--json', '--duration', '0.05'], ['static', '--json'],
    ['runup', '--json', '--rpm', '800:3000', '--step', '200', '--orders', '2'],
)
STAMP = re.compile(r'Generated \d{4}-\d\d-\d\d \d\d:\d\d UTC')


def write_variant(path: Path, directory: Path, empty: bool) -> Path:
    """Write ``path`` without amplitude models, or with empty ones on every mount."""
    params = {name: value for name, value in load_parameters_file(path).items()
              if not name.endswith(tuple(f'.{field}' for field in AMPLITUDE_MOUNT_FIELDS))}
    if params.get('excitation.torque_map'):  # relative to the shipped file
        params['excitation.torque_map'] = str(path.parent / params['excitation.torque_map'])
    if empty:
        for name in params['mount_names']:
            params[f'mounts.{name}.decoupler_gap_m'] = 0.0
            params[f'mounts.{name}.payne'] = []
    directory.mkdir()
    written = directory / path.name
    written.write_text(parameters_to_yaml(params), encoding='utf-8')
    return written


def outputs(capsys: pytest.CaptureFixture, path: Path) -> list[tuple[int, str, str]]:
    """Return (status, stdout, stderr) of every command, the file's directory masked."""
    results = []
    for command in COMMANDS:
        status = main([command[0], str(path), *command[1:]])
        captured = capsys.readouterr()
        results.append((status, *(text.replace(str(path.parent), '<dir>')
                                  for text in (captured.out, captured.err))))
    return results


def report_text(path: Path) -> str:
    """Return the report's Markdown (no figures drawn), its time stamp masked."""
    config = load_configuration(path)
    docs = report_documents(analyse(config), np.geomspace(1.0, 80.0, 40), 0.05, 1e-3)
    return STAMP.sub('Generated <stamp>', render_markdown(
        report_blocks(path.stem, path.name, config, docs)))


@pytest.mark.parametrize('path', SHIPPED, ids=lambda path: path.stem)
def test_empty_models_give_the_same_bytes(path, capsys, tmp_path):
    """Every command's output and the report's text are identical with empty models."""
    plain = write_variant(path, tmp_path / 'plain', empty=False)
    empty = write_variant(path, tmp_path / 'empty', empty=True)
    assert 'payne: []' in empty.read_text(encoding='utf-8')
    assert 'payne' not in plain.read_text(encoding='utf-8')
    plain_outputs, empty_outputs = outputs(capsys, plain), outputs(capsys, empty)
    assert [status for status, _, _ in plain_outputs] == [0] * len(COMMANDS)
    for command, first, second in zip(COMMANDS, plain_outputs, empty_outputs):
        assert first == second, command
    assert report_text(plain) == report_text(empty)
