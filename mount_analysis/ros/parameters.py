"""
Declare, read and validate the node's ROS 2 parameters (the specs live in params).

Start-up
    Every parameter of :data:`params.GLOBAL_PARAMETERS`, and :func:`params.mount_specs` of each
    mount in ``mount_names``, is declared with a descriptor (type, description with units,
    read-only for ``torque_qos``). The defaults come from a base parameter set:

    - when the overrides (``--params-file``, ``-p``) set ``mount_names`` they describe an engine
      of their own and the base is the specs' defaults: the node then holds exactly what the
      CLI reads from the same file;
    - otherwise the base is the built-in default engine (:func:`params.default_config_path`)
      and the overrides tweak it.

    Integer values in a file are accepted for double parameters (the CLI accepts them too).
    The whole set is validated with :func:`params.configuration_from_parameters` before anything
    is declared; a bad value raises :class:`params.ParameterError`.

Runtime changes
    :meth:`NodeParameters.validate` checks the would-be whole set of a change without side
    effects. The node allows undeclared parameters only so that a mount can be added: set
    ``mount_names`` with the new name together with ``mounts.<new>.position`` and
    ``mounts.<new>.stiffness`` (and any other field) in ONE ``set_parameters_atomically`` call.
    Any other undeclared name is rejected. Integers given for double parameters are widened
    to doubles before rclpy checks the types (:func:`widen_numbers`, a pre-set callback), so a
    runtime change accepts what a file accepts. After the change is accepted,
    :meth:`NodeParameters.sync_mounts` declares the new mount's parameters with their
    descriptors (missing optional fields at their defaults) and undeclares the parameters of
    mounts no longer listed.
"""

from __future__ import annotations

import array
from typing import Any, Iterable, Mapping

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node
from rclpy.parameter import Parameter

from mount_analysis.params import Configuration, configuration_from_parameters
from mount_analysis.params import default_config_path, GLOBAL_PARAMETERS, load_parameters_file
from mount_analysis.params import MOUNT_FIELDS, mount_specs, ParameterError, ParameterSpec

KIND_TYPES = {
    'double': Parameter.Type.DOUBLE,
    'integer': Parameter.Type.INTEGER,
    'bool': Parameter.Type.BOOL,
    'string': Parameter.Type.STRING,
    'double_array': Parameter.Type.DOUBLE_ARRAY,
    'string_array': Parameter.Type.STRING_ARRAY,
}
KIND_WORDS = {
    'double': 'a number', 'integer': 'an integer', 'bool': 'true or false',
    'string': 'a string', 'double_array': 'a list of numbers',
    'string_array': 'a list of strings',
}
RANGES = {
    'tra.tolerance': FloatingPointRange(from_value=0.0, to_value=1.0),
    'analysis.points': IntegerRange(from_value=2, to_value=100000, step=1),
}
GLOBAL_SPECS = {spec.name: spec for spec in GLOBAL_PARAMETERS}
FIELD_SPECS = {spec.name: spec for spec in MOUNT_FIELDS}


def mount_of(name: str) -> tuple[str, str] | None:
    """Return (mount, field) of a ``mounts.<mount>.<field>`` name, else None."""
    parts = name.split('.')
    if len(parts) == 3 and parts[0] == 'mounts':
        return parts[1], parts[2]
    return None


def spec_of(name: str) -> ParameterSpec | None:
    """Return the spec of a parameter name of this node, None for any other name."""
    if name in GLOBAL_SPECS:
        return GLOBAL_SPECS[name]
    found = mount_of(name)
    if found is not None and found[1] in FIELD_SPECS:
        return next(s for s in mount_specs(found[0]) if s.name == name)
    return None


