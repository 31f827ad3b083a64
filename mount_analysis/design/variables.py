"""
Design variables of decouple and identify: names, bounds, ties, and their batched application.

A design variable is one scalar of the parameter set, named like the flat parameters with an
element index, or a derived scalar of one mount:

- ``body.mass``, ``body.inertia[i]`` (i = 0..5: Ixx, Iyy, Izz, Ixy, Ixz, Iyz),
  ``damping.rayleigh[i]`` (alpha, beta);
- ``mounts.<m>.<field>[i]`` (i = 0..2) with field one of ``position``, ``orientation_deg``,
  ``stiffness``, ``damping``, ``damper_position``, ``damper_orientation_deg`` (a damper field of
  a mount without one starts from the spring's value and makes the damper separate);
- ``mounts.<m>.track[i]`` (k_t, c_t, m_t of a mount with an inertia track) and
  ``mounts.<m>.maxwell_stiffness[j]``, ``mounts.<m>.maxwell_damping[j]`` (its Maxwell
  branches; a track resonance moved by +-10 % is m_t = -17%:+23%);
- ``mounts.<m>.stiffness_ratio`` (L_k = k_a/k_b; k_a and k_c/k_b stay fixed),
  ``mounts.<m>.damping_ratio`` (L_c = c_a/c_b; c_a and c_c/c_b stay fixed),
  ``mounts.<m>.stiffness_scale`` and ``mounts.<m>.damping_scale`` (factors on all three rates,
  1 for the current design).

A specification string either varies a variable or ties it to another one:

- ``NAME=LOW:HIGH``: vary within absolute bounds (SI units: m, deg, N/m, N s/m, kg, kg m^2);
  an endpoint written as a signed percentage is relative to the current value
  (``NAME=-5%:+5%``);
- ``NAME~5%`` (relative) or ``NAME~0.01`` (absolute): vary within +-that of the current value;
- ``NAME``: vary within the default range of its kind
  (:data:`mount_analysis.design.specs.DEFAULT_RANGES`);
- ``NAME=OTHER`` or ``NAME=-OTHER``: tie NAME to another variable (varied or not), equal or
  negated; a tied variable is not free and follows its source exactly.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from typing import Any, Sequence

import numpy as np

from mount_analysis.design.specs import bounds, BRANCH_FIELDS, DesignError, is_tie, split_spec
from mount_analysis.model import DesignArrays
from mount_analysis.params import Configuration, parameters_from_configuration, spec_of

INERTIA_ENTRIES = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))
MOUNT_VECTOR_FIELDS = ('position', 'orientation_deg', 'stiffness', 'damping',
                       'damper_position', 'damper_orientation_deg')
TRACK_UNITS = ('N/m', 'N s/m', 'kg')
MOUNT_SCALAR_FIELDS = ('stiffness_ratio', 'damping_ratio', 'stiffness_scale', 'damping_scale')
UNITS = {
    'mass': 'kg', 'inertia': 'kg m^2', 'position': 'm', 'damper_position': 'm',
    'orientation_deg': 'deg', 'damper_orientation_deg': 'deg', 'stiffness': 'N/m',
    'damping': 'N s/m', 'stiffness_ratio': '1', 'damping_ratio': '1', 'stiffness_scale': '1',
    'damping_scale': '1', 'maxwell_stiffness': 'N/m', 'maxwell_damping': 'N s/m',
}
PARAMETER_OF_KIND = {'mass': 'body.mass', 'inertia': 'body.inertia',
                     'rayleigh': 'damping.rayleigh',
                     **{kind: f'mounts.m.{kind}' for kind in MOUNT_VECTOR_FIELDS + BRANCH_FIELDS}}
BOUND_SNAP = 1e-9

_NAME = r'[A-Za-z][A-Za-z0-9_]*'
_VARIABLE_PATTERNS = (
    re.compile(r'^body\.(?P<kind>mass)$'),
    re.compile(r'^body\.(?P<kind>inertia)\[(?P<index>\d+)\]$'),
    re.compile(r'^damping\.(?P<kind>rayleigh)\[(?P<index>\d+)\]$'),
    re.compile(rf'^mounts\.(?P<mount>{_NAME})\.(?P<kind>{"|".join(MOUNT_VECTOR_FIELDS)})'
               r'\[(?P<index>\d+)\]$'),
    re.compile(rf'^mounts\.(?P<mount>{_NAME})\.(?P<kind>{"|".join(BRANCH_FIELDS)})'
               r'\[(?P<index>\d+)\]$'),
    re.compile(rf'^mounts\.(?P<mount>{_NAME})\.(?P<kind>{"|".join(MOUNT_SCALAR_FIELDS)})$'),
)


@dataclass(frozen=True)
class Variable:
    """
    One scalar design variable.

    Attributes
    ----------
    name : str
        Its name, e.g. ``mounts.m1.position[2]``.
    kind : str
        'mass', 'inertia', 'rayleigh', a mount vector field or a mount scalar field.
    mount : int or None
        Index of the mount (mount variables).
    index : int or None
        Element index (vector variables).
    unit : str

    """

    name: str
    kind: str
    mount: int | None = None
    index: int | None = None
    unit: str = '1'


@dataclass(frozen=True)
class FreeVariable:
    """A varied variable with its bounds and current value."""

    variable: Variable
    low: float
    high: float
    old: float

    @property
    def scale(self) -> float:
        """Return the half-width of the bounds: the unit of change of this variable."""
        return 0.5 * (self.high - self.low)


@dataclass(frozen=True)
class Tie:
    """A tied variable: value = sign * (free variable ``source`` or the constant ``constant``)."""

    variable: Variable
    source_name: str
    sign: float
    source: int | None
    constant: float
    old: float


def parse_variable(name: str, config: Configuration) -> Variable:
    """
    Parse a variable name against a configuration.

    Raises
    ------
    DesignError
        Unknown form, unknown mount or element index out of range.

    """
    name = name.strip()
    for pattern in _VARIABLE_PATTERNS:
        match = pattern.match(name)
        if match:
            break
    else:
        raise DesignError(name, 'is not a design variable (expected e.g. body.mass, '
                          'body.inertia[0], mounts.<name>.position[2], '
                          'mounts.<name>.stiffness_ratio)')
    groups = match.groupdict()
    kind = groups['kind']
    mount = None
    if groups.get('mount') is not None:
        names = config.system.mount_names
        if groups['mount'] not in names:
            raise DesignError(name, f'no mount named {groups["mount"]!r} (mounts: '
                              f'{", ".join(names)})')
        mount = names.index(groups['mount'])
    index = None
    if groups.get('index') is not None:
        index = int(groups['index'])
        length = {'inertia': 6, 'rayleigh': 2}.get(kind, 3)
        if kind in BRANCH_FIELDS:
            length = len(getattr(config.system.mounts[mount], kind))
            if length == 0:
                raise DesignError(name, f'mount {groups["mount"]!r} has no {kind} to vary')
        if index >= length:
            raise DesignError(name, f'element index {index} out of range 0..{length - 1}')
    unit = TRACK_UNITS[index] if kind == 'track' else UNITS.get(
        kind, '1/s' if index == 0 else 's')
    return Variable(name, kind, mount, index, unit)


def current_value(variable: Variable, config: Configuration) -> float:
    """Return the variable's value in the configuration (1 for a scale)."""
    system = config.system
    kind = variable.kind
    if kind == 'mass':
        return float(system.body.mass)
    if kind == 'inertia':
        return float(system.body.components()[variable.index])
    if kind == 'rayleigh':
        return float(system.rayleigh[variable.index])
    mount = system.mounts[variable.mount]
    if kind in ('stiffness_scale', 'damping_scale'):
        return 1.0
    if kind in ('stiffness_ratio', 'damping_ratio'):
        rates = mount.stiffness if kind == 'stiffness_ratio' else mount.damping
        if rates[1] <= 0.0:
            raise DesignError(variable.name, f'is undefined: the mount\'s b rate is '
                              f'{rates[1]:g}')
        return float(rates[0] / rates[1])
    vector = {'damper_position': mount.effective_damper_position,
              'damper_orientation_deg': mount.effective_damper_orientation_deg}.get(
        kind, getattr(mount, kind, None))
    return float(vector[variable.index])


