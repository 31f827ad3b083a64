"""
Parameters <-> model: the one table of parameter rules for files, the CLI and the node.

Parameters are handled as a flat mapping of dotted ROS 2 parameter names to plain Python
values (``{'body.mass': 50.5, 'mounts.m1.position': [0.3, -0.2, -0.1], ...}``), exactly what
a parameters file holds under ``ros__parameters`` and what the node declares.

Every rule of a single parameter (type, default, unit, bounds, choices, lengths) is stated
once, in the table of :mod:`mount_analysis.parameter_table` (re-exported here); a new parameter
is one more :class:`ParameterSpec` there (``node_only=True`` for a setting of the node, read
back as a typed attribute generated from it, ``Configuration.node.publish.decimation``). The
rules that relate parameters to each other (a positive definite inertia, a band with low <
high, a model with finite matrices and modes, an augmented state space within the bounds of
:mod:`mount_analysis.state_bounds`, a markers rate that is 0 or at least
``MIN_MARKER_RATE_HZ``) follow in :func:`configuration_from_parameters`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, make_dataclass
import os
from typing import Any, Iterable, Mapping

import numpy as np

from mount_analysis.load_settings import load_settings, LoadSettings
from mount_analysis.modal import complex_modes, RIGID_FRACTION, undamped_modes
from mount_analysis.model import Body, Mount, MountingSystem
from mount_analysis.parameter_files import default_config_path, load_parameters_file
from mount_analysis.parameter_files import NODE_NAME, parameters_from_yaml, parameters_to_yaml
from mount_analysis.parameter_specs import finite_norm, ParameterError, ParameterSpec
from mount_analysis.parameter_table import DYNAMIC_MOUNT_FIELDS, GLOBAL_PARAMETERS, GLOBAL_SPECS
from mount_analysis.parameter_table import MAX_MOUNTS, MOUNT_FIELDS, MOUNT_NAMES_SPEC, mount_of
from mount_analysis.parameter_table import mount_parameter_name, mount_specs, spec_of
from mount_analysis.parameter_table import AMPLITUDE_MOUNT_FIELDS, MIN_MARKER_RATE_HZ
from mount_analysis.state_bounds import check_state_space

__all__ = [
    'AnalysisSettings', 'Configuration', 'DYNAMIC_MOUNT_FIELDS', 'configuration_from_parameters',
    'default_config_path', 'GLOBAL_PARAMETERS', 'load_configuration', 'load_parameters_file',
    'MAX_MOUNTS', 'MOUNT_FIELDS', 'mount_of', 'mount_parameter_name', 'mount_specs',
    'NODE_NAME', 'NodeSettings', 'ParameterError', 'parameters_from_configuration',
    'parameters_from_yaml', 'parameters_to_yaml', 'ParameterSpec', 'SETTINGS_GROUPS',
    'settings_classes', 'spec_of',
    'VisualizationSettings',
]

HEAVY_MASS_KG = 2000.0
STIFF_MOUNT_N_PER_M = 1e9


@dataclass(frozen=True)
class AnalysisSettings:
    """Settings of the analyses that are not part of the physical model."""

    tolerance: float = 0.01
    band_hz: tuple[float, float] = (1.0, 50.0)
    points: int = 400
    allow_rigid_body_modes: bool = False
    evaluation_hz: float = 0.0
    torque_amplitude_nm: float = 0.0

    def band_omega(self) -> np.ndarray:
        """Return the analysis band as ``points`` log-spaced angular frequencies (rad/s)."""
        low, high = self.band_hz
        return 2.0 * np.pi * np.geomspace(low, high, self.points)


NODE_SPECS = tuple(spec for spec in GLOBAL_PARAMETERS if spec.node_only)
_PYTHON_TYPES = {'double': float, 'integer': int, 'bool': bool, 'string': str,
                 'double_array': tuple[float, ...], 'string_array': tuple[str, ...]}


def _typed(spec: ParameterSpec, value: Any) -> Any:
    """Return a checked value as its spec's Python type (an array as a tuple)."""
    if spec.kind.endswith('_array'):
        return tuple(value)
    return _PYTHON_TYPES[spec.kind](value)


