"""
The table of parameters: one :class:`ParameterSpec` per parameter, each rule stated once.

:data:`GLOBAL_PARAMETERS` holds the model's, the analyses' and the node's parameters,
:data:`MOUNT_FIELDS` the fields of every ``mounts.<name>.*``. A new parameter is one more entry
here (``node_only=True`` for a setting of the node, read back through ``Configuration.node``);
the validation of files, the node's descriptors and the command line's number types are all
derived from it. The rules that relate parameters to each other live in
:mod:`mount_analysis.params`.
"""

from __future__ import annotations

from mount_analysis.damping_models import DAMPING_MODELS, damping_model_help
from mount_analysis.damping_models import DEFAULT_DAMPING_MODEL
from mount_analysis.parameter_specs import ParameterError, ParameterSpec

MOUNT_NAME_PATTERN = r'[A-Za-z][A-Za-z0-9_]*'
# Mount names become topic names (~/mounts/<name>/force): a letter, then letters, digits or
# underscores, short enough that the topic stays far below rmw's name length limit.
MOUNT_NAME_MAX_CHARS = 63
MAX_MOUNTS = 64
POSITION_M = (-100.0, 100.0)
ANGLE_DEG = (-360.0, 360.0)
MAX_BRANCHES = 16
# The cost budget of a model and its analyses (see mount_analysis.state_bounds): at most this
# many internal states (one per Maxwell branch, one or two per inertia track) in all, every
# time constant of the augmented state space at least MIN_TIME_CONSTANT_S, at most
# MAX_ANALYSIS_POINTS frequencies, and ~/markers off (0) or at least MIN_MARKER_RATE_HZ.
MAX_INTERNAL_STATES = 128
MIN_TIME_CONSTANT_S = 1e-9
MAX_ANALYSIS_POINTS = 10000
MIN_MARKER_RATE_HZ = 0.01
MAX_MARKER_RATE_HZ = 1000.0
DEFAULT_RECORD_DIRECTORY = '~/.ros/mount_analysis'
# Amplitude models: a decoupler half-gap up to 10 mm, a Payne corner amplitude x_c from 1 nm to
# 0.1 m and an exponent from 0.05 to 10 (Kraus's is about 0.5 to 0.7).
DECOUPLER_GAP_MAX_M = 0.01
PAYNE_AMPLITUDE_M = (1e-9, 0.1)
PAYNE_EXPONENT = (0.05, 10.0)
# The node's operating amplitude: up to 0.1 m (the largest Payne corner amplitude).
OPERATING_AMPLITUDE_MAX_M = 0.1

