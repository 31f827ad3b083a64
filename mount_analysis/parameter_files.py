"""
ROS 2 parameters files: read them the way rcl does, safely; write them.

A parameters file is read as rcl_yaml_param_parser reads it, so that the CLI and the node
build the same model from one file (:func:`parameters_from_yaml`): a plain scalar is a bool
(rcl's spellings: ``true``/``yes``/``on``/``y`` and their capitalised forms, likewise false),
else an integer (C ``strtol`` with base 0: ``0x1A``, ``010`` octal), else a double (C
``strtod``: ``1e5``, ``5.05e1``, ``.5``, ``.inf``), else a string; a quoted scalar or one
tagged ``!!str`` is a string; an array holds one type; ``<<`` is an ordinary key (no merge)
and ``1:30`` a string (no sexagesimal numbers). What rcl refuses is refused: anchors and
aliases, mixed or nested arrays, mappings in arrays, empty values.

The reader cannot be made to hang or to exhaust memory by a file: the file must be a regular
file of at most :data:`MAX_FILE_BYTES`, nested at most :data:`MAX_DEPTH` deep, UTF-8, and
every decoding or parsing failure is one :class:`ParameterError` naming the file. The C
YAML parser is used when PyYAML has it. :func:`load_yaml` reads other YAML text (what the
``ros2 param`` tools send) as PyYAML types it.
"""

from __future__ import annotations

import contextlib
import os
import re
from pathlib import Path
import stat
import sys
from typing import Any, Iterator, Mapping

import yaml

from mount_analysis.parameter_specs import ParameterError
from mount_analysis.rcl_scalars import QUOTED_STYLES, rcl_scalar

NODE_NAME = 'mount_analysis'
MAX_FILE_BYTES = 10 * 1024 * 1024
MAX_DEPTH = 64
MAX_MESSAGE_CHARS = 200
LOADER = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)
_OPENING = (yaml.MappingStartEvent, yaml.SequenceStartEvent)
_CLOSING = (yaml.MappingEndEvent, yaml.SequenceEndEvent)


def _one_line(error: BaseException) -> str:
    text = ' '.join(str(error).split()) or type(error).__name__
    return text if len(text) <= MAX_MESSAGE_CHARS else text[:MAX_MESSAGE_CHARS - 3] + '...'


class _NeedsFullLoader(Exception):
    """An explicit tag or a rare implicit type (a timestamp, a merge key): use the loader."""


_RESOLVER = yaml.resolver.Resolver()
_CONSTRUCTOR = yaml.constructor.SafeConstructor()
_SCALAR_CONSTRUCTORS = {
    'tag:yaml.org,2002:str': lambda node: node.value,
    'tag:yaml.org,2002:null': lambda node: None,
    'tag:yaml.org,2002:bool': _CONSTRUCTOR.construct_yaml_bool,
    'tag:yaml.org,2002:int': _CONSTRUCTOR.construct_yaml_int,
    'tag:yaml.org,2002:float': _CONSTRUCTOR.construct_yaml_float,
}
_NO_KEY = object()
# Subsets of YAML 1.1's float and int forms (as PyYAML resolves them) that Python's float()
# and int() read alike: the common case, without the resolver's regular expressions.
_PLAIN_FLOAT = re.compile(r'[-+]?[0-9]+\.[0-9]*(?:[eE][-+][0-9]+)?')
_PLAIN_INT = re.compile(r'[-+]?(?:0|[1-9][0-9]*)')


def _scalar(event: yaml.ScalarEvent) -> Any:
    """Return a scalar's value as yaml.safe_load makes it (plain scalars resolved)."""
    if event.tag not in (None, '!'):
        raise _NeedsFullLoader
    if not event.implicit[0]:
        return event.value  # quoted: a string
    if _PLAIN_FLOAT.fullmatch(event.value):
        return float(event.value)
    if _PLAIN_INT.fullmatch(event.value):
        return int(event.value)
    tag = _RESOLVER.resolve(yaml.ScalarNode, event.value, (True, False))
    construct = _SCALAR_CONSTRUCTORS.get(tag)
    if construct is None:
        raise _NeedsFullLoader
    return construct(yaml.ScalarNode(tag, event.value))


