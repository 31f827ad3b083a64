"""
Where a recording may be written, and creating its file safely; no ROS.

The node's ``record.path`` can be set by anyone on the ROS graph, and the node writes as
whoever started it.  :func:`create_recording_file` therefore only ever *creates* a new regular
file, and only under one directory chosen at start-up (``record.directory``):

- the path is taken relative to that directory; an absolute path must lie inside it, and a
  ``..`` component is refused;
- the directories below it are walked one by one with ``O_DIRECTORY | O_NOFOLLOW`` (missing
  ones are created), so no symbolic link, already there or swapped in meanwhile, can lead
  out of it;
- a path ending in ``/`` or naming an existing directory gets a new time-stamped
  ``mount_analysis_YYYYmmdd_HHMMSS.mcap`` (local time) in it; any other path gets ``.mcap``
  appended when it does not end in it;
- the file is created with ``O_CREAT | O_EXCL | O_NOFOLLOW``: an existing file is never
  overwritten (the next free ``NAME_2.mcap``, ``NAME_3.mcap``, ... is used), a symbolic link,
  FIFO, socket or device under the name is refused without being opened (so without
  blocking), and two writers can never share a file; an exclusive advisory lock
  (``flock``) is held on it as well, for tools that honour it.

Every refusal is a :class:`~mount_analysis.logs.writer.RecordingError` that says why.
"""

from __future__ import annotations

import contextlib
import datetime
import errno
import fcntl
import os
import stat
from typing import BinaryIO, Iterator

from mount_analysis.logs.writer import RecordingError

SUFFIX = '.mcap'
MAX_NUMBERED = 10000
FILE_MODE = 0o644
DIRECTORY_MODE = 0o755
_DIRECTORY_FLAGS = os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW | os.O_CLOEXEC
_FILE_FLAGS = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC


def _refused(path: str, reason: str, code: int = errno.EPERM) -> RecordingError:
    return RecordingError(code, f'cannot record to {path}: {reason}', path)


def recording_root(directory: str) -> str:
    """
    Return the absolute, symlink-free form of ``record.directory`` (``~`` expanded).

    Parameters
    ----------
    directory : str
        The configured directory; empty means the working directory.

    Returns
    -------
    str

    """
    return os.path.realpath(os.path.expanduser(directory or os.getcwd()))


def relative_parts(path: str, root: str) -> tuple[list[str], bool]:
    """
    Return the components of ``path`` below ``root`` and whether it names a directory.

    Parameters
    ----------
    path : str
        ``record.path``: relative to ``root``, or absolute inside it; empty is ``root``.
    root : str
        From :func:`recording_root`.

    Returns
    -------
    tuple of (list of str, bool)
        The components (no ``.``, no empty ones), and True when the path ends in ``/``.

    Raises
    ------
    RecordingError
        For a ``..`` component or an absolute path outside ``root``.

    """
    expanded = os.path.expanduser(path)
    parts = expanded.split(os.sep)
    if '..' in parts:
        raise _refused(path, "'..' is not allowed in record.path")
    trailing = expanded.endswith(os.sep) or not expanded
    if os.path.isabs(expanded):
        normal = os.path.normpath(expanded)
        for base in dict.fromkeys([root, os.path.normpath(os.path.abspath(root))]):
            if normal == base or normal.startswith(base.rstrip(os.sep) + os.sep):
                rest = [p for p in normal[len(base):].split(os.sep) if p not in ('', '.')]
                return rest, trailing or not rest
        raise _refused(path, f'it is outside record.directory {root} (set record.directory '
                             'at start-up to record elsewhere)')
    rest = [p for p in parts if p not in ('', '.')]
    return rest, trailing or not rest


def check_record_path(path: str, directory: str) -> None:
    """
    Refuse a ``record.path`` that does not stay under ``record.directory`` (no file access).

    Raises
    ------
    RecordingError
        As :func:`relative_parts` does.

    """
    relative_parts(path, recording_root(directory))