def _group_and_field(name: str) -> tuple[str, str]:
    """Return (group, field) of a node setting: ``publish.decimation`` -> publish, decimation."""
    group, _, rest = name.partition('.')
    return (group, rest) if rest else ('', name)


def settings_classes(specs: Iterable[ParameterSpec]) -> dict[str, type]:
    """
    Return one frozen dataclass per group of settings, generated from their specs.

    The settings ``publish.decimation`` and ``publish.mount_forces`` make a
    ``PublishSettings`` with the typed fields ``decimation: int`` and ``mount_forces: bool``
    (defaults from the table), as generate_parameter_library generates a struct per namespace.

    Parameters
    ----------
    specs : iterable of ParameterSpec
        The settings, named ``group.field`` (or ``field`` for no group).

    Returns
    -------
    dict of str to type
        The class of each group by its name.

    """
    fields_of: dict[str, list[tuple[str, Any, Any]]] = {}
    for spec in specs:
        group, name = _group_and_field(spec.name)
        if group:
            fields_of.setdefault(group, []).append(
                (name, _PYTHON_TYPES[spec.kind], field(default=_typed(spec, spec.default))))
    classes = {group: make_dataclass(f'{group.capitalize()}Settings', entries, frozen=True)
               for group, entries in fields_of.items()}
    for generated in classes.values():
        generated.__module__ = __name__
    return classes


SETTINGS_GROUPS = settings_classes(NODE_SPECS)
# Each generated class is a name of this module too, so that its instances pickle (the worker).
globals().update({group.__name__: group for group in SETTINGS_GROUPS.values()})
VisualizationSettings = SETTINGS_GROUPS['visualization']


def _node_defaults() -> dict[str, Any]:
    return {spec.name: spec.default for spec in NODE_SPECS}


@dataclass(frozen=True)
class NodeSettings:
    """
    The node-only settings (``node_only`` specs), by name and as typed attributes.

    ``settings['publish.decimation']`` is the checked value of a parameter;
    ``settings.publish.decimation`` is the same as the type of its kind, in its group's class
    of :data:`SETTINGS_GROUPS`, and a setting without a group is an attribute itself
    (``settings.frame_id``). Both are generated from the parameter table: a new node setting
    is one more ``ParameterSpec`` there.
    """

    values: Mapping[str, Any] = field(default_factory=_node_defaults)

    def __post_init__(self) -> None:
        """Build the typed attributes from the values."""
        grouped: dict[str, dict[str, Any]] = {}
        for spec in NODE_SPECS:
            group, name = _group_and_field(spec.name)
            value = _typed(spec, self.values[spec.name])
            if group:
                grouped.setdefault(group, {})[name] = value
            else:
                object.__setattr__(self, name, value)
        for group, values in grouped.items():
            object.__setattr__(self, group, SETTINGS_GROUPS[group](**values))

    def __getitem__(self, name: str) -> Any:
        """Return the value of the node-only parameter ``name``."""
        return self.values[name]

    def __reduce__(self) -> tuple[type, tuple[dict[str, Any]]]:
        """Pickle the values only; the typed attributes are built again from them."""
        return NodeSettings, (dict(self.values),)


@dataclass(frozen=True)
class Configuration:
    """
    A validated parameter set: the model, the analysis settings and the node settings.

    The node settings are read as typed attributes generated from the parameter table,
    ``config.node.publish.decimation``, ``config.node.frame_id`` (see :class:`NodeSettings`).
    """

    system: MountingSystem
    settings: AnalysisSettings
    node: NodeSettings = field(default_factory=NodeSettings)
    warnings: tuple[str, ...] = field(default=())
    loads: LoadSettings = field(default_factory=LoadSettings)


# -- rules between parameters ----------------------------------------------------------------


def _fmt(values: Iterable[float]) -> str:
    return '[' + ', '.join(f'{v:.4g}' for v in values) + ']'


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