def _refuse(event: yaml.Event, depth: int, source: str) -> None:
    """Refuse anchors, aliases and nesting deeper than MAX_DEPTH."""
    if isinstance(event, yaml.AliasEvent) or getattr(event, 'anchor', None) is not None:
        raise ParameterError(source, 'uses YAML anchors or aliases (& and *), which ROS 2 '
                             'parameters files do not allow')
    if depth > MAX_DEPTH:
        raise ParameterError(source, f'is nested deeper than {MAX_DEPTH} levels')


class _Builder:
    """Build plain Python values from YAML events, in the one pass that also checks them."""

    def __init__(self, source: str) -> None:
        self.source = source
        self.stack: list[list[Any]] = []
        self.documents: list[Any] = []

    def add(self, value: Any) -> None:
        """Put a value into the innermost open collection (or make it a document)."""
        if not self.stack:
            self.documents.append(value)
            return
        frame = self.stack[-1]
        if isinstance(frame[0], list):
            frame[0].append(value)
        elif frame[1] is _NO_KEY:
            if isinstance(value, (list, dict)):
                raise ParameterError(self.source, 'has a mapping key that is not a scalar')
            frame[1] = value
        else:
            frame[0][frame[1]] = value
            frame[1] = _NO_KEY

    def feed(self, event: yaml.Event) -> None:
        """Take one event."""
        kind = type(event)
        if kind is yaml.ScalarEvent:
            if event.anchor is not None:
                _refuse(event, 0, self.source)
            self.add(_scalar(event))
        elif kind is yaml.MappingStartEvent or kind is yaml.SequenceStartEvent:
            _refuse(event, len(self.stack) + 1, self.source)
            if event.tag not in (None, '!'):
                raise _NeedsFullLoader
            collection: Any = {} if kind is yaml.MappingStartEvent else []
            self.add(collection)
            self.stack.append([collection, _NO_KEY])
        elif kind is yaml.MappingEndEvent or kind is yaml.SequenceEndEvent:
            self.stack.pop()
        elif kind is yaml.AliasEvent:
            _refuse(event, 0, self.source)


class _RclBuilder(_Builder):
    """Build a parameters file's values as rcl does (see the module docstring)."""

    def feed(self, event: yaml.Event) -> None:
        """Take one event; refuse what rcl refuses (aliases, not anchors)."""
        kind = type(event)
        in_sequence = bool(self.stack) and isinstance(self.stack[-1][0], list)
        if kind is yaml.ScalarEvent:
            if self.stack and not in_sequence and self.stack[-1][1] is _NO_KEY:
                self.add(event.value)  # a key: its text, untyped
                return
            if event.value == '' and event.style not in QUOTED_STYLES:
                raise ParameterError(self.source, f'has no value at line '
                                     f'{event.start_mark.line + 1}')
            self.add(rcl_scalar(event.value, event.style, event.tag))
        elif kind is yaml.MappingStartEvent or kind is yaml.SequenceStartEvent:
            if len(self.stack) + 1 > MAX_DEPTH:
                raise ParameterError(self.source, f'is nested deeper than {MAX_DEPTH} levels')
            if in_sequence:
                inner = 'an array' if kind is yaml.SequenceStartEvent else 'a mapping'
                raise ParameterError(self.source, f'has {inner} inside an array at line '
                                     f'{event.start_mark.line + 1} (arrays hold scalars)')
            collection: Any = {} if kind is yaml.MappingStartEvent else []
            self.add(collection)
            self.stack.append([collection, _NO_KEY])
        elif kind is yaml.SequenceEndEvent:
            items = self.stack.pop()[0]
            if len({type(item) for item in items}) > 1:
                raise ParameterError(self.source, f'has an array of mixed types ending at '
                                     f'line {event.start_mark.line + 1} (an array holds one '
                                     'type: write 1.0, not 1, among doubles)')
        elif kind is yaml.MappingEndEvent:
            self.stack.pop()
        elif kind is yaml.AliasEvent:
            raise ParameterError(self.source, f'uses a YAML alias (*) at line '
                                 f'{event.start_mark.line + 1}, which rcl does not support')