def _check_parameter_range(spec: str, variable: Variable, low: float, high: float) -> None:
    """Refuse bounds outside the range of the parameter the variable is an element of."""
    rules = spec_of(PARAMETER_OF_KIND.get(variable.kind, ''))
    allowed = None if rules is None else rules.element_bounds(variable.index or 0)
    if allowed is not None and not allowed[0] <= low <= high <= allowed[1]:
        raise DesignError(spec, f'bounds {low:g}:{high:g} leave the allowed range '
                          f'{allowed[0]:g} to {allowed[1]:g} {variable.unit} of the parameter')


class DesignProblem:
    """
    Free variables, ties and their application to a configuration, for whole batches.

    Parameters
    ----------
    config : Configuration
        The current design.
    specs : sequence of str
        Variable specifications (see the module docstring).

    Raises
    ------
    DesignError
        On any unusable specification: unknown names, bad bounds, a variable given twice,
        ties to themselves, in a cycle, between different units, or of a varied variable.

    """

    def __init__(self, config: Configuration, specs: Sequence[str]) -> None:
        self.config = config
        self.base = config.system.design()
        parsed = [split_spec(spec) for spec in specs]
        seen: dict[str, str] = {}
        for item in parsed:
            if item.name in seen:
                raise DesignError(item.name, f'is given twice ({seen[item.name]!r} and '
                                  f'{item.text!r})')
            seen[item.name] = item.text
        free: list[FreeVariable] = []
        tie_specs: list[tuple[Variable, str, float]] = []
        for item in parsed:
            variable = parse_variable(item.name, config)
            if is_tie(item.rhs):
                source = item.rhs
                sign = 1.0
                if source[:1] in '+-':
                    sign = -1.0 if source[0] == '-' else 1.0
                    source = source[1:].strip()
                source_variable = parse_variable(source, config)
                if source_variable.name == variable.name:
                    raise DesignError(item.text, 'ties a variable to itself')
                if source_variable.unit != variable.unit:
                    raise DesignError(item.text, f'ties {variable.unit} to '
                                      f'{source_variable.unit}')
                tie_specs.append((variable, source_variable.name, sign))
            else:
                value = current_value(variable, config)
                low, high = bounds(item.text, variable.kind, value, item.rhs,
                                   item.plus_minus)
                _check_parameter_range(item.text, variable, low, high)
                free.append(FreeVariable(variable, low, high, value))
        self.free: tuple[FreeVariable, ...] = tuple(free)
        self.ties: tuple[Tie, ...] = self._resolve_ties(tie_specs)
        self.variables: tuple[Variable, ...] = (
            tuple(f.variable for f in self.free) + tuple(t.variable for t in self.ties))
        self._check_combinations()

    def _resolve_ties(self, tie_specs: list[tuple[Variable, str, float]]) -> tuple[Tie, ...]:
        free_index = {f.variable.name: i for i, f in enumerate(self.free)}
        direct = {variable.name: (source, sign) for variable, source, sign in tie_specs}
        ties = []
        for variable, source, sign in tie_specs:
            chain = [variable.name]
            while source in direct:
                if source in chain:
                    raise DesignError(variable.name, 'ties form a cycle: '
                                      + ' = '.join(chain + [source]))
                chain.append(source)
                source, extra = direct[source]
                sign *= extra
            index = free_index.get(source)
            constant = 0.0
            if index is None:
                constant = current_value(parse_variable(source, self.config), self.config)
            ties.append(Tie(variable, source, sign, index, constant,
                            current_value(variable, self.config)))
        return tuple(ties)

    def _check_combinations(self) -> None:
        by_mount: dict[tuple[int, str], list[str]] = {}
        for variable in self.variables:
            if variable.mount is None:
                continue
            if variable.kind in ('stiffness', 'damping') and variable.index in (1, 2):
                by_mount.setdefault((variable.mount, variable.kind), []).append(variable.name)
            if variable.kind in ('stiffness_ratio', 'damping_ratio'):
                rates = variable.kind.split('_')[0]
                by_mount.setdefault((variable.mount, rates), []).append(variable.name)
        for names in by_mount.values():
            if len(names) > 1 and any(name.endswith('_ratio') for name in names):
                raise DesignError(names[0], 'a rate ratio fixes the b and c rates: do not '
                                  'also vary ' + ', '.join(names[1:]))

    # -- vectors ---------------------------------------------------------------------------

    @property
    def size(self) -> int:
        """Return the number of free variables."""
        return len(self.free)

    def _of_free(self, attribute: str) -> np.ndarray:
        """Return one attribute of every free variable, shape (n,)."""
        return np.array([getattr(free, attribute) for free in self.free])

    lower = property(lambda self: self._of_free('low'), doc='Lower bounds (n,).')
    upper = property(lambda self: self._of_free('high'), doc='Upper bounds (n,).')
    old = property(lambda self: self._of_free('old'), doc='Current values (n,).')
    scale = property(lambda self: self._of_free('scale'), doc="The bounds' half-widths (n,).")

    def final_values(self, u: np.ndarray) -> np.ndarray:
        """
        Return the free values of a solver's scaled changes u = (x - old) / scale, (n,).

        Values within 1e-9 of the range from a bound (solvers stop just inside bounds) are
        that bound exactly.
        """
        values = np.clip(self.old + u * self.scale, self.lower, self.upper)
        near = BOUND_SNAP * (self.upper - self.lower)
        values = np.where(values - self.lower <= near, self.lower, values)
        return np.where(self.upper - values <= near, self.upper, values)

    def all_values(self, x: np.ndarray) -> np.ndarray:
        """Return the values of every variable (free, then tied) for free values x (S, n)."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        columns = [x[:, i] for i in range(self.size)]
        for tie in self.ties:
            source = (x[:, tie.source] if tie.source is not None
                      else np.full(x.shape[0], tie.constant))
            columns.append(-source if tie.sign < 0.0 else source.copy())
        return np.stack(columns, axis=-1) if columns else np.zeros((x.shape[0], 0))

    def designs(self, x: np.ndarray) -> DesignArrays:
        """Return the batch of designs for free values x, shape (S, n)."""
        values = self.all_values(x)
        return apply_values(self.base, self.variables, values, self._separate_dampers())

    def _separate_dampers(self) -> frozenset[tuple[int, str]]:
        """(mount, field) of damper fields that do not follow the spring."""
        separate = set()
        for j, mount in enumerate(self.config.system.mounts):
            if mount.damper_position is not None:
                separate.add((j, 'damper_position'))
            if mount.damper_orientation_deg is not None:
                separate.add((j, 'damper_orientation_deg'))
        for variable in self.variables:
            if variable.kind in ('damper_position', 'damper_orientation_deg'):
                separate.add((variable.mount, variable.kind))
        return frozenset(separate)

    def parameters(self, x: np.ndarray) -> dict[str, Any]:
        """Return the full flat parameter mapping of the design with free values x (n,)."""
        params = parameters_from_configuration(self.config)
        params.update(self.parameter_changes(x))
        return params

    def parameter_changes(self, x: np.ndarray) -> dict[str, Any]:
        """Return the flat parameters (whole values) that the free values x (n,) set."""
        design = self.designs(np.asarray(x, dtype=float)[None])
        return parameter_changes(self.config, self.variables, design, 0)


def parameter_changes(config: Configuration, variables: Sequence[Variable],
                      design: DesignArrays, row: int) -> dict[str, Any]:
    """
    Return the flat parameters (whole values) that ``variables`` set in design ``row``.

    Parameters
    ----------
    config : Configuration
        The design the variables were parsed against (its mount names).
    variables : sequence of Variable
        The variables set.
    design : DesignArrays
        A batch made by :func:`apply_values` from ``config``.
    row : int
        The design of the batch.

    """
    changes: dict[str, Any] = {}
    names = config.system.mount_names
    for variable in variables:
        kind = variable.kind
        if kind == 'mass':
            changes['body.mass'] = float(design.mass[row])
        elif kind == 'inertia':
            changes['body.inertia'] = [float(design.inertia[row][i, j])
                                       for i, j in INERTIA_ENTRIES]
        elif kind == 'rayleigh':
            changes['damping.rayleigh'] = [float(v) for v in design.rayleigh[row]]
        else:
            field_name = kind.split('_')[0] if kind in MOUNT_SCALAR_FIELDS else kind
            name = f'mounts.{names[variable.mount]}.{field_name}'
            values = getattr(design, field_name)[row, variable.mount]
            if field_name in BRANCH_FIELDS[:2]:  # without the padding of shorter lists
                values = values[:design.branch_counts[variable.mount]]
            changes[name] = [float(v) for v in values]
    return changes


def apply_values(base: DesignArrays, variables: Sequence[Variable], values: np.ndarray,
                 separate_dampers: frozenset[tuple[int, str]] = frozenset()) -> DesignArrays:
    """
    Return a batch of designs: ``base`` (N = 1) with ``values`` (S, len(variables)) set.

    Element variables are set first; dampers that follow their spring (not in
    ``separate_dampers``) then take the spring's position and orientation; rate ratios then
    set the b and c rates from the a rate; scales multiply last.
    """
    count = values.shape[0]
    arrays = {name: np.repeat(getattr(base, name), count, axis=0)
              for name in ('mass', 'inertia', 'rayleigh') + MOUNT_VECTOR_FIELDS + BRANCH_FIELDS}
    derived = []
    for k, variable in enumerate(variables):
        column = values[:, k]
        kind = variable.kind
        if kind == 'mass':
            arrays['mass'][:] = column
        elif kind == 'inertia':
            i, j = INERTIA_ENTRIES[variable.index]
            arrays['inertia'][:, i, j] = column
            arrays['inertia'][:, j, i] = column
        elif kind == 'rayleigh':
            arrays['rayleigh'][:, variable.index] = column
        elif kind in MOUNT_VECTOR_FIELDS + BRANCH_FIELDS:
            arrays[kind][:, variable.mount, variable.index] = column
        else:
            derived.append((variable, column))
    for j in range(len(base.mount_names)):
        for field_name in ('position', 'orientation_deg'):
            damper = 'damper_' + field_name
            if (j, damper) not in separate_dampers:
                arrays[damper][:, j] = arrays[field_name][:, j]
    for variable, column in sorted(derived, key=lambda item: item[0].kind.endswith('_scale')):
        rates = arrays[variable.kind.split('_')[0]]
        j = variable.mount
        if variable.kind.endswith('_ratio'):
            base_rates = getattr(base, variable.kind.split('_')[0])[0, j]
            c_over_b = base_rates[2] / base_rates[1]
            rates[:, j, 1] = rates[:, j, 0] / column
            rates[:, j, 2] = rates[:, j, 1] * c_over_b
        else:
            rates[:, j] *= column[:, None]
    return replace(base, torque_axis=np.repeat(base.torque_axis, count, axis=0), **arrays)