def _torque_axis(values: list[float]) -> np.ndarray:
    norm = finite_norm(values)
    if norm == 0.0:
        raise ParameterError('excitation.torque_axis', 'must not be the zero vector')
    scale = max(abs(v) for v in values)
    axis = np.array([v / scale for v in values])
    return axis / np.linalg.norm(axis)


def _mount_names(params: Mapping[str, Any]) -> list[str]:
    names = MOUNT_NAMES_SPEC.read(params)
    if not names:
        raise ParameterError('mount_names', 'needs at least one mount')
    seen = set()
    for name in names:
        if name in seen:
            raise ParameterError('mount_names', f'{name!r} appears twice')
        seen.add(name)
    return names


def _mount(params: Mapping[str, Any], name: str, warnings: list[str]) -> Mount:
    values = {}
    for spec in mount_specs(name):
        if spec.default is None and params.get(spec.name) is None:
            raise ParameterError(spec.name, f'is missing (mount {name!r} is listed in '
                                 'mount_names)')
        vector = spec.read(params)
        field_name = spec.name.rsplit('.', 1)[-1]
        if field_name in AMPLITUDE_MOUNT_FIELDS:
            values[field_name] = vector if field_name == 'decoupler_gap_m' \
                else np.array(vector, dtype=float)
        elif field_name in DYNAMIC_MOUNT_FIELDS:
            values[field_name] = np.array(vector, dtype=float)
        else:
            values[field_name] = np.array(vector) if vector else None
    if len(values['maxwell_stiffness']) != len(values['maxwell_damping']):
        raise ParameterError(mount_parameter_name(name, 'maxwell_damping'),
                             f'must have as many elements as maxwell_stiffness '
                             f'({len(values["maxwell_stiffness"])}), got '
                             f'{len(values["maxwell_damping"])}')
    if values['decoupler_gap_m'] > 0.0 and not len(values['track']):
        warnings.append(f'{mount_parameter_name(name, "decoupler_gap_m")}: mount {name!r} has no '
                        'track for the decoupler to bypass: it changes nothing')
    if np.max(values['stiffness']) > STIFF_MOUNT_N_PER_M:
        warnings.append(f'{mount_parameter_name(name, "stiffness")}: '
                        f'{np.max(values["stiffness"]):.3g} N/m is unusually stiff for a '
                        'mount (N/m expected, not N/mm?)')
    return Mount(name=name, position=values['position'],
                 orientation_deg=values['orientation_deg'], stiffness=values['stiffness'],
                 damping=values['damping'], damper_position=values['damper_position'],
                 damper_orientation_deg=values['damper_orientation_deg'],
                 maxwell_stiffness=values['maxwell_stiffness'],
                 maxwell_damping=values['maxwell_damping'], track=values['track'],
                 decoupler_gap_m=values['decoupler_gap_m'], payne=values['payne'])


def _other_parameter_warnings(params: Mapping[str, Any], names: list[str]) -> list[str]:
    """Check the parameters of mounts not listed (dormant); warn about them and unknowns."""
    warnings = []
    for name in sorted(set(params)):
        found = mount_of(name)
        if name in GLOBAL_SPECS or (found is not None and found[0] in names):
            continue
        spec = spec_of(name)
        if spec is None:
            warnings.append(f'{name}: unknown parameter; ignored')
        else:
            if params[name] is not None:
                spec.check(params[name])
            warnings.append(f'{name}: mount {found[0]!r} is not in mount_names; ignored '
                            '(dormant)')
    return warnings


