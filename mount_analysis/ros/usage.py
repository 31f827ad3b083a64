"""
``-h/--help`` of the ROS executables: usage, parameters, topics and services with types.

The texts are built from the parameter tables, so they list what the node declares. Nothing
here imports rclpy: an executable answers ``--help`` and exits before ``rclpy.init``.
"""

from __future__ import annotations

import sys
import textwrap
from typing import Any, Mapping, Sequence

from mount_analysis import service_table, topic_table
from mount_analysis.params import default_config_path, GLOBAL_PARAMETERS, load_parameters_file
from mount_analysis.params import MOUNT_FIELDS, ParameterError, ParameterSpec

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


def _default(spec: ParameterSpec, builtin: Mapping[str, Any] | None = None) -> str:
    """Say a parameter's default: the built-in engine's value where it has one."""
    own = ' Required.' if spec.default is None else f' Default: {spec.default!r}.'
    if builtin is None or spec.name not in builtin or builtin[spec.name] == spec.default:
        return own
    return (f' Default: {builtin[spec.name]!r} (the built-in engine;{own.rstrip(".")} when the '
            'overrides set mount_names).')


def builtin_engine() -> dict[str, Any]:
    """Return the built-in engine's parameters (empty when it is not installed)."""
    try:
        return load_parameters_file(default_config_path())
    except (FileNotFoundError, ParameterError):
        return {}


def node_usage() -> str:
    """Return the ``--help`` text of the mount_analysis node."""
    builtin = builtin_engine()
    engine = (f'{builtin["body.mass"]:g} kg on {", ".join(builtin["mount_names"])}'
              if 'body.mass' in builtin and 'mount_names' in builtin else 'not installed')
    lines = [
        'usage: ros2 run mount_analysis node [-h] [--ros-args ...]',
        '       mount-analysis-node [-h] [--ros-args ...]      (installed with pip)',
        '',
        'Simulate a powertrain on 3-6 mounts for streamed torque and answer analysis requests.',
        f'Without a parameters file it runs the built-in V6 engine ({engine}); the defaults',
        'below fill in what the overrides leave out. Files keyed "/**:" apply under any name.',
        '',
        'parameters:',
    ]
    lines += [_entry(s.name, s.kind, s.description + _default(s, builtin))
              for s in GLOBAL_PARAMETERS]
    lines += [_entry(f'mounts.<name>.{s.name}', s.kind, s.description + _default(s))
              for s in MOUNT_FIELDS]
    lines += ['', 'topics:']
    lines += [_entry(topic.usage_name, topic.msg_type, topic.help)
              for topic in topic_table.NODE_TOPICS.values()]
    lines += ['', 'services:']
    lines += [_entry(spec.relative_name, spec.srv_type, spec.help)
              for spec in service_table.SERVICES]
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
