"""Property-based tests: random valid parameter sets analyse cleanly, invalid ones are refused."""

import math

from hypothesis import given, HealthCheck, settings, strategies as st
import numpy as np
import pytest

from mount_analysis.analysis import analyse

from mount_analysis.documents import modes_document, tra_document
from mount_analysis.params import configuration_from_parameters, ParameterError

finite = st.floats(min_value=-0.6, max_value=0.6, allow_nan=False)
angle = st.floats(min_value=-90.0, max_value=90.0, allow_nan=False)
rate = st.floats(min_value=1e4, max_value=2e6, allow_nan=False)
damping_rate = st.floats(min_value=0.0, max_value=5e3, allow_nan=False)


@st.composite
def inertia_components(draw):
    """Draw an SPD inertia tensor from principal moments and a rotation."""
    moments = sorted(draw(st.lists(st.floats(0.5, 10.0), min_size=3, max_size=3)))
    # Keep the triangle inequality with some margin: I3 < I1 + I2.
    moments[2] = min(moments[2], 0.95 * (moments[0] + moments[1]))
    quaternion = np.array(draw(st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4)))
    if np.linalg.norm(quaternion) < 1e-3:
        quaternion = np.array([1.0, 0.0, 0.0, 0.0])
    w, x, y, z = quaternion / np.linalg.norm(quaternion)
    rotation = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    tensor = rotation @ np.diag(moments) @ rotation.T
    return [tensor[0, 0], tensor[1, 1], tensor[2, 2], tensor[0, 1], tensor[0, 2], tensor[1, 2]]


@st.composite
def valid_parameters(draw):
    """Draw a valid parameter set: 3 to 6 mounts spread around the CG."""
    count = draw(st.integers(3, 6))
    names = [f'm{i + 1}' for i in range(count)]
    params = {
        'body.mass': draw(st.floats(20.0, 400.0)),
        'body.inertia': draw(inertia_components()),
        'excitation.torque_axis': [1.0, draw(st.floats(-0.3, 0.3)), 0.0],
        'damping.model': draw(st.sampled_from(['mount', 'rayleigh', 'none'])),
        'damping.rayleigh': [draw(st.floats(0.0, 2.0)), draw(st.floats(0.0, 1e-3))],
        'mount_names': names,
        'analysis.points': 50,
    }
    for i, name in enumerate(names):
        azimuth = 2.0 * math.pi * (i + draw(st.floats(0.1, 0.9))) / count
        radius = draw(st.floats(0.15, 0.5))
        params[f'mounts.{name}.position'] = [radius * math.cos(azimuth),
                                             radius * math.sin(azimuth),
                                             draw(st.floats(-0.3, 0.1))]
        params[f'mounts.{name}.orientation_deg'] = [draw(angle), draw(angle), draw(angle)]
        params[f'mounts.{name}.stiffness'] = [draw(rate), draw(rate), draw(rate)]
        params[f'mounts.{name}.damping'] = [draw(damping_rate) for _ in range(3)]
    return params


SETTINGS = settings(max_examples=60, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(valid_parameters())
def test_valid_sets_give_a_finite_analysis_with_the_core_invariants(params):
    """Valid sets analyse to finite numbers with M-orthonormal modes, KED sums and q^T M q = 1."""
    config = configuration_from_parameters(params)
    analysis = analyse(config)
    modes = modes_document(analysis)
    tra = tra_document(analysis)
    frequencies = [mode['frequency_hz'] for mode in modes['undamped']]
    assert all(math.isfinite(f) and f > 0.0 for f in frequencies)
    assert frequencies == sorted(frequencies)
    mass = analysis.matrices.M[0]
    shapes = analysis.undamped.shapes[0]
    np.testing.assert_allclose(shapes.T @ mass @ shapes, np.eye(6), atol=1e-8)
    np.testing.assert_allclose(analysis.undamped.ked_percent[0].sum(axis=0), 100.0)
    direction = np.array(tra['tra_direction'])
    assert direction @ mass @ direction == pytest.approx(1.0)
    assert 0.0 <= tra['stiffness_residual'] <= 1.0
    assert 0.0 <= tra['damping_residual'] <= 1.0
    assert modes['stable']
    assert all(math.isfinite(m['damping_ratio']) for m in modes['damped'])


def _invalidate(params, draw):
    """Break one rule of a valid set; return the broken set and the parameter to blame."""
    name = params['mount_names'][0]
    breakers = [
        ('body.mass', lambda p: p.update({'body.mass': draw(st.floats(-100.0, 0.0))})),
        ('body.mass', lambda p: p.update({'body.mass': float('nan')})),
        ('body.mass', lambda p: p.update({'body.mass': 'heavy'})),
        ('body.inertia', lambda p: p.update({'body.inertia': [1.0, 1.0, 5.0, 0, 0, 0]})),
        ('body.inertia', lambda p: p.update({'body.inertia': [-1.0, 2.0, 2.0, 0, 0, 0]})),
        ('body.inertia', lambda p: p.update({'body.inertia': [1.0, 2.0]})),
        ('excitation.torque_axis',
         lambda p: p.update({'excitation.torque_axis': [0.0, 0.0, 0.0]})),
        ('mount_names', lambda p: p.update({'mount_names': [name, name]})),
        ('mount_names', lambda p: p.update({'mount_names': []})),
        ('mount_names', lambda p: p.update({'mount_names': ['1bad']})),
        ('damping.model', lambda p: p.update({'damping.model': 'viscous'})),
        ('tra.tolerance', lambda p: p.update({'tra.tolerance': 0.0})),
        ('analysis.band_hz', lambda p: p.update({'analysis.band_hz': [50.0, 1.0]})),
        (f'mounts.{name}.stiffness',
         lambda p: p.update({f'mounts.{name}.stiffness': [-1.0, 1e5, 1e5]})),
        (f'mounts.{name}.stiffness', lambda p: p.pop(f'mounts.{name}.stiffness')),
        (f'mounts.{name}.position',
         lambda p: p.update({f'mounts.{name}.position': [0.1, float('inf'), 0.0]})),
        (f'mounts.{name}.position', lambda p: p.update({f'mounts.{name}.position': [0.1]})),
        (f'mounts.{name}.damping',
         lambda p: p.update({f'mounts.{name}.damping': [1.0, -1.0, 0.0]})),
        ('mount_names', lambda p: p.update({'mount_names': p['mount_names'] + ['ghost']})),
    ]
    index = draw(st.integers(0, len(breakers) - 1))
    blamed, breaker = breakers[index]
    broken = dict(params)
    breaker(broken)
    return broken, blamed


@SETTINGS
@given(valid_parameters(), st.data())
def test_invalid_sets_always_raise_a_parameter_error_naming_the_parameter(params, data):
    """Every broken set raises ParameterError (never another exception) naming its parameter."""
    broken, blamed = _invalidate(params, data.draw)
    with pytest.raises(ParameterError) as caught:
        configuration_from_parameters(broken)
    assert caught.value.parameter.startswith(blamed.split('[')[0]) or (
        blamed == 'mount_names' and caught.value.parameter.startswith('mounts.ghost'))
    assert str(caught.value).startswith(caught.value.parameter)