def descriptor(spec: ParameterSpec) -> ParameterDescriptor:
    """Return the ROS parameter descriptor of a spec."""
    result = ParameterDescriptor(
        name=spec.name, type=KIND_TYPES[spec.kind].value, description=spec.description,
        read_only=spec.read_only)
    if spec.length is not None:
        result.additional_constraints = f'{spec.length} elements'
        if spec.name.rsplit('.', 1)[-1] in ('damper_position', 'damper_orientation_deg', 'track'):
            result.additional_constraints += ' or none'
    if spec.name in RANGES:
        selected = RANGES[spec.name]
        if isinstance(selected, FloatingPointRange):
            result.floating_point_range = [selected]
        else:
            result.integer_range = [selected]
    return result


def plain(value: Any) -> Any:
    """Return a parameter value as plain Python (lists instead of array.array)."""
    if isinstance(value, (array.array, tuple)):
        return list(value)
    return value


def coerce(spec: ParameterSpec, value: Any) -> Any:
    """
    Return ``value`` in the spec's ROS type (ints become floats for doubles).

    Raises
    ------
    ParameterError
        When the value has another type altogether.

    """
    value = plain(value)
    if value is None:
        return None
    kind = spec.kind
    number = (int, float)
    if kind == 'double' and isinstance(value, number) and not isinstance(value, bool):
        return float(value)
    if kind == 'double_array' and isinstance(value, list) and all(
            isinstance(v, number) and not isinstance(v, bool) for v in value):
        return [float(v) for v in value]
    checks = {
        'integer': lambda: isinstance(value, int) and not isinstance(value, bool),
        'bool': lambda: isinstance(value, bool),
        'string': lambda: isinstance(value, str),
        'string_array': lambda: isinstance(value, list) and all(
            isinstance(v, str) for v in value),
    }
    if kind in checks and checks[kind]():
        return value
    raise ParameterError(spec.name, f'must be {KIND_WORDS[kind]}, got {value!r}')


def widen_numbers(parameters: list[Parameter]) -> list[Parameter]:
    """
    Return the parameters with integers given for our double parameters made doubles.

    rclpy refuses an INTEGER value for a DOUBLE parameter before the node sees the change;
    as a pre-set callback this keeps runtime changes as lenient as parameters files.
    Everything else passes unchanged (a wrong type is still refused by rclpy).
    """
    widened = []
    for parameter in parameters:
        spec = spec_of(parameter.name)
        kind = None if spec is None else KIND_TYPES[spec.kind]
        if kind in (Parameter.Type.DOUBLE, Parameter.Type.DOUBLE_ARRAY) and \
                parameter.type_ in (Parameter.Type.INTEGER, Parameter.Type.INTEGER_ARRAY):
            try:
                parameter = Parameter(parameter.name, kind, coerce(spec, parameter.value))
            except ParameterError:
                pass  # not a number list after all: rclpy reports the type
        widened.append(parameter)
    return widened


def base_parameters(overrides: Mapping[str, Any]) -> dict[str, Any]:
    """Return the base set the declared defaults come from (see the module docstring)."""
    if 'mount_names' in overrides:
        return {}
    try:
        path = default_config_path()
    except FileNotFoundError as error:
        raise ParameterError('mount_names', f'no parameters file with an engine given and '
                             f'{error}') from None
    return load_parameters_file(path)


