"""
Parameters <-> model: the one set of validation rules for files, the CLI and the node.

Parameters are handled as a flat mapping of dotted ROS 2 parameter names to plain Python
values (``{'body.mass': 50.5, 'mounts.m1.position': [0.3, -0.2, -0.1], ...}``), exactly what
a parameters file holds under ``ros__parameters`` and what the node declares.
"""

from __future__ import annotations

import math
import os
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np
import yaml

from mount_analysis.modal import undamped_modes
from mount_analysis.model import Body, DAMPING_MODELS, Mount, MountingSystem

NODE_NAME = 'mount_analysis'
MOUNT_NAME_PATTERN = re.compile(r'^[A-Za-z][A-Za-z0-9_]*$')
TORQUE_QOS_CHOICES = ('reliable', 'best_effort')
HEAVY_MASS_KG = 2000.0
STIFF_MOUNT_N_PER_M = 1e9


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


@dataclass(frozen=True)
class ParameterSpec:
    """
    Type, default and description of one parameter (for declaration and documentation).

    ``kind`` is one of 'double', 'integer', 'bool', 'string', 'double_array',
    'string_array'. ``length`` is the required array length (None: any).
    """

    name: str
    kind: str
    default: Any
    description: str
    length: int | None = None
    read_only: bool = False


GLOBAL_PARAMETERS: tuple[ParameterSpec, ...] = (
    ParameterSpec('body.mass', 'double', 50.5, 'Powertrain mass (kg).'),
    ParameterSpec('body.inertia', 'double_array', [1.65, 2.43, 2.54, 0.0, 0.0, 0.0],
                  'Inertia tensor entries [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] about the CG in the '
                  'body frame (kg m^2); Ixy is J[0,1] itself, not its negative.', 6),
    ParameterSpec('excitation.torque_axis', 'double_array', [1.0, 0.0, 0.0],
                  'Crank-torque axis in the body frame (unit vector; normalised).', 3),
    ParameterSpec('mount_names', 'string_array', [],
                  'Names of the mounts; each has parameters mounts.<name>.*.'),
    ParameterSpec('damping.model', 'string', 'mount',
                  'Damping model: mount (from the mounts\' c values), rayleigh '
                  '(alpha M + beta K) or none.'),
    ParameterSpec('damping.rayleigh', 'double_array', [0.0, 0.0],
                  'Rayleigh coefficients [alpha (1/s), beta (s)].', 2),
    ParameterSpec('tra.tolerance', 'double', 0.01,
                  'Largest decoupling residual (sine of an angle) counted as decoupled.'),
    ParameterSpec('analysis.band_hz', 'double_array', [1.0, 50.0],
                  'Frequency band of the FRF-based figures [low, high] (Hz).', 2),
    ParameterSpec('analysis.points', 'integer', 400,
                  'Number of frequencies (log-spaced) in analysis.band_hz.'),
    ParameterSpec('analysis.allow_rigid_body_modes', 'bool', False,
                  'Accept a stiffness matrix with zero-frequency modes (they are reported).'),
    ParameterSpec('frame_id', 'string', 'powertrain',
                  'Body frame of the published messages; incoming torque must use it or none.'),
    ParameterSpec('record.path', 'string', '',
                  'MCAP file or directory to record to from start-up; empty: off.'),
    ParameterSpec('torque_qos', 'string', 'reliable',
                  'QoS reliability of the torque subscription: reliable or best_effort.',
                  read_only=True),
    ParameterSpec('publish.decimation', 'integer', 1,
                  'Publish ~/response and the mount forces every Nth simulated step (N >= 1); '
                  'every torque message is still simulated.'),
    ParameterSpec('publish.mount_forces', 'bool', True,
                  'Publish ~/mounts/<name>/force (false: ~/response only).'),
    ParameterSpec('decouple.variables', 'string_array', [],
                  'Design variables of ~/decouple, NAME=LOW:HIGH or NAME=EXPR (tie).'),
    ParameterSpec('decouple.apply', 'bool', False,
                  'Apply a successful ~/decouple result to the running node.'),
)

