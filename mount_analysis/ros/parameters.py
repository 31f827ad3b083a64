"""
Declare, read and validate the node's ROS 2 parameters (the rules live in params).

Start-up
    Every parameter of :data:`params.GLOBAL_PARAMETERS`, and :func:`params.mount_specs` of each
    mount in ``mount_names``, is declared with a descriptor derived from its spec: type,
    description with units, the constraints in words, a ``FloatingPointRange`` or
    ``IntegerRange`` where a number has bounds, read-only where the spec says so, and
    ``dynamic_typing`` so that a value of the wrong type reaches the node's own validation,
    which names the parameter and the expected type. The defaults come from a base set:

    - when the overrides (``--params-file``, ``-p``) set ``mount_names`` they describe an engine
      of their own and the base is the specs' defaults: the node then holds exactly what the
      CLI reads from the same file;
    - otherwise the base is the built-in default engine (:func:`params.default_config_path`)
      and the overrides tweak it.

    Parameters of mounts that are not in ``mount_names`` (a ``ros2 param dump`` of a node with
    a removed mount) are declared too, as dormant.

Runtime changes
    :meth:`NodeParameters.validate` (the on-set callback) checks the would-be whole set of a
    change without side effects. :meth:`NodeParameters.apply` (the post-set callback) builds
    the model, gives parameters set before they were declared their descriptors, and logs the
    change. A mount removed from ``mount_names`` keeps its parameters, dormant: they can still
    be set (checked on their own) and listing the name again revives the mount. So every step
    that ``ros2 param set`` and ``ros2 param load`` (one parameter at a time) take is accepted
    when it makes a valid model: set a new mount's ``position`` and ``stiffness`` first, then
    list it (or do both in one ``set_parameters_atomically`` call). Integers given for double
    parameters, empty arrays of any type and numbers or number lists sent as text (what
    ``ros2 param`` makes of ``1e3`` and ``[0.3, 0, -0.1]``) are given the declared type
    before rclpy stores them (:func:`normalise`, a pre-set callback).
"""

from __future__ import annotations

import array
import functools
import re
from typing import Any, Iterable, Mapping

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidTopicNameException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.validate_full_topic_name import validate_full_topic_name

from mount_analysis.parameter_files import load_yaml
from mount_analysis.params import Configuration, configuration_from_parameters
from mount_analysis.params import default_config_path, GLOBAL_PARAMETERS, load_parameters_file
from mount_analysis.params import mount_of, mount_specs, ParameterError, ParameterSpec
from mount_analysis.params import spec_of as _package_spec_of
from mount_analysis.topic_table import NODE_TOPICS

KIND_TYPES = {
    'double': Parameter.Type.DOUBLE,
    'integer': Parameter.Type.INTEGER,
    'bool': Parameter.Type.BOOL,
    'string': Parameter.Type.STRING,
    'double_array': Parameter.Type.DOUBLE_ARRAY,
    'string_array': Parameter.Type.STRING_ARRAY,
}
ARRAY_TYPES = (Parameter.Type.BYTE_ARRAY, Parameter.Type.BOOL_ARRAY,
               Parameter.Type.INTEGER_ARRAY, Parameter.Type.DOUBLE_ARRAY,
               Parameter.Type.STRING_ARRAY)
MAX_LIST_TEXT_CHARS = 10000
SPEC_CACHE_SIZE = 8192  # parameter names whose spec is kept: a 64-mount change sets ~700
NUMBER_TEXT = re.compile(r'^[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?$')


@functools.lru_cache(maxsize=SPEC_CACHE_SIZE)
def spec_of(name: str) -> ParameterSpec | None:
    """Return the spec of a parameter name of this node, None for any other (or bad) name."""
    try:
        return _package_spec_of(name)
    except ParameterError:
        return None


