"""
The type rcl_yaml_param_parser gives a YAML scalar of a ROS 2 parameters file.

rcl does not resolve YAML tags (neither 1.1 nor 1.2): a quoted scalar, or one tagged
``!!str``, is a string; any other is tried as one of rcl's boolean spellings, then as an
integer by C ``strtol(value, &end, 0)``, then as a double by C ``strtod`` (plus the YAML
forms ``.inf``/``.nan``), each only when the whole text converts without a range error;
what is left is a string. So ``1e5`` and ``5.05e1`` are doubles, ``0x1A`` is 26 and ``010``
is 8 (octal), ``08`` is the double 8.0, ``1_000`` and ``1:30`` are strings, and ``y``/``n`` are
booleans.
"""

from __future__ import annotations

import math
import re
from typing import Any

STRING_TAG = 'tag:yaml.org,2002:str'
QUOTED_STYLES = ("'", '"')
TRUE_WORDS = frozenset(('Y', 'y', 'yes', 'Yes', 'YES', 'true', 'True', 'TRUE', 'on', 'On',
                        'ON'))
FALSE_WORDS = frozenset(('N', 'n', 'no', 'No', 'NO', 'false', 'False', 'FALSE', 'off', 'Off',
                         'OFF'))
# rcl's own list of YAML infinities and NaNs, which strtod alone does not read.
YAML_SPECIAL_DOUBLES = {
    **{word: math.nan for word in ('.nan', '.NaN', '.NAN')},
    **{sign + word: -math.inf if sign == '-' else math.inf
       for sign in ('', '+', '-') for word in ('.inf', '.Inf', '.INF')},
}
INT64_MIN = -2 ** 63
INT64_MAX = 2 ** 63 - 1
SMALLEST_NORMAL = 2.2250738585072014e-308
_SPACE = '[ \t\n\v\f\r]*'  # what strtol and strtod skip first (C isspace)
_STRTOL = re.compile(_SPACE + r'([-+]?)(?:0[xX]([0-9a-fA-F]+)|(0[0-7]*)|([1-9][0-9]*))')
_DECIMAL = re.compile(_SPACE + r'[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?')
_HEX_DOUBLE = re.compile(
    _SPACE + r'([-+]?0[xX](?:[0-9a-fA-F]+\.?[0-9a-fA-F]*|\.[0-9a-fA-F]+)(?:[pP][-+]?[0-9]+)?)')
_WORD_DOUBLE = re.compile(_SPACE + r'([-+]?)(inf|infinity|nan(?:\([0-9A-Za-z_]*\))?)',
                          re.IGNORECASE)


def strtol(text: str) -> int | None:
    """Return the integer C reads from all of ``text`` (base 0), None if not all or too big."""
    match = _STRTOL.fullmatch(text)
    if match is None:
        return None
    sign, hexadecimal, octal, decimal = match.groups()
    if hexadecimal is not None:
        value = int(hexadecimal, 16)
    elif octal is not None:
        value = int(octal, 8)
    else:
        value = int(decimal)
    value = -value if sign == '-' else value
    return value if INT64_MIN <= value <= INT64_MAX else None


def strtod(text: str) -> float | None:
    """Return what C strtod makes of all of ``text``, None if not all or out of range."""
    if _DECIMAL.fullmatch(text):
        value = float(text)
    elif (match := _HEX_DOUBLE.fullmatch(text)) is not None:
        try:
            value = float.fromhex(match.group(1))
        except OverflowError:
            return None
    elif (match := _WORD_DOUBLE.fullmatch(text)) is not None:
        sign, word = match.groups()
        value = math.inf if word.lower().startswith('inf') else math.nan
        return -value if sign == '-' else value
    else:
        return None
    if math.isinf(value) or (abs(value) < SMALLEST_NORMAL and _has_nonzero_digit(text)):
        return None  # ERANGE: overflow, or underflow to a subnormal or zero
    return value


def _has_nonzero_digit(text: str) -> bool:
    mantissa = re.split('[eEpP]', text.lower().replace('0x', ''), maxsplit=1)[0]
    return any(digit not in '0.+- \t\n\v\f\r' for digit in mantissa)


def rcl_scalar(value: str, style: str | None = None, tag: str | None = None) -> Any:
    """
    Return the value rcl gives a scalar: bool, int, float or str.

    Parameters
    ----------
    value : str
        The scalar's text as the YAML parser delivers it (quotes and escapes resolved).
    style : str, optional
        The scalar's style as PyYAML names it: ``None`` plain, ``"'"`` or ``'"'`` quoted,
        ``'|'`` or ``'>'`` block (block scalars are typed like plain ones, as rcl does).
    tag : str, optional
        The scalar's explicit tag, if any (only ``!!str`` changes anything).

    Returns
    -------
    bool or int or float or str
        The typed value.

    """
    if tag == STRING_TAG or style in QUOTED_STYLES:
        return value
    if value in TRUE_WORDS:
        return True
    if value in FALSE_WORDS:
        return False
    integer = strtol(value)
    if integer is not None:
        return integer
    special = YAML_SPECIAL_DOUBLES.get(value)
    if special is not None:
        return special
    double = strtod(value)
    return value if double is None else double