GLOBAL_PARAMETERS: tuple[ParameterSpec, ...] = (
    ParameterSpec('body.mass', 'double', 50.5, 'Powertrain mass (kg).', unit='kg',
                  bounds=(1e-3, 1e5), required=True),
    ParameterSpec('body.inertia', 'double_array', [1.65, 2.43, 2.54, 0.0, 0.0, 0.0],
                  'Inertia tensor entries [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] about the CG in the '
                  'body frame (kg m^2); Ixy is J[0,1] itself, not its negative.', 6,
                  unit='kg m^2', bounds=(-1e5, 1e5), required=True),
    ParameterSpec('excitation.torque_axis', 'double_array', [1.0, 0.0, 0.0],
                  'Crank-torque axis in the body frame (unit vector; normalised).', 3),
    ParameterSpec('mount_names', 'string_array', [],
                  'Names of the mounts; each has parameters mounts.<name>.*.',
                  max_items=MAX_MOUNTS, pattern=MOUNT_NAME_PATTERN,
                  max_chars=MOUNT_NAME_MAX_CHARS, required=True),
    ParameterSpec('damping.model', 'string', DEFAULT_DAMPING_MODEL, damping_model_help(),
                  choices=DAMPING_MODELS.keys()),
    ParameterSpec('damping.rayleigh', 'double_array', [0.0, 0.0],
                  'Rayleigh coefficients [alpha (1/s), beta (s)].', 2,
                  bounds=((0.0, 1e4), (0.0, 1.0))),
    ParameterSpec('tra.tolerance', 'double', 0.01,
                  'Largest decoupling residual (sine of an angle) counted as decoupled; at '
                  'most 0.5 (30 deg: beyond that nothing is decoupled in any useful sense).',
                  bounds=(1e-9, 0.5)),
    ParameterSpec('analysis.band_hz', 'double_array', [1.0, 50.0],
                  'Frequency band of the FRF-based figures [low, high] (Hz).', 2, unit='Hz',
                  bounds=(1e-3, 1e5)),
    ParameterSpec('analysis.points', 'integer', 400,
                  'Number of frequencies (log-spaced) in analysis.band_hz.',
                  bounds=(2, MAX_ANALYSIS_POINTS)),
    ParameterSpec('analysis.evaluation_hz', 'double', 0.0,
                  'Frequency (Hz) at which frequency-dependent mounts enter the TRA residuals '
                  'and modes as K = Re K*, C = Im K* / w; 0: the static limit.', unit='Hz',
                  bounds=(0.0, 1e5)),
    ParameterSpec('analysis.torque_amplitude_nm', 'double', 0.0,
                  'Torque amplitude (N m) at which mounts with amplitude models (decoupler_gap_m, '
                  'payne) are analysed by harmonic balance: the default of frf and tra '
                  '--over-band --torque-amplitude, the report\'s FRF and the bands where the '
                  'TRA verdict holds; 0: linear.', unit='N m', bounds=(0.0, 1e7)),
    ParameterSpec('analysis.allow_rigid_body_modes', 'bool', False,
                  'Accept a stiffness matrix with zero-frequency modes (they are reported).'),
    ParameterSpec('static.gravity', 'double_array', [0.0, 0.0, -9.81],
                  'Gravity in the body frame for the static load case (m/s^2).', 3,
                  unit='m/s^2', bounds=(-1e3, 1e3)),
    ParameterSpec('static.torques', 'double_array', [200.0, -60.0],
                  'Static crank torques about the torque axis, one load case each (N m); '
                  'default: drive 200 N m and coast (engine braking) -60 N m.', unit='N m',
                  bounds=(-1e7, 1e7), max_items=64, may_be_empty=True),
    ParameterSpec('excitation.orders', 'double_array', [],
                  'Engine orders of a run-up (multiples of the crank speed); empty: 1, 2 '
                  'and the firing order (cylinders / 2) of engine.cylinders, else none.',
                  bounds=(1e-3, 1e3), max_items=64, may_be_empty=True),
    ParameterSpec('excitation.torque_amplitude', 'double_array', [1.0],
                  'Crank-torque amplitude of each engine order (N m): one value for all or '
                  'one per order; used when excitation.torque_map is empty.', unit='N m',
                  bounds=(0.0, 1e7), max_items=64),
    ParameterSpec('excitation.torque_map', 'string', '',
                  'CSV file of crank-torque amplitudes: a header "rpm,<order>,...", then rpm '
                  'and the amplitude (N m) of each order; relative paths from the parameters '
                  'file; empty: excitation.torque_amplitude.', max_chars=4096),
    ParameterSpec('engine.cylinders', 'integer', 0,
                  'Number of cylinders of the reciprocating engine (0: no shaking forces).',
                  bounds=(0, 24)),
    ParameterSpec('engine.layout', 'string', 'inline',
                  'Cylinder layout: inline, or v (cylinders alternate between the banks).',
                  choices=('inline', 'v')),
    ParameterSpec('engine.bank_angle_deg', 'double', 90.0,
                  'Angle between the banks of a V engine (deg).', unit='deg',
                  bounds=(0.0, 180.0)),
    ParameterSpec('engine.crank_angles_deg', 'double_array', [],
                  'Throw angle of each cylinder behind throw 1 (deg); empty: the usual '
                  'crank of an inline engine of 1 to 6 cylinders.', unit='deg',
                  bounds=ANGLE_DEG, max_items=24, may_be_empty=True),
    ParameterSpec('engine.reciprocating_mass', 'double', 0.0,
                  'Reciprocating mass per cylinder: piston, pin, small end of the rod (kg).',
                  unit='kg', bounds=(0.0, 1e3)),
    ParameterSpec('engine.stroke', 'double', 0.09, 'Piston stroke (m).', unit='m',
                  bounds=(1e-3, 10.0)),
    ParameterSpec('engine.rod_length', 'double', 0.15,
                  'Connecting-rod length, centre to centre (m); more than half the stroke.',
                  unit='m', bounds=(1e-3, 20.0)),
    ParameterSpec('engine.cylinder_spacing', 'double', 0.09,
                  'Distance between neighbouring cylinders along the crank (m).', unit='m',
                  bounds=(0.0, 10.0)),
    ParameterSpec('engine.crank_center', 'double_array', [0.0, 0.0, 0.0],
                  'Midpoint of the crank axis in the body frame (m).', 3, unit='m',
                  bounds=POSITION_M),
    ParameterSpec('frame_id', 'string', 'powertrain',
                  'Body frame of the published messages; incoming torque must use it or none.',
                  max_chars=255, node_only=True),
    ParameterSpec('record.path', 'string', '',
                  'MCAP file or directory to record to from start-up; empty: off.',
                  max_chars=4096, node_only=True),
    ParameterSpec('torque_qos', 'string', 'reliable',
                  'QoS reliability of the torque subscription: reliable or best_effort.',
                  read_only=True, choices=('reliable', 'best_effort'), node_only=True),
    ParameterSpec('record.directory', 'string', DEFAULT_RECORD_DIRECTORY,
                  'Directory every record.path must resolve under (start-up only; a relative '
                  'record.path is taken relative to it).', read_only=True, pattern=r'.*\S.*',
                  max_chars=4096, node_only=True),
    ParameterSpec('stream.time_jump_reset_s', 'double', 1.0,
                  'A torque stamp earlier than the previous one by more than this (s) restarts '
                  'the simulation from rest; smaller backward steps are dropped.', unit='s',
                  bounds=(1e-9, 1e9), node_only=True),
    ParameterSpec('simulation.operating_amplitude_m', 'double', 0.0,
                  'Compression amplitude X_op (m) at which the node linearises the mounts with '
                  'amplitude models (decoupler_gap_m, payne) for its simulation and its '
                  'analyses (~/modes, get_modes, get_tra_status); /diagnostics says when the '
                  'simulated amplitudes leave the band where that holds; 0: the linear model.',
                  unit='m', bounds=(0.0, OPERATING_AMPLITUDE_MAX_M), node_only=True),
    ParameterSpec('stream.depth', 'integer', 1000,
                  'Keep-last depth of the torque subscription (messages).', read_only=True,
                  bounds=(1, 100000), node_only=True),
    ParameterSpec('publish.decimation', 'integer', 1,
                  'Publish ~/response and the mount forces every Nth simulated step (N >= 1); '
                  'every torque message is still simulated.', bounds=(1, 1_000_000),
                  node_only=True),
    ParameterSpec('publish.mount_forces', 'bool', True,
                  'Publish ~/mounts/<name>/force (false: ~/response only).', node_only=True),
    ParameterSpec('publish.local_forces', 'bool', False,
                  'With publish.mount_forces, also publish ~/mounts/<name>/local_force (the '
                  'force along the mount\'s p, q, r axes). Off by default: it costs the node '
                  'one more message per mount and step (the body-frame forces and the model '
                  'give the same force offline).', node_only=True),
    ParameterSpec('publish.reliability', 'string', 'reliable',
                  'QoS reliability of ~/response and the mount forces: reliable or '
                  'best_effort (sensor-style, cheaper at kHz rates; needs best-effort '
                  'subscribers).', read_only=True, choices=('reliable', 'best_effort'),
                  node_only=True),
    ParameterSpec('decouple.variables', 'string_array', [],
                  'Design variables of ~/decouple, NAME=LOW:HIGH or NAME=EXPR (tie).',
                  max_items=1000, max_chars=1000, node_only=True),
    ParameterSpec('decouple.apply', 'bool', False,
                  'Apply a successful ~/decouple result to the running node.', node_only=True),
    ParameterSpec('visualization.fixed_frame', 'string', 'chassis',
                  'Frame of ~/markers: fixed to the chassis, equal to the body frame at rest.',
                  pattern=r'\S+', max_chars=255, node_only=True),
    ParameterSpec('visualization.rate_hz', 'double', 30.0,
                  'Rate of ~/markers while torque streams or a mode is animated (Hz): 0 (off) '
                  f'or {MIN_MARKER_RATE_HZ:g} to {MAX_MARKER_RATE_HZ:g}.',
                  unit='Hz', bounds=(0.0, MAX_MARKER_RATE_HZ), node_only=True),
    ParameterSpec('visualization.scale', 'double', 50.0,
                  'Magnification of the simulated q in ~/markers: 50 shows the static response '
                  'of the example engines to 100 N m of crank torque (about 0.4 mm, 1.5 mrad) '
                  'as 2 cm, 75 mrad.', bounds=(0.0, 1e6), node_only=True),
    ParameterSpec('visualization.body_size', 'double_array', [],
                  'Box drawn for the powertrain [x, y, z] along its principal axes (m); '
                  'empty: the uniform box with the same mass and principal moments.', 3,
                  unit='m', bounds=(1e-6, 1e3), may_be_empty=True, node_only=True),
    ParameterSpec('visualization.mode', 'integer', 0,
                  'Shown in ~/markers: 0 the live response, 1..6 an undamped mode, -1..-6 a '
                  'complex (damped) mode, animated.', bounds=(-6, 6), node_only=True),
    ParameterSpec('visualization.time_scale', 'double', 10.0,
                  'Slow-motion factor of a mode animation (a mode of f Hz plays at f / '
                  'time_scale Hz).', bounds=(1e-6, 1e6), node_only=True),
)

