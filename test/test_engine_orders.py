"""
The shaking forces and couples of engine orders against the classical balance results.

Each expectation is a textbook result of engine balance, worked out by hand here: an inline
four's flat crank cancels its first order and leaves 4 m r lambda w^2 at the second; a 90 deg
V-twin on one crankpin has a rotating first-order force of constant size m r w^2 and a
horizontal second-order force sqrt(2) m r lambda w^2; an inline three balances its forces and
leaves a first-order rocking couple sqrt(3) m r w^2 s (s the cylinder spacing).
"""

from mount_analysis.engine_orders import EngineGeometry, shaking_amplitude
import numpy as np
import pytest

MASS, STROKE, ROD = 0.5, 0.08, 0.14
RADIUS, RATIO = STROKE / 2, STROKE / 2 / ROD
CRANK = np.array([1.0, 0.0, 0.0])
UP, ACROSS = np.array([0.0, 0.0, 1.0]), np.array([0.0, -1.0, 0.0])  # a x u = x x z = -y


def geometry(**changes) -> EngineGeometry:
    """Return an engine of the test's mass, stroke and rod with ``changes``."""
    values = dict(reciprocating_mass=MASS, stroke=STROKE, rod_length=ROD)
    values.update(changes)
    return EngineGeometry(**values)


def test_inline_four_cancels_the_first_order_and_shakes_vertically_at_the_second() -> None:
    """Flat crank 0-180-180-0: order 1 nothing, order 2 4 m r lambda along up, no couple."""
    four = geometry(cylinders=4, crank_angles_deg=(0.0, 180.0, 180.0, 0.0))
    np.testing.assert_allclose(shaking_amplitude(four, CRANK, 1.0), 0.0, atol=1e-15)
    second = shaking_amplitude(four, CRANK, 2.0)
    np.testing.assert_allclose(second[:3], 4 * MASS * RADIUS * RATIO * UP, atol=1e-15)
    np.testing.assert_allclose(second[3:], 0.0, atol=1e-15)
    np.testing.assert_allclose(shaking_amplitude(four, CRANK, 3.0), 0.0)


def test_ninety_degree_v_twin() -> None:
    """One pin, banks at +/-45 deg: a rotating primary m r (u - i a x u), secondary horizontal."""
    twin = geometry(cylinders=2, layout='v', bank_angle_deg=90.0, crank_angles_deg=(0.0, 0.0))
    first = shaking_amplitude(twin, CRANK, 1.0)[:3]
    np.testing.assert_allclose(first, MASS * RADIUS * (UP - 1j * ACROSS), atol=1e-15)
    second = shaking_amplitude(twin, CRANK, 2.0)[:3]
    np.testing.assert_allclose(second, -1j * np.sqrt(2) * MASS * RADIUS * RATIO * ACROSS,
                               atol=1e-15)


@pytest.mark.parametrize('spacing', [0.08, 0.1])
def test_inline_three_leaves_a_primary_rocking_couple(spacing: float) -> None:
    """0-120-240: forces balance; the first-order couple is sqrt(3) m r s about an axis across."""
    three = geometry(cylinders=3, crank_angles_deg=(0.0, 120.0, 240.0),
                     cylinder_spacing=spacing)
    first = shaking_amplitude(three, CRANK, 1.0)
    np.testing.assert_allclose(first[:3], 0.0, atol=1e-15)
    assert np.linalg.norm(first[3:]) == pytest.approx(np.sqrt(3) * MASS * RADIUS * spacing)
    assert abs(first[3]) < 1e-15  # the couple rocks the engine, it does not roll it
