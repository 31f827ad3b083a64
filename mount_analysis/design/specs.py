"""
The specification strings of design variables: ``NAME=LOW:HIGH``, ``NAME~WIDTH``, ``NAME``, ties.

:func:`split_spec` separates a specification into the variable's name and its bounds or tie;
:func:`bounds` turns the bounds text into numbers around the variable's current value (see
:mod:`mount_analysis.design.variables` for the forms).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import re

from mount_analysis.params import ParameterError

# Default range of a variable given by its name alone: ('absolute', half-width) around the
# current value, or ('factor', f) for [value / f, value * f], or ('relative', fraction).
DEFAULT_RANGES = {
    'position': ('absolute', 0.05), 'damper_position': ('absolute', 0.05),
    'orientation_deg': ('absolute', 10.0), 'damper_orientation_deg': ('absolute', 10.0),
    'stiffness_ratio': ('factor', 2.0), 'damping_ratio': ('factor', 2.0),
    'stiffness_scale': ('factor', 2.0), 'damping_scale': ('factor', 2.0),
    'mass': ('relative', 0.2), 'inertia': ('relative', 0.2), 'stiffness': ('relative', 0.2),
    'damping': ('relative', 0.2), 'rayleigh': ('relative', 0.2),
    'maxwell_stiffness': ('relative', 0.2), 'maxwell_damping': ('relative', 0.2),
    'track': ('relative', 0.2),
}
# The branch parameters of a frequency-dependent mount (all must stay positive: passive).
BRANCH_FIELDS = ('maxwell_stiffness', 'maxwell_damping', 'track')
POSITIVE_KINDS = ('mass', 'stiffness_ratio', 'damping_ratio', 'stiffness_scale',
                  'damping_scale') + BRANCH_FIELDS

_NUMBER = r'[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?'
_ENDPOINT = re.compile(rf'^(?P<number>{_NUMBER})(?P<percent>%?)$')


class DesignError(ParameterError):
    """
    A design-variable specification that cannot be used (a ``ValueError``).

    ``parameter`` holds the offending specification or name, ``rule`` what is wrong with it.
    """


def _endpoint(text: str, value: float, spec: str) -> float:
    match = _ENDPOINT.match(text.strip())
    if not match:
        raise DesignError(spec, f'bound {text.strip()!r} is not a number or a percentage')
    number = float(match['number'])
    if not match['percent']:
        return number
    if value == 0.0:
        raise DesignError(spec, 'a relative (%) bound needs a non-zero current value; '
                          'give absolute bounds')
    return value * (1.0 + number / 100.0)


def _default_bounds(kind: str, value: float, spec: str) -> tuple[float, float]:
    mode, amount = DEFAULT_RANGES[kind]
    if mode == 'absolute':
        return value - amount, value + amount
    if mode == 'factor':
        return value / amount, value * amount
    if value == 0.0:
        raise DesignError(spec, 'has no default range at a current value of 0; give bounds')
    return tuple(sorted((value * (1.0 - amount), value * (1.0 + amount))))


def bounds(spec: str, kind: str, value: float, rhs: str | None,
           plus_minus: str | None) -> tuple[float, float]:
    """
    Return (LOW, HIGH) that a specification gives a variable of ``kind`` at ``value``.

    Raises
    ------
    DesignError
        For bounds that are not numbers, not finite, empty, reversed, or not positive where
        the kind must stay positive.

    """
    if plus_minus is not None:
        text = plus_minus.strip()
        if text.endswith('%'):
            width = abs(_endpoint(text, value, spec) - value)
        else:
            width = _endpoint(text, value, spec)
        if width <= 0.0:
            raise DesignError(spec, f'the range +-{text} is empty')
        low, high = value - width, value + width
    elif rhs is None:
        low, high = _default_bounds(kind, value, spec)
    else:
        low_text, high_text = rhs.split(':', 1)
        low, high = _endpoint(low_text, value, spec), _endpoint(high_text, value, spec)
    if not (math.isfinite(low) and math.isfinite(high) and math.isfinite(high - low)):
        raise DesignError(spec, 'bounds must be finite (and their difference too)')
    if low > high:
        raise DesignError(spec, f'LOW {low:g} is above HIGH {high:g}')
    if low == high:
        raise DesignError(spec, f'the range {low:g}:{high:g} is empty (leave the variable '
                          'out to keep it fixed)')
    if kind in POSITIVE_KINDS and low <= 0.0:
        raise DesignError(spec, f'{kind} must stay positive (LOW {low:g})')
    return low, high


@dataclass(frozen=True)
class Spec:
    """A specification split into the variable's name and what follows ``=`` or ``~``."""

    text: str
    name: str
    rhs: str | None
    plus_minus: str | None


def split_spec(spec: str) -> Spec:
    """Split ``NAME=RHS``, ``NAME~WIDTH`` or ``NAME``; raise DesignError when empty."""
    text = spec.strip()
    if not text:
        raise DesignError(repr(spec), 'is empty')
    if '=' in text:
        name, rhs = text.split('=', 1)
        return Spec(text, name.strip(), rhs.strip(), None)
    if '~' in text:
        name, width = text.split('~', 1)
        return Spec(text, name.strip(), None, width)
    return Spec(text, text, None, None)


def is_tie(rhs: str | None) -> bool:
    """Tell whether the right-hand side of ``=`` names another variable (a tie)."""
    return rhs is not None and ':' not in rhs
