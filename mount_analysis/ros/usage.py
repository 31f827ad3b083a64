"""
``-h/--help`` of the ROS executables: usage, parameters, topics and services with types.

The texts are built from the parameter tables, so they list what the node declares. Nothing
here imports rclpy: an executable answers ``--help`` and exits before ``rclpy.init``.
"""

from __future__ import annotations

import sys
import textwrap
from typing import Any, Sequence

from mount_analysis.params import GLOBAL_PARAMETERS, MOUNT_FIELDS, ParameterSpec

HELP_FLAGS = ('-h', '--help')
WIDTH = 30
LINE = 99


def wants_help(arguments: Sequence[str]) -> bool:
    """
    Tell whether the command line asks for help (outside its ``--ros-args`` sections).

    Parameters
    ----------
    arguments : sequence of str
        The command line, with or without the program name.

    Returns
    -------
    bool
        True for ``-h`` or ``--help`` among the program's own arguments.

    """
    in_ros_arguments = False
    for token in arguments:
        if token == '--ros-args':
            in_ros_arguments = True
        elif token == '--':
            in_ros_arguments = False
        elif not in_ros_arguments and token in HELP_FLAGS:
            return True
    return False


def _entry(name: str, kind: str, text: str) -> str:
    head = f'  {name} ({kind})'
    body = textwrap.wrap(text, LINE - WIDTH) or ['']
    lines = [head.ljust(WIDTH) + body[0]] if len(head) < WIDTH else [head, ' ' * WIDTH + body[0]]
    return '\n'.join(lines + [' ' * WIDTH + line for line in body[1:]])


def _default(spec: ParameterSpec) -> str:
    if spec.default is None:
        return ' Required.'
    return f' Default: {spec.default!r}.'


NODE_TOPICS = (
    ('torque', 'geometry_msgs/msg/WrenchStamped', 'in: [force; torque] about the CG, body '
     'frame, stamped'),
    ('~/response', 'sensor_msgs/msg/JointState', 'out: q, dq/dt, applied force per step'),
    ('~/mounts/<name>/force', 'geometry_msgs/msg/WrenchStamped', 'out: force of each mount '
     'into the chassis'),
    ('~/mounts/<name>/local_force', 'geometry_msgs/msg/WrenchStamped', 'out: the same along '
     'the mount\'s p, q, r axes'),
    ('~/modes', 'std_msgs/msg/String', 'out: modes JSON (transient-local)'),
    ('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray', 'out: "<node>: TRA decoupling", '
     '1 Hz'),
)
NODE_SERVICES = (
    ('~/get_modes', 'std_srvs/srv/Trigger', 'modes JSON (mount_analysis/modes/1)'),
    ('~/get_tra_status', 'std_srvs/srv/Trigger', 'TRA status JSON (mount_analysis/tra/1)'),
    ('~/get_static', 'std_srvs/srv/Trigger', 'static load cases JSON (mount_analysis/static/1)'),
    ('~/decouple', 'std_srvs/srv/Trigger', 'design synthesis for decouple.variables'),
    ('~/reset', 'std_srvs/srv/Trigger', 'simulation back to rest'),
    ('~/record', 'std_srvs/srv/SetBool', 'start (true) or stop (false) recording'),
)


def node_usage() -> str:
    """Return the ``--help`` text of the mount_analysis node."""
    lines = [
        'usage: ros2 run mount_analysis node [-h] [--ros-args ...]',
        '       mount-analysis-node [-h] [--ros-args ...]      (installed with pip)',
        '',
        'Simulate a powertrain on 3-6 mounts for streamed torque and answer analysis requests.',
        'Without a parameters file it runs the built-in V6 engine; the defaults below fill in',
        'what a parameters file leaves out. Files keyed "/**:" apply under any name.',
        '',
        'parameters:',
    ]
    lines += [_entry(s.name, s.kind, s.description + _default(s)) for s in GLOBAL_PARAMETERS]
    lines += [_entry(f'mounts.<name>.{s.name}', s.kind, s.description + _default(s))
              for s in MOUNT_FIELDS]
    lines += ['', 'topics:']
    lines += [_entry(name, kind, text) for name, kind, text in NODE_TOPICS]
    lines += ['', 'services:']
    lines += [_entry(name, kind, text) for name, kind, text in NODE_SERVICES]
    lines += ['', 'example:',
              '  ros2 run mount_analysis node --ros-args -r __ns:=/left \\',
              '      --params-file $(ros2 pkg prefix mount_analysis)/share/mount_analysis/'
              'config/focalized.yaml -p torque_qos:=best_effort']
    return '\n'.join(lines)


def torque_source_usage(parameters: Sequence[tuple[str, Any, str]]) -> str:
    """Return the ``--help`` text of the torque source from its (name, default, text) table."""
    kinds = {bool: 'bool', int: 'integer', float: 'double', str: 'string', list: 'double_array'}
    lines = [
        'usage: ros2 run mount_analysis torque_source [-h] [--ros-args ...]',
        '       mount-analysis-torque-source [-h] [--ros-args ...]      (installed with pip)',
        '',
        'Publish one crank-torque signal on "torque" in real time, then exit. It waits for a',
        'subscriber first, so that no sample is lost.',
        '',
        'parameters:',
    ]
    lines += [_entry(name, kinds.get(type(default), 'value'), f'{text} Default: {default!r}.')
              for name, default, text in parameters]
    lines += ['', 'topics:',
              _entry('torque', 'geometry_msgs/msg/WrenchStamped',
                     'out: torque about torque_axis, zero force (reliable, keep-last 1000)'),
              '', 'services: none besides the standard parameter services', '',
              'example:',
              '  ros2 run mount_analysis torque_source --ros-args -r __ns:=/left \\',
              '      -p mode:=engine_order -p rpm:=800.0 -p cylinders:=6 -p duration:=3.0']
    return '\n'.join(lines)


def print_usage_if_asked(arguments: Sequence[str] | None, text: Any) -> bool:
    """
    Print ``text()`` and return True when the command line asks for help.

    Parameters
    ----------
    arguments : sequence of str or None
        The command line (None: ``sys.argv``).
    text : callable
        Returns the help text (only called when it is printed).

    Returns
    -------
    bool
        Whether help was printed (the caller then exits with 0).

    """
    if not wants_help(sys.argv if arguments is None else arguments):
        return False
    print(text())
    return True