def descriptor(spec: ParameterSpec) -> ParameterDescriptor:
    """Return the ROS parameter descriptor of a spec (see the module docstring)."""
    unit = f' Unit: {spec.unit}.' if spec.unit and spec.unit not in spec.description else ''
    result = ParameterDescriptor(
        name=spec.name, type=KIND_TYPES[spec.kind].value, description=spec.description + unit,
        additional_constraints=spec.rules_text(), read_only=spec.read_only,
        dynamic_typing=True)
    bounds = spec.scalar_bounds()
    if bounds is not None and spec.kind == 'double':
        result.floating_point_range = [FloatingPointRange(
            from_value=float(bounds[0]), to_value=float(bounds[1]), step=0.0)]
    elif bounds is not None:
        result.integer_range = [IntegerRange(
            from_value=int(bounds[0]), to_value=int(bounds[1]), step=1)]
    return result


def plain(value: Any) -> Any:
    """Return a parameter value as plain Python (lists instead of array.array)."""
    if isinstance(value, (array.array, tuple)):
        return list(value)
    return value


def parameter_overrides(node: Node) -> dict[str, Any]:
    """
    Return the node's parameter overrides (``--params-file``, ``-p``) as plain values.

    rclpy has no public accessor for the overrides of a node that declares its parameters
    itself; this is the one place that reads its ``_parameter_overrides`` (a test fails when
    rclpy changes it).
    """
    return {name: plain(parameter.value)
            for name, parameter in node._parameter_overrides.items()}


def normalise(parameters: list[Parameter]) -> list[Parameter]:
    """
    Return the parameters with integers for our doubles made doubles, empty arrays typed.

    rclpy would store an INTEGER given for a DOUBLE parameter as an integer (the parameters
    are dynamically typed), and ``[]`` from the command line arrives as a byte or bool
    array; as a pre-set callback this keeps the stored types the declared ones. Anything
    else passes unchanged, for the validation to report.
    """
    result = []
    for parameter in parameters:
        spec = spec_of(parameter.name)
        kind = None if spec is None else KIND_TYPES[spec.kind]
        value = plain(parameter.value)
        if kind == Parameter.Type.DOUBLE and parameter.type_ in (
                Parameter.Type.INTEGER, Parameter.Type.STRING) and _number(value) is not None:
            parameter = Parameter(parameter.name, kind, _number(value))
        elif kind in ARRAY_TYPES and parameter.type_ in ARRAY_TYPES and not value:
            parameter = Parameter(parameter.name, kind, [])
        elif kind == Parameter.Type.DOUBLE_ARRAY and \
                parameter.type_ == Parameter.Type.INTEGER_ARRAY:
            parameter = Parameter(parameter.name, kind, [float(v) for v in value])
        elif kind == Parameter.Type.DOUBLE_ARRAY and parameter.type_ == Parameter.Type.STRING:
            numbers = _number_list(value)
            if numbers is not None:
                parameter = Parameter(parameter.name, kind, numbers)
        result.append(parameter)
    return result


def _number(value: Any) -> float | None:
    """
    Return a number, or a number ``ros2 param`` sent as text (``'1e3'``), as a float; else None.

    ``ros2 param set`` and ``load`` read values as YAML 1.1, which makes text of ``1e3`` and
    ``5.05e1``; text that YAML 1.1 reads as a number (``'50'``) was quoted, a string on
    purpose, and stays one (to be refused for a number, as the CLI refuses it).
    """
    if isinstance(value, str) and NUMBER_TEXT.match(value) and _yaml11_text(value):
        return float(value)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    return None


def _number_list(text: str) -> list[float] | None:
    """
    Return the numbers of a list written as text (``"[0.3, 0, -0.1]"``), else None.

    ``ros2 param set`` and ``ros2 param load`` send a number as text when YAML does not read
    it as one (``1e3``: YAML 1.1 floats need a dot), and a list that mixes integers and floats
    as a string; a file read by rcl gives the same values as numbers.
    """
    if len(text) > MAX_LIST_TEXT_CHARS:
        return None
    try:
        value = load_yaml(text)
    except ParameterError:
        return None
    if not isinstance(value, list):
        return None
    numbers = [_number(item) for item in value]
    return None if any(number is None for number in numbers) else numbers