MOUNT_FIELDS: tuple[ParameterSpec, ...] = (
    ParameterSpec('position', 'double_array', None,
                  'Elastic centre of the spring in the body frame (m).', 3),
    ParameterSpec('orientation_deg', 'double_array', [0.0, 0.0, 0.0],
                  'Euler angles [theta, phi, psi] of the spring, Eq. (4) (deg).', 3),
    ParameterSpec('stiffness', 'double_array', None,
                  'Rates [k_a, k_b, k_c] (N/m): k_a along the compression axis r, k_b along '
                  'p, k_c along q.', 3),
    ParameterSpec('damping', 'double_array', [0.0, 0.0, 0.0],
                  'Damping [c_a, c_b, c_c] (N s/m) along the damper\'s r, p, q axes.', 3),
    ParameterSpec('damper_position', 'double_array', [],
                  'Position of the damping element (m); empty: at the spring.', 3),
    ParameterSpec('damper_orientation_deg', 'double_array', [],
                  'Euler angles of the damping element (deg); empty: the spring\'s.', 3),
)
OPTIONAL_MOUNT_FIELDS = ('damper_position', 'damper_orientation_deg')


def mount_parameter_name(mount: str, field_name: str) -> str:
    """Return the dotted parameter name ``mounts.<mount>.<field>``."""
    return f'mounts.{mount}.{field_name}'


def mount_specs(mount: str) -> list[ParameterSpec]:
    """Return the parameter specs of one mount, with full names."""
    return [ParameterSpec(mount_parameter_name(mount, spec.name), spec.kind, spec.default,
                          spec.description, spec.length, spec.read_only)
            for spec in MOUNT_FIELDS]


@dataclass(frozen=True)
class AnalysisSettings:
    """Settings of the analyses that are not part of the physical model."""

    tolerance: float = 0.01
    band_hz: tuple[float, float] = (1.0, 50.0)
    points: int = 400
    allow_rigid_body_modes: bool = False

    def band_omega(self) -> np.ndarray:
        """Return the analysis band as ``points`` log-spaced angular frequencies (rad/s)."""
        low, high = self.band_hz
        return 2.0 * np.pi * np.geomspace(low, high, self.points)


@dataclass(frozen=True)
class Configuration:
    """A validated parameter set: the model, the analysis settings and the node settings."""

    system: MountingSystem
    settings: AnalysisSettings
    frame_id: str = 'powertrain'
    record_path: str = ''
    torque_qos: str = 'reliable'
    publish_decimation: int = 1
    publish_mount_forces: bool = True
    decouple_variables: tuple[str, ...] = ()
    decouple_apply: bool = False
    warnings: tuple[str, ...] = field(default=())


# -- reading values ----------------------------------------------------------------------


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(name, f'must be a number, got {value!r}')
    number = float(value)
    if not math.isfinite(number):
        raise ParameterError(name, f'must be finite, got {value!r}')
    return number


def _vector(name: str, value: Any, length: int | None) -> list[float]:
    if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple, np.ndarray)):
        raise ParameterError(name, f'must be a list of numbers, got {value!r}')
    if length is not None and len(value) != length:
        raise ParameterError(name, f'must have {length} elements, got {len(value)}')
    return [_number(f'{name}[{i}]', v) for i, v in enumerate(value)]


def _string(name: str, value: Any) -> str:
    if not isinstance(value, str):
        raise ParameterError(name, f'must be a string, got {value!r}')
    return value


def _strings(name: str, value: Any) -> list[str]:
    if isinstance(value, str) or not isinstance(value, (list, tuple)):
        raise ParameterError(name, f'must be a list of strings, got {value!r}')
    return [_string(f'{name}[{i}]', v) for i, v in enumerate(value)]


