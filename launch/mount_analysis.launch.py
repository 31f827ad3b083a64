"""
Start the mount_analysis node, optionally with a torque source, from ``ros2 launch``.

``ros2 launch mount_analysis mount_analysis.launch.py [params_file:=FILE] [namespace:=NS]
[record_directory:=DIR] [record_path:=PATH] [torque_source:=none|harmonic|sweep|engine_order]
[log_level:=LEVEL]``

Both nodes run in ``namespace``, so the torque source publishes on the node's ``torque``.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchContext, LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = 'mount_analysis'
TORQUE_SOURCES = ('none', 'harmonic', 'sweep', 'engine_order')


def default_params_file() -> str:
    """Return the shipped configuration used when ``params_file`` is not given."""
    return os.path.join(get_package_share_directory(PACKAGE), 'config', 'focalized.yaml')


def nodes(context: LaunchContext) -> list[Node]:
    """Return the node and, unless ``torque_source:=none``, the torque source."""
    value = {name: LaunchConfiguration(name).perform(context)
             for name in ('params_file', 'namespace', 'record_directory', 'record_path',
                          'torque_source', 'log_level')}
    if value['torque_source'] not in TORQUE_SOURCES:
        raise ValueError(f"torque_source:={value['torque_source']}: expected one of "
                         f"{', '.join(TORQUE_SOURCES)}")
    parameters: list = [value['params_file']]
    if value['record_directory']:
        parameters.append({'record.directory': value['record_directory']})
    if value['record_path']:
        parameters.append({'record.path': value['record_path']})
    log_arguments = ['--log-level', value['log_level']]
    actions = [Node(package=PACKAGE, executable='node', name='mount_analysis',
                    namespace=value['namespace'], parameters=parameters,
                    ros_arguments=log_arguments, output='screen')]
    if value['torque_source'] != 'none':
        actions.append(Node(package=PACKAGE, executable='torque_source', name='torque_source',
                            namespace=value['namespace'],
                            parameters=[{'mode': value['torque_source']}],
                            ros_arguments=log_arguments, output='screen'))
    return actions


def generate_launch_description() -> LaunchDescription:
    """Declare the arguments and start the nodes."""
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value=default_params_file(),
                              description='ROS 2 parameters file of the node'),
        DeclareLaunchArgument('namespace', default_value='',
                              description='namespace of both nodes, e.g. left'),
        DeclareLaunchArgument('record_directory', default_value='',
                              description='record.directory of the node: every recording goes '
                              'under it (empty: the node default, ~/.ros/mount_analysis)'),
        DeclareLaunchArgument('record_path', default_value='',
                              description='record.path of the node (empty: no recording)'),
        DeclareLaunchArgument('torque_source', default_value='none',
                              choices=list(TORQUE_SOURCES),
                              description='torque signal to drive the node with'),
        DeclareLaunchArgument('log_level', default_value='info',
                              description='log level of both nodes'),
        OpaqueFunction(function=nodes),
    ])