def _check_structure(text: str, source: str) -> None:
    """Refuse anchors, aliases and deep nesting (one pass over the events)."""
    depth = 0
    for event in yaml.parse(text, Loader=LOADER):
        _refuse(event, depth + isinstance(event, _OPENING), source)
        depth += isinstance(event, _OPENING) - isinstance(event, _CLOSING)


def _document(text: str, source: str) -> Any:
    """Return the one document of ``text`` (None when empty), built from the events."""
    builder = _Builder(source)
    try:
        for event in yaml.parse(text, Loader=LOADER):
            builder.feed(event)
    except _NeedsFullLoader:
        _check_structure(text, source)
        return yaml.load(text, Loader=LOADER)  # noqa: S506 - a safe loader
    if len(builder.documents) > 1:
        raise ParameterError(source, 'holds more than one YAML document')
    return builder.documents[0] if builder.documents else None


@contextlib.contextmanager
def _yaml_errors(source: str) -> Iterator[None]:
    """Turn what the YAML parser raises on bad text into one :class:`ParameterError` line."""
    try:
        yield
    except ParameterError:
        raise
    except yaml.YAMLError as error:
        raise ParameterError(source, f'is not valid YAML: {_one_line(error)}') from None
    except (ValueError, RecursionError, MemoryError, OverflowError) as error:
        raise ParameterError(source, f'cannot be read as YAML: {_one_line(error)}') from None


def _rcl_documents(text: str, source: str) -> list[Any]:
    """Return the documents of a parameters-file text, typed as rcl types them."""
    if len(text) > MAX_FILE_BYTES:
        raise ParameterError(source, f'is larger than {MAX_FILE_BYTES} bytes')
    builder = _RclBuilder(source)
    with _yaml_errors(source):
        for event in yaml.parse(text, Loader=LOADER):
            builder.feed(event)
    return builder.documents


def load_yaml(text: str, source: str = '<string>') -> Any:
    """
    Return the YAML document of ``text`` as ``yaml.safe_load`` does, after the safety checks.

    The values are built from the parser's events (the C parser when PyYAML has it) in the
    pass that checks them; a document with explicit tags or rare implicit types (a
    timestamp, a merge key) is loaded by the safe loader after the checks.

    Raises
    ------
    ParameterError
        Naming ``source``, for text that is too large, not YAML, or uses what is refused.

    """
    if len(text) > MAX_FILE_BYTES:
        raise ParameterError(source, f'is larger than {MAX_FILE_BYTES} bytes')
    with _yaml_errors(source):
        return _document(text, source)


def _flatten(tree: Mapping[str, Any], prefix: str = '') -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for key, value in tree.items():
        name = f'{prefix}{key}'
        if isinstance(value, Mapping):
            flat.update(_flatten(value, name + '.'))
        else:
            flat[name] = value
    return flat


def _node_matches(key: str, node_name: str) -> bool:
    key = key.lstrip('/')
    return key in ('**', node_name, f'**/{node_name}') or key.endswith(f'/{node_name}')


