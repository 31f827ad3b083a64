"""Where a recording may be created (mount_analysis.logs.target), without ROS."""

from __future__ import annotations

import fcntl
import os
from pathlib import Path
import threading

from mount_analysis.logs.target import create_recording_file
from mount_analysis.logs.writer import RecordingError
import pytest


def _create(path: str, root: Path) -> Path:
    name, stream = create_recording_file(path, str(root))
    stream.close()
    return Path(name)


def test_a_directory_path_gets_time_stamped_files_and_missing_directories(tmp_path):
    first = _create('runs/today/', tmp_path)
    second = _create('runs/today', tmp_path)
    assert first.parent == second.parent == tmp_path / 'runs' / 'today'
    assert first.name.startswith('mount_analysis_') and first.suffix == '.mcap'
    assert second != first and second.suffix == '.mcap'
    assert _create('', tmp_path).parent == tmp_path


def test_a_file_path_gets_mcap_appended_and_never_overwrites(tmp_path):
    existing = tmp_path / 'run.mcap'
    existing.write_text('keep me')
    assert _create('run', tmp_path) == tmp_path / 'run_2.mcap'
    assert _create('run.mcap', tmp_path) == tmp_path / 'run_3.mcap'
    assert _create(str(tmp_path / 'run'), tmp_path) == tmp_path / 'run_4.mcap'
    assert existing.read_text() == 'keep me'


@pytest.mark.parametrize('path', ['../outside.mcap', 'a/../../outside.mcap', '/etc/x.mcap'])
def test_a_path_leaving_the_directory_is_refused(tmp_path, path):
    root = tmp_path / 'root'
    with pytest.raises(RecordingError, match="'..' is not allowed|outside record.directory"):
        _create(path, root)
    assert not (tmp_path / 'outside.mcap').exists()


def test_no_symbolic_link_is_followed(tmp_path):
    root, victim = tmp_path / 'root', tmp_path / 'victim.mcap'
    root.mkdir()
    victim.write_text('precious')
    (root / 'link.mcap').symlink_to(victim)
    (root / 'linked_dir').symlink_to(tmp_path)
    for path in ('link.mcap', 'linked_dir/victim.mcap', 'linked_dir/'):
        with pytest.raises(RecordingError, match='symbolic link'):
            _create(path, root)
    assert victim.read_text() == 'precious'


def test_a_fifo_is_refused_without_blocking(tmp_path):
    os.mkfifo(tmp_path / 'pipe.mcap')
    outcome = []
    worker = threading.Thread(target=lambda: outcome.append(_attempt('pipe.mcap', tmp_path)),
                              daemon=True)
    worker.start()
    worker.join(5.0)
    assert not worker.is_alive(), 'creating the recording blocked on a FIFO'
    assert 'not a regular file' in outcome[0]


def _attempt(path: str, root: Path) -> str:
    try:
        return str(_create(path, root))
    except RecordingError as error:
        return str(error.strerror)


def test_the_new_file_is_locked_and_exclusive(tmp_path):
    name, stream = create_recording_file('locked.mcap', str(tmp_path))
    try:
        with open(name, 'rb') as other:
            with pytest.raises(OSError):
                fcntl.flock(other.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        assert _create('locked.mcap', tmp_path) == tmp_path / 'locked_2.mcap'
    finally:
        stream.close()
