"""
Checked number types for ``argparse`` options, shared by every command-line entry point.

Each is a callable ``type=`` for ``add_argument``: it parses the text and raises
``argparse.ArgumentTypeError`` with the rule when the value breaks it.
"""

from __future__ import annotations

import argparse
import math
from typing import Callable


def _checked(parse: Callable[[str], float], accept: Callable[[float], bool], rule: str,
             name: str) -> Callable[[str], float]:
    """Return an argparse type that parses with ``parse`` and requires ``accept``."""
    kind = 'an integer' if parse is int else 'a number'

    def convert(text: str) -> float:
        try:
            value = parse(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'not {kind}: {text!r}') from None
        if not (math.isfinite(value) and accept(value)):
            shown = value if parse is int else repr(text)
            raise argparse.ArgumentTypeError(f'must be {rule}, got {shown}')
        return value

    convert.__name__ = name
    convert.__doc__ = f'Parse {kind} that must be {rule} (an ``argparse`` type).'
    return convert


positive_float = _checked(float, lambda v: v > 0.0, 'a positive number', 'positive_float')
non_negative_float = _checked(float, lambda v: v >= 0.0, 'a non-negative number',
                              'non_negative_float')
fraction = _checked(float, lambda v: 0.0 <= v < 1.0, 'in [0, 1)', 'fraction')
positive_int = _checked(int, lambda v: v >= 1, 'a positive integer', 'positive_int')
non_negative_int = _checked(int, lambda v: v >= 0, 'non-negative', 'non_negative_int')
point_count = _checked(int, lambda v: 2 <= v <= 100000, '2 to 100000', 'point_count')
