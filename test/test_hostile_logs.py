"""Hostile (or just long or empty) logs for ``replay --check``: bounded memory, no false alarm."""

from __future__ import annotations

import json
import tracemalloc

from mount_analysis.cli import replay
from mount_analysis.logs.check import check
from mount_analysis.logs.reader import read_log
import pytest
from synthetic_log import write_node_log


def _check_peak_bytes(path, capsys) -> tuple[dict, int]:
    """Return ``replay FILE --check --json``'s check result and its peak allocation."""
    tracemalloc.start()
    try:
        code = replay.main([str(path), '--check', '--json', '--no-progress'])
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert code == 0
    return json.loads(capsys.readouterr().out)['check'], peak


def test_check_memory_does_not_grow_with_the_log(tmp_path, capsys):
    """The check held the whole log in memory (661 MB for 60k torque messages)."""
    short, long = tmp_path / 'short.mcap', tmp_path / 'long.mcap'
    write_node_log(short, 1000)
    write_node_log(long, 8000)
    short_result, short_peak = _check_peak_bytes(short, capsys)
    long_result, long_peak = _check_peak_bytes(long, capsys)
    assert short_result['ok'] and long_result['ok'], long_result['problems']
    assert long_result['compared'] == 8000 and long_result['max_relative_deviation'] == 0.0
    assert long_peak < 1.5 * short_peak, (short_peak, long_peak)


def test_check_still_finds_a_deviation(tmp_path):
    """The streaming check compares: a log of another model is a mismatch (exit 1)."""
    path = tmp_path / 'run.mcap'
    write_node_log(path, 300)
    log = read_log(path, topics=[])
    name = next(key for key in log.metadata if key.startswith('mount_analysis/model'))
    record = log.metadata[name]
    parameters = json.loads(record['parameters'])
    parameters['body.mass'] *= 1.01
    record['parameters'] = json.dumps(parameters)
    result = check(log)
    assert not result['ok'] and result['max_relative_deviation'] > 1e-6
    assert result['compared'] == 300


@pytest.mark.parametrize('json_output', [False, True])
def test_check_of_a_log_without_torque_has_nothing_to_check(tmp_path, capsys, json_output):
    """A log without torque messages printed MISMATCH and exited 1."""
    path = tmp_path / 'quiet.mcap'
    write_node_log(path, 0, with_torque=False)
    code = replay.main([str(path), '--check'] + (['--json'] if json_output else []))
    captured = capsys.readouterr()
    assert code == 0
    assert 'nothing to check' in captured.err and 'MISMATCH' not in captured.out
    if json_output:
        assert json.loads(captured.out)['check']['nothing_to_check'] is True
