"""
The loads a configuration names: static load cases and engine-order excitation.

:class:`LoadSettings` holds the checked values of the ``static.*``, ``excitation.*`` (but the
torque axis, which is part of the model) and ``engine.*`` parameters of
:mod:`mount_analysis.parameter_table`, with the rules that relate them to each other.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

from mount_analysis.engine_orders import EngineGeometry, STANDARD_INLINE_CRANKS
from mount_analysis.parameter_specs import finite_norm, ParameterError


@dataclass(frozen=True)
class LoadSettings:
    """
    Static load cases and the engine-order excitation of a configuration.

    Attributes
    ----------
    gravity : tuple of float
        Gravity in the body frame (m/s^2), not zero.
    torques : tuple of float
        Static crank torques, one load case each (N m).
    orders : tuple of float
        Engine orders of a run-up (may be empty).
    torque_amplitude : tuple of float
        Crank-torque amplitude (N m): one for every order, or one per order.
    torque_map : str
        CSV file of torque amplitudes against rpm ('' when none).
    engine : EngineGeometry

    """

    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)
    torques: tuple[float, ...] = (200.0, -60.0)
    orders: tuple[float, ...] = ()
    torque_amplitude: tuple[float, ...] = (1.0,)
    torque_map: str = ''
    engine: EngineGeometry = field(default_factory=EngineGeometry)

    def amplitude_of(self, order: float) -> float:
        """
        Return the constant crank-torque amplitude of engine order ``order`` (N m).

        Raises
        ------
        ValueError
            When the amplitudes are neither one value nor one per order of ``orders``, or
            ``order`` is not one of ``orders``.

        """
        amplitudes = self.torque_amplitude
        if len(amplitudes) == 1:
            return amplitudes[0]
        if len(amplitudes) != len(self.orders):
            raise ValueError(f'{len(amplitudes)} values for the {len(self.orders)} orders of '
                             'excitation.orders: give one value, or one per order')
        if order not in self.orders:
            raise ValueError(f'one amplitude per order of excitation.orders, and {order:g} is '
                             'not one of them')
        return amplitudes[self.orders.index(order)]

    def default_orders(self) -> tuple[float, ...]:
        """Return ``orders``, or 1, 2 and the firing order of the engine when none are set."""
        if self.orders or not self.engine.cylinders:
            return self.orders
        return tuple(sorted({1.0, 2.0, 0.5 * self.engine.cylinders}))

    def parameters(self) -> dict[str, Any]:
        """Return the flat parameter mapping (plain Python values) of these settings."""
        engine = self.engine
        return {
            'static.gravity': [float(v) for v in self.gravity],
            'static.torques': [float(v) for v in self.torques],
            'excitation.orders': [float(v) for v in self.orders],
            'excitation.torque_amplitude': [float(v) for v in self.torque_amplitude],
            'excitation.torque_map': self.torque_map,
            'engine.cylinders': int(engine.cylinders),
            'engine.layout': engine.layout,
            'engine.bank_angle_deg': float(engine.bank_angle_deg),
            'engine.crank_angles_deg': [float(v) for v in engine.crank_angles_deg],
            'engine.reciprocating_mass': float(engine.reciprocating_mass),
            'engine.stroke': float(engine.stroke),
            'engine.rod_length': float(engine.rod_length),
            'engine.cylinder_spacing': float(engine.cylinder_spacing),
            'engine.crank_center': [float(v) for v in engine.crank_center],
        }


def _engine(value: Mapping[str, Any]) -> EngineGeometry:
    cylinders = int(value['engine.cylinders'])
    layout = value['engine.layout']
    # Without cylinders the crank angles are not used (and a file or a node may clear the
    # cylinders before the angles).
    angles = tuple(float(v) for v in value['engine.crank_angles_deg']) if cylinders else ()
    if cylinders and not angles:
        if layout != 'inline' or cylinders not in STANDARD_INLINE_CRANKS:
            raise ParameterError('engine.crank_angles_deg', f'give one throw angle per '
                                 f'cylinder: there is no usual crank of a {layout} '
                                 f'{cylinders}')
        angles = STANDARD_INLINE_CRANKS[cylinders]
    if len(angles) != cylinders:
        raise ParameterError('engine.crank_angles_deg', f'must have one angle per cylinder '
                             f'({cylinders}), got {len(angles)}')
    stroke, rod = value['engine.stroke'], value['engine.rod_length']
    if not rod > 0.5 * stroke:
        raise ParameterError('engine.rod_length', f'must exceed half the stroke '
                             f'({0.5 * stroke:g} m), got {rod:g} m')
    return EngineGeometry(cylinders, layout, value['engine.bank_angle_deg'],
                          angles, value['engine.reciprocating_mass'],
                          stroke, rod, value['engine.cylinder_spacing'],
                          tuple(value['engine.crank_center']))


def load_settings(value: Mapping[str, Any]) -> LoadSettings:
    """
    Return the load settings from the read values of the global parameters.

    Parameters
    ----------
    value : mapping of str to value
        Every global parameter, read and checked against its spec.

    Raises
    ------
    ParameterError
        For zero gravity, an order listed twice, no torque amplitude, or an engine geometry
        that cannot be built. (Amplitudes that do not match the orders are refused when they
        are used, :meth:`LoadSettings.amplitude_of`: a node loads a file one parameter at a
        time, and the orders and their amplitudes cannot change together.)

    """
    gravity = value['static.gravity']
    if finite_norm(gravity) == 0.0:
        raise ParameterError('static.gravity', 'must not be the zero vector (the weight '
                             'shares are fractions of the weight)')
    orders = tuple(float(v) for v in value['excitation.orders'])
    if len(set(orders)) != len(orders):
        raise ParameterError('excitation.orders', 'lists an order twice')
    amplitudes = tuple(float(v) for v in value['excitation.torque_amplitude'])
    if not amplitudes:
        raise ParameterError('excitation.torque_amplitude', 'needs one value, or one per order')
    return LoadSettings(tuple(float(v) for v in gravity),
                        tuple(float(v) for v in value['static.torques']), orders, amplitudes,
                        value['excitation.torque_map'], _engine(value))
