"""
Tell when a ``--params-file`` given to the node holds nothing for it.

rcl applies a parameters file's ``ros__parameters`` sections only to the nodes whose fully
qualified name matches the section's key (``/**`` matches every node, ``*`` one name token,
``**`` any number of them; a key without a leading ``/`` is taken from the root; nested keys
are namespaces). A file keyed ``mount_analysis:`` therefore does nothing to
``/left/mount_analysis``, and the node would run its built-in engine without a word.
:func:`unused_params_file_warnings` finds such files on the node's command line.
"""

from __future__ import annotations

import re
from typing import Any, Iterator, Sequence

import yaml

SECTION = 'ros__parameters'


def params_files(arguments: Sequence[str]) -> list[str]:
    """
    Return the files of every ``--params-file`` inside a ``--ros-args`` section.

    Parameters
    ----------
    arguments : sequence of str
        The command line given to ``rclpy.init`` (``sys.argv`` by default).

    Returns
    -------
    list of str
        The paths, in command-line order.

    """
    files = []
    in_ros_arguments = False
    tokens = iter(arguments)
    for token in tokens:
        if token == '--ros-args':
            in_ros_arguments = True
        elif token == '--':
            in_ros_arguments = False
        elif in_ros_arguments and token == '--params-file':
            path = next(tokens, None)
            if path is not None:
                files.append(path)
    return files


def section_keys(document: Any, prefix: str = '') -> Iterator[str]:
    """Yield the node keys (``/ns/name``, ``/**``) of a parameters file's sections."""
    if not isinstance(document, dict):
        return
    for key, value in document.items():
        if key == SECTION or not isinstance(value, dict):
            continue
        name = f'{prefix}/{str(key).strip("/")}'
        if SECTION in value:
            yield name
        yield from section_keys(value, name)


def key_applies(key: str, fully_qualified_name: str) -> bool:
    """
    Tell whether a parameters-file node key applies to the node, as rcl matches it.

    Parameters
    ----------
    key : str
        The section's key with its namespaces, e.g. ``/**``, ``/left/mount_analysis``.
    fully_qualified_name : str
        The node's name with its namespace, e.g. ``/left/mount_analysis``.

    Returns
    -------
    bool
        True when the key names the node.

    """
    pattern = ''
    for token in key.strip('/').split('/'):
        if token == '**':
            pattern += '(/[^/]+)*'
        elif token == '*':
            pattern += '/[^/]+'
        else:
            pattern += '/' + re.escape(token)
    return re.fullmatch(pattern, fully_qualified_name) is not None


def unused_params_file_warnings(arguments: Sequence[str],
                                fully_qualified_name: str) -> list[str]:
    """
    Return one warning per ``--params-file`` of which no section applies to the node.

    Files that cannot be read or parsed are skipped: rcl has already refused those.

    Parameters
    ----------
    arguments : sequence of str
        The node's command line.
    fully_qualified_name : str
        The node's name with its namespace.

    Returns
    -------
    list of str
        The warnings (empty when every file holds something for the node).

    """
    warnings = []
    for path in params_files(arguments):
        try:
            with open(path, encoding='utf-8') as stream:
                document = yaml.safe_load(stream)
        except (OSError, yaml.YAMLError):
            continue
        keys = list(section_keys(document))
        if any(key_applies(key, fully_qualified_name) for key in keys):
            continue
        top_level = list(document) if isinstance(document, dict) else []
        held = 'top-level keys ' + ', '.join(repr(str(key)) for key in top_level) \
            if top_level else 'no top-level keys'
        warnings.append(
            f'--params-file {path}: nothing in it applies to this node '
            f'{fully_qualified_name} (it holds {held}); running on the built-in defaults '
            f'for what it would set. Key the file "/**:" or "{fully_qualified_name}:".')
    return warnings
