"""
Crank-torque maps: the amplitude of each engine order's torque against engine speed.

A map is a CSV file with a header ``rpm,<order>,<order>,...`` (orders as numbers, e.g.
``rpm,1.5,3,4.5``) and one row per engine speed: the rpm (ascending), then each order's torque
amplitude (N m). Between rows the amplitude is interpolated linearly; outside the rows it is
not extrapolated (an rpm outside the map is refused).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
import math
import os
from typing import Sequence

import numpy as np


class TorqueMapError(ValueError):
    """A torque map that cannot be read, or that does not cover what is asked of it."""


@dataclass(frozen=True)
class TorqueMap:
    """
    Torque amplitude of engine orders against rpm.

    Attributes
    ----------
    rpm : numpy.ndarray, shape (R,)
        Engine speeds, strictly ascending.
    orders : tuple of float
        The orders of the columns.
    amplitude : numpy.ndarray, shape (R, O)
        Torque amplitude (N m) of each order at each speed.

    """

    rpm: np.ndarray
    orders: tuple[float, ...]
    amplitude: np.ndarray

    def amplitudes(self, orders: Sequence[float], rpm: np.ndarray) -> np.ndarray:
        """
        Return the amplitudes of ``orders`` at ``rpm``, shape (len(orders), len(rpm)).

        Raises
        ------
        TorqueMapError
            For an order the map has no column for, or an rpm outside its rows.

        """
        rpm = np.asarray(rpm, dtype=float)
        if rpm.size and (rpm.min() < self.rpm[0] or rpm.max() > self.rpm[-1]):
            raise TorqueMapError(f'covers {self.rpm[0]:g}-{self.rpm[-1]:g} rpm, not '
                                 f'{rpm.min():g}-{rpm.max():g} rpm (no extrapolation)')
        rows = []
        for order in orders:
            if order not in self.orders:
                raise TorqueMapError(f'has no column for order {order:g} (it has '
                                     f'{", ".join(f"{o:g}" for o in self.orders)})')
            rows.append(np.interp(rpm, self.rpm, self.amplitude[:, self.orders.index(order)]))
        return np.array(rows).reshape(len(orders), rpm.size)


def _number(text: str, where: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise TorqueMapError(f'{where}: not a number: {text.strip()!r}') from None
    if not math.isfinite(value):
        raise TorqueMapError(f'{where}: must be finite, got {text.strip()!r}')
    return value


def read_torque_map(path: str | os.PathLike) -> TorqueMap:
    """
    Read a torque map CSV file (see the module notes for its layout).

    Raises
    ------
    TorqueMapError
        Naming the line and the rule it breaks.
    OSError
        When the file cannot be read.

    """
    with open(path, newline='', encoding='utf-8') as stream:
        lines = [row for row in csv.reader(stream) if row and any(cell.strip() for cell in row)]
    if not lines or lines[0][0].strip().lower() != 'rpm' or len(lines[0]) < 2:
        raise TorqueMapError('line 1: the header must be rpm,<order>,... (one order at least)')
    orders = tuple(_number(cell, f'line 1, column {i + 2}')
                   for i, cell in enumerate(lines[0][1:]))
    if len(set(orders)) != len(orders) or min(orders) <= 0.0:
        raise TorqueMapError('line 1: the orders must be positive and distinct')
    table = []
    for number, row in enumerate(lines[1:], start=2):
        if len(row) != len(orders) + 1:
            raise TorqueMapError(f'line {number}: {len(row)} values, expected '
                                 f'{len(orders) + 1}')
        values = [_number(cell, f'line {number}, column {i + 1}') for i, cell in enumerate(row)]
        if min(values[1:]) < 0.0:
            raise TorqueMapError(f'line {number}: an amplitude is negative')
        table.append(values)
    if not table:
        raise TorqueMapError('has no rows after the header')
    array = np.array(table)
    if np.any(np.diff(array[:, 0]) <= 0.0):
        raise TorqueMapError('the rpm column must be strictly ascending')
    return TorqueMap(array[:, 0], orders, array[:, 1:])