def check_model(system: MountingSystem, allow_rigid: bool) -> None:
    """
    Refuse a model whose matrices or modes are not finite, or (unless allowed) with rigid modes.

    The augmented state space (the mounts' Maxwell branches and tracks) must also keep the
    bounds of :func:`mount_analysis.state_bounds.check_state_space`.

    Raises
    ------
    ParameterError
        Naming ``mounts`` (or ``body.mass`` for a mass matrix that cannot be inverted).

    """
    matrices = system.matrices()
    for label, matrix in (('M', matrices.M), ('K', matrices.K), ('C', matrices.C)):
        if not np.all(np.isfinite(matrix)):
            raise ParameterError('mounts', f'the model\'s {label} matrix is not finite')
    check_state_space(system)
    try:
        modes = undamped_modes(matrices.M[None], matrices.K[None])
        damped = complex_modes(matrices.M[None], matrices.K[None], matrices.C[None])
    except np.linalg.LinAlgError as error:
        raise ParameterError('mounts', f'the model has no modes ({error})') from None
    eigenvalues = modes.eigenvalues[0]
    if not (np.all(np.isfinite(eigenvalues)) and np.all(np.isfinite(damped.poles))):
        raise ParameterError('mounts', 'the model\'s modes are not finite')
    scale = max(float(np.max(np.abs(eigenvalues))), 1e-300)
    zero = eigenvalues <= RIGID_FRACTION * scale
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
    value = {name: spec.read(params) for name, spec in GLOBAL_SPECS.items()
             if name != 'mount_names'}
    mass = value['body.mass']
    if mass > HEAVY_MASS_KG:
        warnings.append(f'body.mass: {mass:g} kg is unusually heavy for a powertrain')
    inertia = _inertia(value['body.inertia'])
    axis = _torque_axis(value['excitation.torque_axis'])
    band = value['analysis.band_hz']
    if not band[0] < band[1]:
        raise ParameterError('analysis.band_hz', f'must be low < high, got {_fmt(band)}')
    rate = value['visualization.rate_hz']
    if 0.0 < rate < MIN_MARKER_RATE_HZ:
        raise ParameterError('visualization.rate_hz', f'must be 0 (off) or at least '
                             f'{MIN_MARKER_RATE_HZ:g} Hz, got {rate:g}')
    names = _mount_names(params)
    mounts = tuple(_mount(params, name, warnings) for name in names)
    warnings.extend(_other_parameter_warnings(params, names))
    rayleigh = value['damping.rayleigh']
    system = MountingSystem(Body(mass, inertia), mounts, axis, value['damping.model'],
                            (rayleigh[0], rayleigh[1]))
    allow_rigid = value['analysis.allow_rigid_body_modes']
    check_model(system, allow_rigid)
    return Configuration(
        system=system,
        settings=AnalysisSettings(value['tra.tolerance'], (band[0], band[1]),
                                  value['analysis.points'], allow_rigid,
                                  value['analysis.evaluation_hz'],
                                  value['analysis.torque_amplitude_nm']),
        node=NodeSettings({spec.name: value[spec.name] for spec in NODE_SPECS}),
        warnings=tuple(warnings),
        loads=load_settings(value),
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
    }
    params.update({name: list(value) if isinstance(value, (list, tuple)) else value
                   for name, value in config.node.values.items()
                   if name != 'simulation.operating_amplitude_m' or value})  # when used
    params.update(config.loads.parameters())
    params['mount_names'] = system.mount_names
    if settings.evaluation_hz:  # written only when used: documents of static mounts unchanged
        params['analysis.evaluation_hz'] = float(settings.evaluation_hz)
    if settings.torque_amplitude_nm:  # written only when used, like evaluation_hz
        params['analysis.torque_amplitude_nm'] = float(settings.torque_amplitude_nm)
    for mount in system.mounts:
        values = {
            'position': mount.position, 'orientation_deg': mount.orientation_deg,
            'stiffness': mount.stiffness, 'damping': mount.damping,
            'damper_position': mount.damper_position,
            'damper_orientation_deg': mount.damper_orientation_deg,
        }
        for field_name in DYNAMIC_MOUNT_FIELDS:  # written only when used
            if len(getattr(mount, field_name)):
                values[field_name] = getattr(mount, field_name)
        if mount.decoupler_gap_m:  # the amplitude models, written only when used
            params[mount_parameter_name(mount.name, 'decoupler_gap_m')] = \
                float(mount.decoupler_gap_m)
        if len(mount.payne):
            values['payne'] = mount.payne
        for field_name, value in values.items():
            name = mount_parameter_name(mount.name, field_name)
            params[name] = [] if value is None else [float(v) for v in value]
    return params


def load_configuration(path: str | os.PathLike) -> Configuration:
    """Read and validate a parameters file."""
    return configuration_from_parameters(load_parameters_file(path))