def parameters_from_yaml(text: str, node_name: str = NODE_NAME,
                         source: str = '<string>') -> dict[str, Any]:
    """
    Read a ROS 2 parameters-file text the way rcl does, into a flat mapping.

    The sections for the node (``/**``, its name) apply in file order, a later value
    replacing an earlier one, as rcl applies them; keys may be nested or dotted. Values are
    typed as rcl types them (see the module docstring); the documents of a multi-document
    text apply in turn, as rcl applies them.

    Raises
    ------
    ParameterError
        When the text is not YAML or has no ``ros__parameters`` for the node.

    """
    documents = _rcl_documents(text, source)
    if not documents or not all(isinstance(document, Mapping) for document in documents):
        raise ParameterError(source, 'is not a ROS 2 parameters file (no mapping at the top)')
    found: list[dict[str, Any]] = []

    def visit(tree: Mapping[str, Any], path: str) -> None:
        for key, value in tree.items():
            if not isinstance(value, Mapping):
                continue
            full = f'{path}/{str(key).lstrip("/")}' if path else str(key)
            if 'ros__parameters' in value and _node_matches(full, node_name):
                section = value['ros__parameters'] or {}
                if not isinstance(section, Mapping):
                    raise ParameterError(source, f'{full}.ros__parameters is not a mapping')
                found.append(_flatten(section))
            visit(value, full)

    for document in documents:
        visit(document, '')
    if not found:
        raise ParameterError(source, f'has no "ros__parameters" for node {node_name!r} '
                             '(expected "mount_analysis:" or "/**:" at the top)')
    flat: dict[str, Any] = {}
    for section in found:
        flat.update(section)
    return flat


def read_text_file(path: str | os.PathLike) -> str:
    """
    Return the UTF-8 text of a regular file of at most MAX_FILE_BYTES, without blocking.

    Raises
    ------
    ParameterError
        Naming the file: unreadable, not a regular file (a FIFO, a device), too large, or
        not UTF-8.

    """
    source = str(path)
    try:
        descriptor = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as error:
        raise ParameterError(source, f'cannot be read: {error.strerror}') from None
    if not stat.S_ISREG(os.fstat(descriptor).st_mode):
        os.close(descriptor)
        raise ParameterError(source, 'cannot be read: not a regular file')
    with os.fdopen(descriptor, 'rb') as handle:
        status = os.fstat(handle.fileno())
        if status.st_size > MAX_FILE_BYTES:
            raise ParameterError(source, f'is larger than {MAX_FILE_BYTES} bytes')
        try:
            data = handle.read(MAX_FILE_BYTES + 1)
        except OSError as error:  # e.g. /proc/self/mem: a "regular" file that cannot be read
            raise ParameterError(source, f'cannot be read: {error.strerror}') from None
    if len(data) > MAX_FILE_BYTES:
        raise ParameterError(source, f'is larger than {MAX_FILE_BYTES} bytes')
    try:
        return data.decode('utf-8')
    except UnicodeDecodeError as error:
        raise ParameterError(source, f'is not UTF-8 text (byte {error.start})') from None


def load_parameters_file(path: str | os.PathLike, node_name: str = NODE_NAME) -> dict[str, Any]:
    """Read a ROS 2 parameters file into a flat mapping (see :func:`parameters_from_yaml`)."""
    return parameters_from_yaml(read_text_file(path), node_name, source=str(path))


def parameters_to_yaml(params: Mapping[str, Any], node_name: str = NODE_NAME,
                       header: str = '') -> str:
    """Return a ROS 2 parameters-file text (nested keys) for a flat mapping."""
    tree: dict[str, Any] = {}
    for name, value in params.items():
        node = tree
        *parents, leaf = name.split('.')
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    body = yaml.safe_dump({node_name: {'ros__parameters': tree}}, sort_keys=False,
                          default_flow_style=None, width=100)
    return (header + body) if header else body


def default_config_path() -> Path:
    """
    Return the built-in default engine's parameters file (the V6 diesel example).

    Looked up in the installed share directory (ament index or the Python prefix), then next
    to the source tree.
    """
    candidates = []
    try:
        from ament_index_python.packages import get_package_share_directory

        candidates.append(Path(get_package_share_directory(NODE_NAME)) / 'config')
    except (ImportError, LookupError, OSError):  # not an ament install: try the others
        pass
    candidates.append(Path(sys.prefix) / 'share' / NODE_NAME / 'config')
    candidates.append(Path(__file__).resolve().parent.parent / 'config')
    for directory in candidates:
        path = directory / 'v6_diesel.yaml'
        if path.is_file():
            return path
    raise FileNotFoundError('the default engine v6_diesel.yaml is not installed')