def _open_directories(root: str, parts: list[str]) -> int:
    """Open ``root/parts...`` without following links, creating what is missing; return fd."""
    os.makedirs(root, DIRECTORY_MODE, exist_ok=True)
    descriptor = os.open(root, _DIRECTORY_FLAGS)
    try:
        for part in parts:
            try:
                os.mkdir(part, DIRECTORY_MODE, dir_fd=descriptor)
            except FileExistsError:
                pass
            try:
                inner = os.open(part, _DIRECTORY_FLAGS, dir_fd=descriptor)
            except OSError:
                if _is_link(part, descriptor):
                    raise _refused(os.path.join(root, *parts),
                                   f'{part} is a symbolic link', errno.ELOOP) from None
                raise
            os.close(descriptor)
            descriptor = inner
    except BaseException:
        os.close(descriptor)
        raise
    return descriptor


def _is_link(name: str, directory: int) -> bool:
    try:
        return stat.S_ISLNK(os.stat(name, dir_fd=directory, follow_symlinks=False).st_mode)
    except OSError:
        return False


def _is_directory(name: str, directory: int) -> bool:
    try:
        return stat.S_ISDIR(os.stat(name, dir_fd=directory, follow_symlinks=False).st_mode)
    except FileNotFoundError:
        return False


def _candidates(name: str | None) -> list[str]:
    """Return the file names to try, in order, for a named file or a time-stamped one."""
    if name is None:
        stem = datetime.datetime.now().strftime('mount_analysis_%Y%m%d_%H%M%S')
    else:
        stem = name[:-len(SUFFIX)] if name.endswith(SUFFIX) else name
    return [f'{stem}{SUFFIX}'] + [f'{stem}_{n}{SUFFIX}' for n in range(2, MAX_NUMBERED)]


def _create(name: str, directory: int, shown: str) -> int | None:
    """Create ``name`` exclusively; None when a regular file has it, refuse anything else."""
    try:
        return os.open(name, _FILE_FLAGS, FILE_MODE, dir_fd=directory)
    except FileExistsError:
        mode = os.stat(name, dir_fd=directory, follow_symlinks=False).st_mode
        if stat.S_ISREG(mode):
            return None
        kind = 'a symbolic link' if stat.S_ISLNK(mode) else 'not a regular file'
        raise _refused(shown, f'it exists and is {kind}', errno.EEXIST) from None


def _lock(descriptor: int, path: str) -> None:
    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as error:
        raise _refused(path, 'another writer holds its lock', error.errno) from None


def create_recording_file(path: str, directory: str) -> tuple[str, BinaryIO]:
    """
    Create a new recording file for ``record.path`` under ``record.directory``.

    Parameters
    ----------
    path : str
        ``record.path`` (see the module docstring); empty: a time-stamped file in
        ``directory`` itself.
    directory : str
        ``record.directory``.

    Returns
    -------
    tuple of (str, binary file)
        The absolute path of the new file and the file, open for writing and locked.

    Raises
    ------
    RecordingError
        When the path is not allowed or the file cannot be created.

    """
    root = recording_root(directory)
    parts, trailing = relative_parts(path, root)
    folder = parts if trailing else parts[:-1]
    name = None if trailing else parts[-1]
    with _as_recording_error(path):
        descriptor = _open_directories(root, folder)
    try:
        with _as_recording_error(path):
            return _create_in(descriptor, root, folder, name)
    finally:
        os.close(descriptor)


def _create_in(descriptor: int, root: str, folder: list[str],
               name: str | None) -> tuple[str, BinaryIO]:
    """Create the first free candidate file under the open directory ``descriptor``."""
    if name is not None and _is_directory(name, descriptor):
        inner = os.open(name, _DIRECTORY_FLAGS, dir_fd=descriptor)
        try:
            return _create_in(inner, root, folder + [name], None)
        finally:
            os.close(inner)
    for candidate in _candidates(name):
        shown = os.path.join(root, *folder, candidate)
        created = _create(candidate, descriptor, shown)
        if created is not None:
            try:
                _lock(created, shown)
            except BaseException:
                os.close(created)
                raise
            return shown, os.fdopen(created, 'wb')
    raise _refused(os.path.join(root, *folder), f'no free name for {_candidates(name)[0]}',
                   errno.EEXIST)


@contextlib.contextmanager
def _as_recording_error(path: str) -> Iterator[None]:
    """Turn an OSError of creating the recording ``path`` into a RecordingError."""
    try:
        yield
    except RecordingError:
        raise
    except OSError as error:
        raise RecordingError(error.errno, f'cannot create the recording {path}: '
                             f'{error.strerror or error}', path) from error