def _bool(name: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise ParameterError(name, f'must be true or false, got {value!r}')
    return value


def _integer(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ParameterError(name, f'must be an integer, got {value!r}')
    return int(value)


def _get(params: Mapping[str, Any], spec: ParameterSpec, required: bool = False) -> Any:
    if spec.name in params and params[spec.name] is not None:
        value = params[spec.name]
    elif required or spec.default is None:
        raise ParameterError(spec.name, 'is missing')
    else:
        value = spec.default
    readers = {
        'double': lambda: _number(spec.name, value),
        'integer': lambda: _integer(spec.name, value),
        'bool': lambda: _bool(spec.name, value),
        'string': lambda: _string(spec.name, value),
        'string_array': lambda: _strings(spec.name, value),
        'double_array': lambda: _vector(
            spec.name, value,
            None if spec.name.rsplit('.', 1)[-1] in OPTIONAL_MOUNT_FIELDS else spec.length),
    }
    return readers[spec.kind]()


_GLOBAL = {spec.name: spec for spec in GLOBAL_PARAMETERS}


# -- validation rules ----------------------------------------------------------------------


def _inertia(components: list[float]) -> np.ndarray:
    tensor = Body.tensor_from_components(components)
    principal = np.linalg.eigvalsh(tensor)
    if principal[0] <= 0.0:
        raise ParameterError('body.inertia', 'the inertia tensor must be positive definite '
                             f'(principal moments {_fmt(principal)} kg m^2)')
    total = principal.sum()
    if np.any(2.0 * principal > total * (1.0 + 1e-9)):
        raise ParameterError('body.inertia', 'principal moments must satisfy the triangle '
                             f'inequalities I1 + I2 >= I3 (got {_fmt(principal)} kg m^2)')
    return tensor


def _fmt(values: Iterable[float]) -> str:
    return '[' + ', '.join(f'{v:.4g}' for v in values) + ']'


def _torque_axis(values: list[float]) -> np.ndarray:
    axis = np.array(values)
    norm = np.linalg.norm(axis)
    if norm == 0.0:
        raise ParameterError('excitation.torque_axis', 'must not be the zero vector')
    return axis / norm


def _mount_names(params: Mapping[str, Any]) -> list[str]:
    names = _get(params, _GLOBAL['mount_names'], required=True)
    if not names:
        raise ParameterError('mount_names', 'needs at least one mount')
    seen = set()
    for name in names:
        if not MOUNT_NAME_PATTERN.match(name):
            raise ParameterError('mount_names', f'{name!r} is not a valid name (a letter, '
                                 'then letters, digits or underscores)')
        if name in seen:
            raise ParameterError('mount_names', f'{name!r} appears twice')
        seen.add(name)
    return names


def _mount(params: Mapping[str, Any], name: str, warnings: list[str]) -> Mount:
    values = {}
    for spec in mount_specs(name):
        field_name = spec.name.rsplit('.', 1)[-1]
        if spec.default is None and spec.name not in params:
            raise ParameterError(spec.name, f'is missing (mount {name!r} is listed in '
                                 'mount_names)')
        vector = _get(params, spec)
        if field_name in OPTIONAL_MOUNT_FIELDS and len(vector) not in (0, 3):
            raise ParameterError(spec.name, f'must have 3 elements or none, got {len(vector)}')
        values[field_name] = np.array(vector) if vector else None
    for field_name in ('stiffness', 'damping'):
        if np.any(values[field_name] < 0.0):
            raise ParameterError(mount_parameter_name(name, field_name),
                                 f'must not be negative, got {_fmt(values[field_name])}')
    if np.max(values['stiffness']) > STIFF_MOUNT_N_PER_M:
        warnings.append(f'{mount_parameter_name(name, "stiffness")}: '
                        f'{np.max(values["stiffness"]):.3g} N/m is unusually stiff for a '
                        'mount (N/m expected, not N/mm?)')
    return Mount(name=name, position=values['position'],
                 orientation_deg=values['orientation_deg'], stiffness=values['stiffness'],
                 damping=values['damping'], damper_position=values['damper_position'],
                 damper_orientation_deg=values['damper_orientation_deg'])


def _unknown_parameter_warnings(params: Mapping[str, Any], names: list[str]) -> list[str]:
    known = set(_GLOBAL)
    for name in names:
        known.update(spec.name for spec in mount_specs(name))
    warnings = []
    for name in sorted(set(params) - known):
        parts = name.split('.')
        if len(parts) == 3 and parts[0] == 'mounts' and parts[1] not in names:
            warnings.append(f'{name}: mount {parts[1]!r} is not in mount_names; ignored')
        else:
            warnings.append(f'{name}: unknown parameter; ignored')
    return warnings


def _check_stiffness(system: MountingSystem, allow_rigid: bool) -> None:
    matrices = system.matrices()
    modes = undamped_modes(matrices.M[None], matrices.K[None])
    eigenvalues = modes.eigenvalues[0]
    scale = max(float(np.max(np.abs(eigenvalues))), 1e-300)
    zero = eigenvalues <= 1e-9 * scale
    if np.any(zero) and not allow_rigid:
        raise ParameterError(
            'mounts', f'the mounts leave {int(zero.sum())} rigid-body (zero-frequency) '
            'mode(s): K is not positive definite; add stiffness in those directions, or set '
            'analysis.allow_rigid_body_modes to analyse it anyway')


def configuration_from_parameters(params: Mapping[str, Any]) -> Configuration:
    """
    Validate a flat parameter mapping and build the model from it.

    Parameters
    ----------
    params : mapping of str to value
        Dotted parameter names to plain values (ints accepted for doubles).

    Returns
    -------
    Configuration

    Raises
    ------
    ParameterError
        Naming the first parameter that breaks a rule, and the rule.

    """
    warnings: list[str] = []
    mass = _get(params, _GLOBAL['body.mass'], required=True)
    if mass <= 0.0:
        raise ParameterError('body.mass', f'must be positive, got {mass:g} kg')
    if mass > HEAVY_MASS_KG:
        warnings.append(f'body.mass: {mass:g} kg is unusually heavy for a powertrain')
    inertia = _inertia(_get(params, _GLOBAL['body.inertia'], required=True))
    axis = _torque_axis(_get(params, _GLOBAL['excitation.torque_axis']))
    model = _get(params, _GLOBAL['damping.model'])
    if model not in DAMPING_MODELS:
        raise ParameterError('damping.model', f'must be one of {", ".join(DAMPING_MODELS)}, '
                             f'got {model!r}')
    rayleigh = _get(params, _GLOBAL['damping.rayleigh'])
    if min(rayleigh) < 0.0:
        raise ParameterError('damping.rayleigh', f'must not be negative, got {_fmt(rayleigh)}')
    tolerance = _get(params, _GLOBAL['tra.tolerance'])
    if not 0.0 < tolerance < 1.0:
        raise ParameterError('tra.tolerance', f'must be in (0, 1), got {tolerance:g}')
    band = _get(params, _GLOBAL['analysis.band_hz'])
    if not 0.0 < band[0] < band[1]:
        raise ParameterError('analysis.band_hz', f'must be 0 < low < high, got {_fmt(band)}')
    points = _get(params, _GLOBAL['analysis.points'])
    if not 2 <= points <= 100000:
        raise ParameterError('analysis.points', f'must be 2 to 100000, got {points}')
    allow_rigid = _get(params, _GLOBAL['analysis.allow_rigid_body_modes'])
    torque_qos = _get(params, _GLOBAL['torque_qos'])
    if torque_qos not in TORQUE_QOS_CHOICES:
        raise ParameterError('torque_qos', f'must be one of {", ".join(TORQUE_QOS_CHOICES)}, '
                             f'got {torque_qos!r}')
    decimation = _get(params, _GLOBAL['publish.decimation'])
    if decimation < 1:
        raise ParameterError('publish.decimation', f'must be at least 1, got {decimation}')
    names = _mount_names(params)
    mounts = tuple(_mount(params, name, warnings) for name in names)
    warnings.extend(_unknown_parameter_warnings(params, names))
    system = MountingSystem(Body(mass, inertia), mounts, axis, model,
                            (rayleigh[0], rayleigh[1]))
    _check_stiffness(system, allow_rigid)
    return Configuration(
        system=system,
        settings=AnalysisSettings(tolerance, (band[0], band[1]), points, allow_rigid),
        frame_id=_get(params, _GLOBAL['frame_id']),
        record_path=_get(params, _GLOBAL['record.path']),
        torque_qos=torque_qos,
        publish_decimation=decimation,
        publish_mount_forces=_get(params, _GLOBAL['publish.mount_forces']),
        decouple_variables=tuple(_get(params, _GLOBAL['decouple.variables'])),
        decouple_apply=_get(params, _GLOBAL['decouple.apply']),
        warnings=tuple(warnings),
    )


def parameters_from_configuration(config: Configuration) -> dict[str, Any]:
    """Return the flat parameter mapping (plain Python values) of a configuration."""
    system, settings = config.system, config.settings
    params: dict[str, Any] = {
        'body.mass': float(system.body.mass),
        'body.inertia': [float(v) for v in system.body.components()],
        'excitation.torque_axis': [float(v) for v in system.torque_axis],
        'damping.model': system.damping_model,
        'damping.rayleigh': [float(v) for v in system.rayleigh],
        'tra.tolerance': float(settings.tolerance),
        'analysis.band_hz': [float(v) for v in settings.band_hz],
        'analysis.points': int(settings.points),
        'analysis.allow_rigid_body_modes': bool(settings.allow_rigid_body_modes),
        'frame_id': config.frame_id,
        'record.path': config.record_path,
        'torque_qos': config.torque_qos,
        'publish.decimation': int(config.publish_decimation),
        'publish.mount_forces': bool(config.publish_mount_forces),
        'decouple.variables': list(config.decouple_variables),
        'decouple.apply': bool(config.decouple_apply),
        'mount_names': system.mount_names,
    }
    for mount in system.mounts:
        values = {
            'position': mount.position, 'orientation_deg': mount.orientation_deg,
            'stiffness': mount.stiffness, 'damping': mount.damping,
            'damper_position': mount.damper_position,
            'damper_orientation_deg': mount.damper_orientation_deg,
        }
        for field_name, value in values.items():
            name = mount_parameter_name(mount.name, field_name)
            params[name] = [] if value is None else [float(v) for v in value]
    return params


# -- parameters files ----------------------------------------------------------------------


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

    Entries under ``/**`` apply first, then the node's own; keys may be nested or dotted.

    Raises
    ------
    ParameterError
        When the text is not YAML or has no ``ros__parameters`` for the node.

    """
    try:
        document = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise ParameterError(source, f'is not valid YAML: {error}'.replace('\n', ' ')) from None
    if not isinstance(document, Mapping):
        raise ParameterError(source, 'is not a ROS 2 parameters file (no mapping at the top)')
    found: list[tuple[int, dict[str, Any]]] = []

    def visit(tree: Mapping[str, Any], path: str) -> None:
        for key, value in tree.items():
            if not isinstance(value, Mapping):
                continue
            full = f'{path}/{str(key).lstrip("/")}' if path else str(key)
            if 'ros__parameters' in value and _node_matches(full, node_name):
                section = value['ros__parameters'] or {}
                if not isinstance(section, Mapping):
                    raise ParameterError(source, f'{full}.ros__parameters is not a mapping')
                found.append((0 if full.lstrip('/').startswith('**') else 1,
                              _flatten(section)))
            visit(value, full)

    visit(document, '')
    if not found:
        raise ParameterError(source, f'has no "ros__parameters" for node {node_name!r} '
                             '(expected "mount_analysis:" or "/**:" at the top)')
    flat: dict[str, Any] = {}
    for _, section in sorted(found, key=lambda item: item[0]):
        flat.update(section)
    return flat


def load_parameters_file(path: str | os.PathLike, node_name: str = NODE_NAME) -> dict[str, Any]:
    """Read a ROS 2 parameters file into a flat mapping (see :func:`parameters_from_yaml`)."""
    try:
        text = Path(path).read_text(encoding='utf-8')
    except OSError as error:
        raise ParameterError(str(path), f'cannot be read: {error.strerror}') from None
    return parameters_from_yaml(text, node_name, source=str(path))


def load_configuration(path: str | os.PathLike) -> Configuration:
    """Read and validate a parameters file."""
    return configuration_from_parameters(load_parameters_file(path))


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
    except Exception:  # noqa: B902 - not installed as an ament package: try the others
        pass
    candidates.append(Path(sys.prefix) / 'share' / NODE_NAME / 'config')
    candidates.append(Path(__file__).resolve().parent.parent / 'config')
    for directory in candidates:
        path = directory / 'v6_diesel.yaml'
        if path.is_file():
            return path
    raise FileNotFoundError('the default engine v6_diesel.yaml is not installed')
