"""
Print, as JSON, the parameters rcl gives a node started with each ``--params-file`` named.

Run as a script (``python rcl_parameters.py FILE...``): for each file a node
``mount_analysis`` is started in its own context with ``--ros-args --params-file FILE`` and
``automatically_declare_parameters_from_overrides``, and its parameters are read back with
their types; a file rcl refuses gives the refusal.  Used by test_parameter_file_corpus.py.
"""

import json
import math
import sys

import rclpy
from rclpy.context import Context
from rclpy.node import Node

OWN_PARAMETERS = ('use_sim_time', 'start_type_description_service')


def json_value(value):
    """Return a parameter value as JSON can hold it (non-finite doubles as text)."""
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    if isinstance(value, (bool, int, float, str)):
        return value
    return [json_value(item) for item in value]


def read(path: str) -> dict:
    """Return ``{'values': {name: [TYPE, value]}}`` or ``{'refused': text}`` for one file."""
    context = Context()
    try:
        rclpy.init(args=['--ros-args', '--params-file', path], context=context)
    except Exception as error:  # noqa: B902 - rcl refuses the file (RCLError)
        return {'refused': ' '.join(str(error).split())}
    try:
        node = Node('mount_analysis', context=context,
                    automatically_declare_parameters_from_overrides=True)
        names = [name for name in node.list_parameters([], 0).names
                 if name not in OWN_PARAMETERS]
        values = {parameter.name: [parameter.type_.name, json_value(parameter.value)]
                  for parameter in node.get_parameters(names)}
        node.destroy_node()
        return {'values': values}
    finally:
        rclpy.shutdown(context=context)


if __name__ == '__main__':
    print(json.dumps({path: read(path) for path in sys.argv[1:]}))