class NodeParameters:
    """
    The node's parameters: declaration at start-up, validation and mount-set changes.

    Parameters
    ----------
    node : rclpy.node.Node
        Created with ``allow_undeclared_parameters=True`` and
        ``automatically_declare_parameters_from_overrides=False``.

    """

    def __init__(self, node: Node) -> None:
        self._node = node
        self.names: set[str] = set()
        self.declaring = False

    def declare_all(self) -> Configuration:
        """
        Declare every parameter from the base set and the overrides; return the model.

        Raises
        ------
        ParameterError
            For a value of the wrong type or a set that breaks a validation rule.

        """
        overrides = {name: plain(p.value) for name, p in self._node._parameter_overrides.items()}
        flat = {name: coerce(spec_of(name), value)
                for name, value in base_parameters(overrides).items()
                if spec_of(name) is not None}
        for name, value in overrides.items():
            spec = spec_of(name)
            if spec is not None and value is not None:
                flat[name] = coerce(spec, value)
        config = configuration_from_parameters(flat)
        self.declaring = True
        try:
            specs = list(GLOBAL_PARAMETERS)
            for mount in config.system.mount_names:
                specs.extend(mount_specs(mount))
            for spec in specs:
                self._declare(spec, flat.get(spec.name, spec.default))
        finally:
            self.declaring = False
        ignored = sorted(set(overrides) - self.names - {'use_sim_time'})
        if ignored:
            self._node.get_logger().warning(
                'ignoring parameters that are not parameters of this node (or belong to no '
                f'mount in mount_names): {", ".join(ignored)}')
        return config

    def _declare(self, spec: ParameterSpec, value: Any) -> None:
        """Declare one parameter with its descriptor and value (no override lookup)."""
        kind = KIND_TYPES[spec.kind]
        if value is None or value == []:
            self._node.declare_parameter(spec.name, kind, descriptor(spec), ignore_override=True)
            if value == []:
                self._node.set_parameters([Parameter(spec.name, kind, [])])
        else:
            self._node.declare_parameter(spec.name, value, descriptor(spec),
                                         ignore_override=True)
        self.names.add(spec.name)

    def values(self) -> dict[str, Any]:
        """Return the current values of the node's own parameters as a flat mapping."""
        return {name: plain(self._node.get_parameter(name).value) for name in self.names}

    def would_be(self, changes: Iterable[Parameter]) -> dict[str, Any]:
        """
        Return the whole parameter set after ``changes``, restricted to the listed mounts.

        Parameters of this node's kind that are not declared yet (a new mount's) are taken
        from ``changes``; names that are no parameters of this node are left out.
        """
        values = self.values()
        for parameter in changes:
            spec = spec_of(parameter.name)
            if spec is not None:
                values[parameter.name] = coerce(spec, parameter.value)
        listed = values.get('mount_names') or []
        return {name: value for name, value in values.items()
                if mount_of(name) is None or mount_of(name)[0] in listed}

    def validate(self, changes: Iterable[Parameter]) -> Configuration | None:
        """
        Return the model a change would make, None when it touches none of our parameters.

        No side effects.

        Raises
        ------
        ParameterError
            Naming the parameter and the broken rule.

        """
        changes = list(changes)
        own = []
        for parameter in changes:
            if spec_of(parameter.name) is not None:
                own.append(parameter.name)
            elif not self._node.has_parameter(parameter.name):
                raise ParameterError(parameter.name, 'is not a parameter of this node')
        if not own:
            return None
        values = self.would_be(changes)
        # The whole set first: a bad mount_names is reported as such, not as orphaned mounts.
        config = configuration_from_parameters(values)
        listed = config.system.mount_names
        for name in own:
            found = mount_of(name)
            if found is not None and found[0] not in listed:
                raise ParameterError(name, f'mount {found[0]!r} is not in mount_names (to '
                                     'add a mount, set mount_names and its parameters in one '
                                     'set_parameters_atomically call)')
        return config

    def sync_mounts(self, mount_names: Iterable[str]) -> None:
        """Declare the parameters of newly listed mounts and undeclare those of removed ones."""
        listed = set(mount_names)
        declared = {mount_of(name)[0] for name in self.names if mount_of(name) is not None}
        self.declaring = True
        try:
            for name in sorted(self.names):
                found = mount_of(name)
                if found is not None and found[0] not in listed:
                    self._node.undeclare_parameter(name)
                    self.names.discard(name)
            for mount in sorted(listed - declared):
                for spec in mount_specs(mount):
                    value = spec.default
                    if self._node.has_parameter(spec.name):
                        given = self._node.get_parameter(spec.name).value
                        if given is not None:
                            value = coerce(spec, given)
                        self._node.undeclare_parameter(spec.name)
                    self._declare(spec, value)
        finally:
            self.declaring = False