MOUNT_FIELDS: tuple[ParameterSpec, ...] = (
    ParameterSpec('position', 'double_array', None,
                  'Elastic centre of the spring in the body frame (m).', 3, unit='m',
                  bounds=POSITION_M),
    ParameterSpec('orientation_deg', 'double_array', [0.0, 0.0, 0.0],
                  'Euler angles [theta, phi, psi] of the spring, Eq. (4) (deg).', 3,
                  unit='deg', bounds=ANGLE_DEG),
    ParameterSpec('stiffness', 'double_array', None,
                  'Rates [k_a, k_b, k_c] (N/m): k_a along the compression axis r, k_b along '
                  'p, k_c along q.', 3, unit='N/m', bounds=(0.0, 1e10)),
    ParameterSpec('damping', 'double_array', [0.0, 0.0, 0.0],
                  'Damping [c_a, c_b, c_c] (N s/m) along the damper\'s r, p, q axes.', 3,
                  unit='N s/m', bounds=(0.0, 1e6)),
    ParameterSpec('damper_position', 'double_array', [],
                  'Position of the damping element (m); empty: at the spring.', 3, unit='m',
                  bounds=POSITION_M, may_be_empty=True),
    ParameterSpec('damper_orientation_deg', 'double_array', [],
                  'Euler angles of the damping element (deg); empty: the spring\'s.', 3,
                  unit='deg', bounds=ANGLE_DEG, may_be_empty=True),
    ParameterSpec('maxwell_stiffness', 'double_array', [],
                  'Maxwell branches along the compression axis: spring rates k_j (N/m), each '
                  'in series with the damper of maxwell_damping; empty: none. Each time '
                  f'constant c_j / k_j at least {MIN_TIME_CONSTANT_S:g} s.', unit='N/m',
                  bounds=(0.0, 1e10), max_items=MAX_BRANCHES),
    ParameterSpec('maxwell_damping', 'double_array', [],
                  'Maxwell branches: damper rates c_j (N s/m), as many as maxwell_stiffness.',
                  unit='N s/m', bounds=(0.0, 1e8), max_items=MAX_BRANCHES),
    ParameterSpec('track', 'double_array', [],
                  'Inertia-track branch [k_t (N/m), c_t (N s/m), m_t (kg)] along the '
                  'compression axis: k_t in series with the fluid column; empty: none. Its '
                  f'time constants (c_t / k_t, m_t / c_t, sqrt(m_t / k_t)) at least '
                  f'{MIN_TIME_CONSTANT_S:g} s.', 3,
                  bounds=((0.0, 1e10), (0.0, 1e8), (0.0, 1e5)), may_be_empty=True),
    ParameterSpec('decoupler_gap_m', 'double', 0.0,
                  'Half-gap delta of a free decoupler (m): compression amplitudes up to delta '
                  'bypass the inertia track, which is driven through a dead zone (analyses at a '
                  'torque amplitude only); 0: none. Without a track it changes nothing.', unit='m',
                  bounds=(0.0, DECOUPLER_GAP_MAX_M)),
    ParameterSpec('payne', 'double_array', [],
                  'Payne softening of k_a with the compression amplitude X, [ratio_inf, x_c '
                  '(m), exponent]: k_a (ratio_inf + (1 - ratio_inf) / (1 + (X / x_c)^(2 '
                  'exponent))) (analyses at a torque amplitude only); empty: none.', 3,
                  bounds=((0.0, 1.0), PAYNE_AMPLITUDE_M, PAYNE_EXPONENT), may_be_empty=True),
)
# The branches of a frequency-dependent mount: empty arrays (not None) when unused.
DYNAMIC_MOUNT_FIELDS = ('maxwell_stiffness', 'maxwell_damping', 'track')
# The amplitude models of a mount (mount_analysis.amplitude_models): written back only when used.
AMPLITUDE_MOUNT_FIELDS = ('decoupler_gap_m', 'payne')

