"""
ROS 2 message definitions and QoS profiles as rosbag2 writes them into MCAP, without ROS.

:func:`message_definition` returns the full concatenated ``ros2msg`` definition of a message
type (schema data), found from the ``.msg`` files of an installation; :func:`schema_name` the
schema name ``pkg/msg/Type``; :func:`offered_qos_profiles_yaml` the channel metadata
``offered_qos_profiles`` (rosbag2's YAML, format version 9).
"""

from __future__ import annotations

import functools
import os
from pathlib import Path
import re
import sys
from typing import Any, Iterable, Mapping, Optional, Sequence

DEFINITION_SEPARATOR = '=' * 80

PRIMITIVE_TYPES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'})

_NAME = r'[A-Za-z][A-Za-z0-9_]*'
_TYPE_NAME_RE = re.compile(rf'^({_NAME})/(?:msg/)?({_NAME})$')
_INFINITE_DURATION_NS = 9223372036854775807


def _split_type_name(type_name: str) -> tuple[str, str]:
    match = _TYPE_NAME_RE.match(type_name)
    if match is None:
        raise ValueError(
            f'message type {type_name!r} is not of the form pkg/msg/Type or pkg/Type')
    return match.group(1), match.group(2)


def schema_name(type_name: str) -> str:
    """
    Return the schema name rosbag2 writes for a message type: ``pkg/msg/Type``.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type`` or ``pkg/Type``.

    Returns
    -------
    str
        ``pkg/msg/Type``.

    Raises
    ------
    ValueError
        If the name is not a ROS message type name.

    """
    package, name = _split_type_name(type_name)
    return f'{package}/msg/{name}'


def default_search_paths() -> list[str]:
    """
    Return the directories searched for ``.msg`` files when no search path is given.

    These are the entries of ``AMENT_PREFIX_PATH`` (a sourced ROS installation or colcon
    workspace) followed by ``sys.prefix`` (a virtual environment with the ROS PyPI wheels, which
    install ``share/<pkg>/msg/*.msg`` there).

    Returns
    -------
    list[str]
        Prefix directories, without duplicates, in search order.

    """
    entries = os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) + [sys.prefix]
    return list(dict.fromkeys(entry for entry in entries if entry))


def _find_msg_file(package: str, name: str, search_paths: Sequence[str]) -> Path:
    for root in search_paths:
        for candidate in (Path(root, 'share', package, 'msg', f'{name}.msg'),
                          Path(root, package, 'msg', f'{name}.msg')):
            if candidate.is_file():
                return candidate
    raise LookupError(
        f'no definition of {package}/msg/{name}: {package}/msg/{name}.msg is in none of '
        f'{list(search_paths)} (searched <dir>/share/{package}/msg and <dir>/{package}/msg)')


def _field_dependencies(text: str, package: str) -> list[str]:
    """Return the sorted non-builtin field types of a .msg text as ``pkg/Type`` names."""
    dependencies = set()
    for line in text.splitlines():
        line = line.strip()
        if not line or line.startswith('#'):
            continue
        token = re.split(r'[\[<\s=]', line, maxsplit=1)[0]
        if token in PRIMITIVE_TYPES:
            continue
        if '/' not in token:
            token = 'std_msgs/Header' if token == 'Header' else f'{package}/{token}'
        dependencies.add('/'.join(_split_type_name(token)))
    return sorted(dependencies)


@functools.lru_cache(maxsize=None)
def _cached_definition(package: str, name: str, search_paths: tuple[str, ...]) -> str:
    seen: set[str] = set()

    def expand(pkg: str, msg: str) -> str:
        text = _find_msg_file(pkg, msg, search_paths).read_text(encoding='utf-8')
        parts = [text]
        for dependency in _field_dependencies(text, pkg):
            if dependency not in seen:
                seen.add(dependency)
                parts.append(f'\n{DEFINITION_SEPARATOR}\nMSG: {dependency}\n')
                parts.append(expand(*dependency.split('/')))
        return ''.join(parts)

    return expand(package, name)


