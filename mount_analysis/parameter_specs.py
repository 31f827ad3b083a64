"""
One parameter's rules: type, default, unit, bounds, choices, lengths, and the check of a value.

A :class:`ParameterSpec` states every rule of one parameter once. The tables of
:mod:`mount_analysis.params` are made of them, and everything else is derived from those
tables: the validation of files and of runtime changes, the node's ROS descriptors
(:mod:`mount_analysis.ros.parameters`) and the command line's number types
(:mod:`mount_analysis.cli.common`). The module is plain Python (no ROS), so the command line
runs without ROS.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
import math
import re
from typing import Any, Collection, Sequence

import numpy as np

KINDS = ('double', 'integer', 'bool', 'string', 'double_array', 'string_array')
KIND_WORDS = {
    'double': 'a number (double)', 'integer': 'an integer', 'bool': 'true or false (bool)',
    'string': 'a string', 'double_array': 'a list of numbers (double array)',
    'string_array': 'a list of strings (string array)',
}
Bounds = tuple[float, float]


class ParameterError(ValueError):
    """
    A parameter set that cannot make a valid model.

    Attributes
    ----------
    parameter : str
        The offending parameter's name.
    rule : str
        The rule it breaks, in words.

    """

    def __init__(self, parameter: str, rule: str) -> None:
        super().__init__(f'{parameter}: {rule}')
        self.parameter = parameter
        self.rule = rule


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and \
        not isinstance(value, (bool, np.bool_))


def _shown(value: Any) -> str:
    """Return a value for a message, cut to one short line."""
    if isinstance(value, int) and value.bit_length() > 128:
        return f'an integer of {value.bit_length()} bits'
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + '...'


def finite_norm(values: Sequence[float]) -> float:
    """Return the Euclidean norm of finite values without overflow or underflow."""
    scale = max((abs(v) for v in values), default=0.0)
    if scale == 0.0:
        return 0.0
    return scale * math.sqrt(sum((v / scale) ** 2 for v in values))


@dataclass(frozen=True)
class ParameterSpec:
    """
    Every rule of one parameter: type, default, unit, description and constraints.

    Parameters
    ----------
    name : str
        Dotted parameter name (``body.mass``; a mount field's own name in ``MOUNT_FIELDS``).
    kind : str
        One of :data:`KINDS`.
    default : object
        Value when the parameter is not given; None: it must be given.
    description : str
        One sentence for the descriptor and the documentation.
    length : int, optional
        Exact array length (None: any).
    read_only : bool
        Set at start-up only.
    unit : str
        SI unit of the value (or of each element), '' when it has none.
    bounds : (low, high) or a sequence of them, optional
        Inclusive bounds of a number, or of each element of an array (one pair per element
        when a sequence of pairs is given).
    choices : collection of str
        The allowed values of a string (a live view, e.g. a registry's keys, is read at
        each check).
    may_be_empty : bool
        An array that may also be empty (``[]``: not given), whatever ``length`` says.
    max_items : int, optional
        Most elements of an array.
    pattern : str, optional
        Regular expression every string (element) must match in full.
    max_chars : int, optional
        Longest string (element).
    required : bool
        Must be given even though it has a default (the default is for declaration only).
    node_only : bool
        A setting of the node, not of the model or its analyses.

    """

    name: str
    kind: str
    default: Any
    description: str
    length: int | None = None
    read_only: bool = False
    unit: str = ''
    bounds: Bounds | tuple[Bounds, ...] | None = None
    choices: Collection[str] = ()
    may_be_empty: bool = False
    max_items: int | None = None
    pattern: str | None = None
    max_chars: int | None = None
    required: bool = False
    node_only: bool = False

    def __post_init__(self) -> None:
        """Refuse a spec of an unknown kind (a table entry with a typo)."""
        if self.kind not in KINDS:
            raise ValueError(f'{self.name}: kind {self.kind!r} is not one of {", ".join(KINDS)}')

    def named(self, name: str) -> ParameterSpec:
        """Return the same rules under another name (a mount field's full name)."""
        return replace(self, name=name)

    def element_bounds(self, index: int) -> Bounds | None:
        """Return the bounds of element ``index`` (of the value itself for a scalar)."""
        if self.bounds is None or not isinstance(self.bounds[0], (tuple, list)):
            return self.bounds  # type: ignore[return-value]
        return self.bounds[index]  # type: ignore[return-value]

    def scalar_bounds(self) -> Bounds | None:
        """Return the bounds of a scalar number parameter (for a descriptor range)."""
        if self.kind in ('double', 'integer'):
            return self.element_bounds(0)
        return None

    def rules_text(self) -> str:
        """Return the constraints in words (a descriptor's ``additional_constraints``)."""
        rules = []
        if self.length is not None:
            rules.append(f'{self.length} elements' + (' or none' if self.may_be_empty else ''))
        if self.max_items is not None:
            rules.append(f'at most {self.max_items} elements')
        if self.bounds is not None:
            pairs = [self.bounds] if not isinstance(self.bounds[0], (tuple, list)) \
                else list(self.bounds)
            text = ', '.join(f'{low:g} to {high:g}' for low, high in pairs)
            rules.append(('each ' if self.kind.endswith('array') and len(pairs) == 1 else '')
                         + text + (f' {self.unit}' if self.unit else ''))
        if self.choices:
            rules.append('one of ' + ', '.join(self.choices))
        if self.pattern is not None:
            rules.append(f'matching {self.pattern}')
        if self.max_chars is not None:
            rules.append(f'at most {self.max_chars} characters')
        return '; '.join(rules)

    def check(self, value: Any) -> Any:
        """
        Return ``value`` as a plain Python value of this kind, after checking every rule.

        Integers are accepted for doubles (as in parameters files) and become floats.

        Raises
        ------
        ParameterError
            Naming the parameter, the rule and the expected type.

        """
        if value is None:
            raise ParameterError(self.name, f'must be {KIND_WORDS[self.kind]}, got no value')
        if self.kind == 'double':
            return self._number('', value, 0)
        if self.kind == 'integer':
            if not isinstance(value, (int, np.integer)) or isinstance(value, (bool, np.bool_)):
                raise self._wrong_type(value)
            return int(self._in_bounds('', int(value), 0))
        if self.kind == 'bool':
            if not isinstance(value, (bool, np.bool_)):
                raise self._wrong_type(value)
            return bool(value)
        if self.kind == 'string':
            if not isinstance(value, str):
                raise self._wrong_type(value)
            return self._text('', value)
        items = self._items(value)
        if self.kind == 'double_array':
            return [self._number(f'element {i}', v, i) for i, v in enumerate(items)]
        return [self._text(f'element {i}', v) for i, v in enumerate(items)]

    def _wrong_type(self, value: Any) -> ParameterError:
        return ParameterError(self.name, f'must be {KIND_WORDS[self.kind]}, got {_shown(value)}')

    def _items(self, value: Any) -> list[Any]:
        if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple, np.ndarray)):
            raise self._wrong_type(value)
        items = list(value)
        if self.kind == 'string_array' and not all(isinstance(v, str) for v in items):
            raise self._wrong_type(value)
        if self.max_items is not None and len(items) > self.max_items:
            raise ParameterError(self.name, f'must have at most {self.max_items} elements, '
                                 f'got {len(items)}')
        if self.length is not None and len(items) != self.length and \
                not (self.may_be_empty and not items):
            either = ' or none' if self.may_be_empty else ''
            raise ParameterError(self.name, f'must have {self.length} elements{either}, got '
                                 f'{len(items)}')
        return items

    def _number(self, element: str, value: Any, index: int) -> float:
        if not _is_number(value):
            if not element:
                raise self._wrong_type(value)
            raise self._fail(element, f'must be a number, got {_shown(value)}')
        try:
            number = float(value)
        except OverflowError:
            number = math.inf
        if not math.isfinite(number):
            raise self._fail(element, f'must be finite, got {_shown(value)}')
        return self._in_bounds(element, number, index)

    def _in_bounds(self, element: str, number: float, index: int) -> float:
        bounds = self.element_bounds(index)
        if bounds is not None and not bounds[0] <= number <= bounds[1]:
            unit = f' {self.unit}' if self.unit else ''
            shown = f'{number:g}' if isinstance(number, float) else _shown(number)
            rule = f'must be {bounds[0]:g} to {bounds[1]:g}{unit}'
            if bounds[0] == 0 and number < 0:
                rule = f'must not be negative ({bounds[0]:g} to {bounds[1]:g}{unit})'
            raise self._fail(element, f'{rule}, got {shown}')
        return number

    def _text(self, element: str, value: str) -> str:
        if self.choices and value not in self.choices:
            raise self._fail(element, f'must be one of {", ".join(self.choices)}, got '
                             f'{_shown(value)}')
        if self.max_chars is not None and len(value) > self.max_chars:
            raise self._fail(element, f'must have at most {self.max_chars} characters, got '
                             f'{len(value)}')
        if self.pattern is not None and not re.fullmatch(self.pattern, value):
            raise self._fail(element, f'{_shown(value)} does not match {self.pattern}')
        return value

    def read(self, params: Any) -> Any:
        """
        Return the checked value of this parameter in a flat mapping, or its default.

        Raises
        ------
        ParameterError
            When a required parameter is missing, or for a value that breaks a rule.

        """
        value = params.get(self.name)
        if value is None:
            if self.required or self.default is None:
                raise ParameterError(self.name, 'is missing')
            value = self.default
        return self.check(value)

    def _fail(self, element: str, rule: str) -> ParameterError:
        """Return the error of a rule broken by the value (``element``: '' or 'element i')."""
        return ParameterError(self.name, f'{element} {rule}' if element else rule)