GLOBAL_SPECS = {spec.name: spec for spec in GLOBAL_PARAMETERS}
_FIELDS = {spec.name: spec for spec in MOUNT_FIELDS}
MOUNT_NAMES_SPEC = GLOBAL_SPECS['mount_names']


def mount_parameter_name(mount: str, field_name: str) -> str:
    """Return the dotted parameter name ``mounts.<mount>.<field>``."""
    return f'mounts.{mount}.{field_name}'


def mount_of(name: str) -> tuple[str, str] | None:
    """Return (mount, field) of a ``mounts.<mount>.<field>`` name, else None."""
    parts = name.split('.')
    if len(parts) == 3 and parts[0] == 'mounts':
        return parts[1], parts[2]
    return None


def mount_specs(mount: str) -> list[ParameterSpec]:
    """Return the parameter specs of one mount, with full names."""
    return [spec.named(mount_parameter_name(mount, spec.name)) for spec in MOUNT_FIELDS]


def spec_of(name: str) -> ParameterSpec | None:
    """
    Return the spec of a parameter of this package, None for any other name.

    Raises
    ------
    ParameterError
        For ``mounts.<mount>.<field>`` of a known field whose mount name breaks the rules of
        ``mount_names`` (it could never be listed).

    """
    if name in GLOBAL_SPECS:
        return GLOBAL_SPECS[name]
    found = mount_of(name)
    if found is None or found[1] not in _FIELDS:
        return None
    try:
        MOUNT_NAMES_SPEC.named(name).check([found[0]])
    except ParameterError as error:
        rule = error.rule.removeprefix('element 0 ')
        raise ParameterError(name, f'is not a parameter of a valid mount name: {rule}') from None
    return _FIELDS[found[1]].named(name)