def message_definition(type_name: str, search_paths: Optional[Sequence[str]] = None) -> str:
    """
    Return the full concatenated ``ros2msg`` definition of a message type, as rosbag2 writes it.

    The text of the type's ``.msg`` file comes first, verbatim (comments and constants
    included); then, for every nested non-builtin type, recursively and each once, depth first
    with the dependencies of each type in sorted order: a newline, a line of 80 ``=``, a line
    ``MSG: pkg/Type`` and that type's ``.msg`` text.  Field types without a package are taken
    from the package of the message that uses them (``Header`` means ``std_msgs/Header``).
    This is the layout of rosbag2's ``LocalMessageDefinitionSource``, and what ``mcap_ros2``,
    Foxglove and ``ros2 bag`` parse.  Results are cached.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type`` or ``pkg/Type``.
    search_paths : sequence of str, optional
        Directories holding ``share/<pkg>/msg/<Type>.msg`` (install prefixes) or
        ``<pkg>/msg/<Type>.msg`` (share directories).  Default: :func:`default_search_paths`.

    Returns
    -------
    str
        The concatenated definition.

    Raises
    ------
    ValueError
        If ``type_name`` is not a message type name.
    LookupError
        If the ``.msg`` file of the type or of a nested type is not found.

    """
    package, name = _split_type_name(type_name)
    paths = tuple(default_search_paths() if search_paths is None else search_paths)
    return _cached_definition(package, name, paths)


def _duration_yaml(value: Any) -> list[str]:
    if value is None:
        nanoseconds = _INFINITE_DURATION_NS
    else:
        nanoseconds = int(getattr(value, 'nanoseconds', value))
    seconds, rest = divmod(nanoseconds, 1_000_000_000)
    return [f'    sec: {seconds}', f'    nsec: {rest}']


def _policy_name(value: Any) -> str:
    return str(getattr(value, 'name', value)).lower()


def offered_qos_profiles_yaml(profiles: Iterable[Any]) -> str:
    """
    Return the ``offered_qos_profiles`` channel metadata string that rosbag2 (Jazzy) writes.

    rosbag2 stores the publishers' QoS profiles as a YAML sequence (its format version 9:
    policies as lower-case names, durations as ``sec``/``nsec``).  This makes the same text.

    Parameters
    ----------
    profiles : iterable
        One item per publisher: an ``rclpy.qos.QoSProfile`` or any object or mapping with
        the fields ``history``, ``depth``, ``reliability``, ``durability``, ``deadline``,
        ``lifespan``, ``liveliness``, ``liveliness_lease_duration`` and
        ``avoid_ros_namespace_conventions``.  Policies may be enums (their ``name`` is used)
        or strings such as ``'keep_last'``; durations may be ``rclpy.duration.Duration``,
        integer nanoseconds, or None for infinite.  Missing fields take rclpy's defaults.

    Returns
    -------
    str
        The YAML text; an empty string for no profiles.

    """
    defaults = {
        'history': 'keep_last', 'depth': 10, 'reliability': 'reliable',
        'durability': 'volatile', 'deadline': 0, 'lifespan': 0, 'liveliness': 'automatic',
        'liveliness_lease_duration': 0, 'avoid_ros_namespace_conventions': False}
    lines = []
    for profile in profiles:
        def get(key: str) -> Any:
            if isinstance(profile, Mapping):
                return profile.get(key, defaults[key])
            return getattr(profile, key, defaults[key])
        lines += [
            f'- history: {_policy_name(get("history"))}',
            f'  depth: {int(get("depth"))}',
            f'  reliability: {_policy_name(get("reliability"))}',
            f'  durability: {_policy_name(get("durability"))}',
            '  deadline:', *_duration_yaml(get('deadline')),
            '  lifespan:', *_duration_yaml(get('lifespan')),
            f'  liveliness: {_policy_name(get("liveliness"))}',
            '  liveliness_lease_duration:', *_duration_yaml(get('liveliness_lease_duration')),
            '  avoid_ros_namespace_conventions: '
            f'{"true" if get("avoid_ros_namespace_conventions") else "false"}']
    return '\n'.join(lines)