def _yaml11_text(text: str) -> bool:
    """Tell whether YAML 1.1 (PyYAML, as ``ros2 param`` uses it) reads ``text`` as a string."""
    try:
        return isinstance(load_yaml(text), str)
    except ParameterError:
        return False


def range_refusals(parameters: Iterable[Parameter]) -> list[str]:
    """
    Return the reasons of the changes that rclpy will refuse for their descriptor.

    rclpy checks a descriptor's range and read-only flag before the node's own validation
    sees the change; the node calls this from its pre-set callback to log those refusals as
    it logs its own.
    """
    reasons = []
    for parameter in parameters:
        spec = spec_of(parameter.name)
        if spec is not None and spec.read_only:
            reasons.append(f'{spec.name}: is read-only (set it at start-up)')
            continue
        bounds = None if spec is None else spec.scalar_bounds()
        if bounds is None or parameter.type_ not in (Parameter.Type.DOUBLE,
                                                     Parameter.Type.INTEGER):
            continue
        try:
            spec.check(parameter.value)
        except ParameterError as error:
            reasons.append(str(error))
    return reasons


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


def listed_only(values: Mapping[str, Any]) -> dict[str, Any]:
    """Return a set without the parameters of dormant mounts (those not in mount_names)."""
    listed = values.get('mount_names') or []
    return {name: value for name, value in values.items()
            if mount_of(name) is None or mount_of(name)[0] in listed}


def describe_change(old: Any, new: Any) -> str:
    """Return ``old -> new`` for a log line, long values cut short."""
    def short(value: Any) -> str:
        text = repr(value)
        return text if len(text) <= 80 else text[:77] + '...'

    return f'{short(old)} -> {short(new)}'


class NodeParameters:
    """
    The node's parameters: declaration at start-up, validation and application of changes.

    Parameters
    ----------
    node : rclpy.node.Node
        Created with ``allow_undeclared_parameters=True`` (so that a new mount's parameters
        can be set) and ``automatically_declare_parameters_from_overrides=False``.

    """

    def __init__(self, node: Node) -> None:
        self._node = node
        self.names: set[str] = set()
        self.declaring = False
        self._applied: dict[str, Any] = {}
        self._listed: list[str] = []
        # The last would-be set validated and its model: applying it does not build it again.
        self._validated: tuple[dict[str, Any], Configuration] | None = None

    def declare_all(self) -> Configuration:
        """
        Declare every parameter from the base set and the overrides; return the model.

        Raises
        ------
        ParameterError
            For a value of the wrong type or a set that breaks a validation rule.

        """
        overrides = parameter_overrides(self._node)
        flat = {name: spec_of(name).check(value)
                for name, value in base_parameters(overrides).items() if spec_of(name)}
        ignored = []
        for name, value in overrides.items():
            spec = _package_spec_of(name)
            if spec is not None and value is None and spec.kind.endswith('array'):
                flat[name] = []  # rcl reads an empty list in a file (a dump's []) as unset
            elif spec is not None and value is not None:
                flat[name] = spec.check(value)
            elif not self._node.has_parameter(name):
                ignored.append(name)
        config = self._checked(flat)
        self.declaring = True
        try:
            for spec in GLOBAL_PARAMETERS:
                self._declare(spec, flat.get(spec.name, spec.default))
            for mount in config.system.mount_names:
                for spec in mount_specs(mount):
                    self._declare(spec, flat.get(spec.name, spec.default))
            for name in sorted(set(flat) - self.names):
                self._declare(spec_of(name), flat[name])
        finally:
            self.declaring = False
        if ignored:
            self._node.get_logger().warning(
                'ignoring parameters that are not parameters of this node: '
                f'{", ".join(sorted(ignored))}')
        self._applied = self.values()
        self._listed = list(config.system.mount_names)
        self._report_dormant()
        return config

    def _declare(self, spec: ParameterSpec, value: Any) -> None:
        """Declare one parameter with its descriptor and value (no override lookup)."""
        if value is None:
            return  # a required field of a dormant mount not given yet: set it later
        if spec.read_only and self._node.has_parameter(spec.name):
            self.names.add(spec.name)  # fixed for the process: kept by a lifecycle cleanup
            return
        self._node.declare_parameter(spec.name, value, descriptor(spec), ignore_override=True)
        if value == []:
            self._node.set_parameters([Parameter(spec.name, KIND_TYPES[spec.kind], [])])
        self.names.add(spec.name)

    def _checked(self, values: Mapping[str, Any]) -> Configuration:
        """Return the model of a whole set, also refusing mounts whose topics cannot exist."""
        config = configuration_from_parameters(listed_only(values))
        for name in config.system.mount_names:
            try:
                for role in ('mount_force', 'mount_local_force'):
                    validate_full_topic_name(self._node.resolve_topic_name(
                        NODE_TOPICS[role].name.format(name)))
            except (InvalidTopicNameException, RuntimeError) as error:
                raise ParameterError('mount_names', f'mount {name!r} makes no valid topic '
                                     f'name ({error})') from None
        return config

    def values(self) -> dict[str, Any]:
        """Return the current values of the node's own parameters as a flat mapping."""
        return {name: plain(self._node.get_parameter(name).value) for name in self.names}

    def dormant(self) -> list[str]:
        """Return the mounts whose parameters are declared but that are not listed."""
        declared = {mount_of(name)[0] for name in self.names if mount_of(name) is not None}
        return sorted(declared - set(self._listed))

    def would_be(self, changes: Iterable[Parameter]) -> dict[str, Any]:
        """
        Return the whole parameter set after ``changes``, each changed value checked.

        Raises
        ------
        ParameterError
            For a parameter that is no parameter of this node, or a value that breaks the
            rules of its own spec (the type included).

        """
        values = self.values()
        for parameter in changes:
            spec = _package_spec_of(parameter.name)
            if spec is not None:
                values[parameter.name] = spec.check(plain(parameter.value))
            elif not self._node.has_parameter(parameter.name):
                raise ParameterError(parameter.name, 'is not a parameter of this node')
        return values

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
        values = self.would_be(changes)
        if not any(spec_of(parameter.name) is not None for parameter in changes):
            return None
        config = self._checked(values)
        self._validated = (listed_only(values), config)
        return config

    def apply(self, changes: Iterable[Parameter]) -> Configuration | None:
        """
        After an accepted change: declare what was set undeclared, log it, return the model.

        Returns None when the change touched none of our parameters.
        """
        changes = list(changes)
        own = [parameter.name for parameter in changes if spec_of(parameter.name) is not None]
        if not own:
            return None
        self._adopt(own)
        values = listed_only(self.values())
        validated, self._validated = self._validated, None
        config = validated[1] if validated is not None and validated[0] == values else \
            configuration_from_parameters(values)
        self._listed = list(config.system.mount_names)
        self._declare_missing_fields(self._listed)
        current = self.values()
        lines = [f'{name}: {describe_change(self._applied.get(name), current.get(name))}'
                 for name in own if self._applied.get(name) != current.get(name)]
        if lines:
            self._node.get_logger().info('parameters changed: ' + '; '.join(lines))
        if 'mount_names' in own:
            self._report_dormant()
        self._applied = current
        return config

    def _adopt(self, names: Iterable[str]) -> None:
        """Give parameters that were set before being declared their descriptors."""
        self.declaring = True
        try:
            for name in names:
                if name not in self.names:
                    value = plain(self._node.get_parameter(name).value)
                    self._node.undeclare_parameter(name)
                    self._declare(spec_of(name), value)
        finally:
            self.declaring = False

    def _declare_missing_fields(self, mount_names: Iterable[str]) -> None:
        """Declare the optional fields a listed mount was given no value for (defaults)."""
        self.declaring = True
        try:
            for mount in mount_names:
                for spec in mount_specs(mount):
                    if spec.name not in self.names:
                        self._declare(spec, spec.default)
        finally:
            self.declaring = False

    def _report_dormant(self) -> None:
        dormant = self.dormant()
        if dormant:
            self._node.get_logger().info(
                f'dormant mounts (not in mount_names; parameters kept, not simulated; list '
                f'them again to revive them): {", ".join(dormant)}')
