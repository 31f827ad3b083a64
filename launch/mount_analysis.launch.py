"""
Start the mount_analysis node, optionally with a torque source, from ``ros2 launch``.

``ros2 launch mount_analysis mount_analysis.launch.py [params_file:=FILE] [namespace:=NS]
[record_directory:=DIR] [record_path:=PATH] [torque_source:=none|harmonic|sweep|engine_order]
[log_level:=LEVEL] [use_sim_time:=true|false] [torque_topic:=TOPIC] [rviz:=true|false]
[rviz_config:=PATH] [foxglove_layout:=PATH]``

Both nodes run in ``namespace``, so the torque source publishes on the node's ``torque``
(``torque_topic`` remaps it for both). ``rviz_config:=PATH`` and ``foxglove_layout:=PATH``
write the shipped RViz config and Foxglove layout there with the namespace's topic names;
``rviz:=true`` also starts rviz2 on the RViz config (written to a temporary file when no
``rviz_config`` is given).
"""

import os
import tempfile

from ament_index_python.packages import get_package_share_directory
from launch import LaunchContext, LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from mount_analysis.ros.views import FOXGLOVE_LAYOUT, RVIZ_CONFIG, write_view

PACKAGE = 'mount_analysis'
TORQUE_SOURCES = ('none', 'harmonic', 'sweep', 'engine_order')


def default_params_file() -> str:
    """Return the shipped configuration used when ``params_file`` is not given."""
    return os.path.join(get_package_share_directory(PACKAGE), 'config', 'focalized.yaml')


def config_directory() -> str:
    """Return the installed config directory of the package."""
    return os.path.join(get_package_share_directory(PACKAGE), 'config')


def views(value: dict[str, str]) -> list[ExecuteProcess]:
    """Write the views asked for under the namespace; return rviz2 when ``rviz:=true``."""
    if value['foxglove_layout']:
        write_view(os.path.join(config_directory(), FOXGLOVE_LAYOUT), value['foxglove_layout'],
                   value['namespace'])
    rviz_config = value['rviz_config']
    if value['rviz'] == 'true' and not rviz_config:
        rviz_config = os.path.join(tempfile.mkdtemp(prefix='mount_analysis_'), RVIZ_CONFIG)
    if rviz_config:
        write_view(os.path.join(config_directory(), RVIZ_CONFIG), rviz_config,
                   value['namespace'])
    if value['rviz'] != 'true':
        return []
    return [ExecuteProcess(cmd=['rviz2', '-d', rviz_config], output='screen')]


def nodes(context: LaunchContext) -> list:
    """Return the node, the torque source unless ``torque_source:=none``, and the views."""
    value = {name: LaunchConfiguration(name).perform(context)
             for name in ('params_file', 'namespace', 'record_directory', 'record_path',
                          'torque_source', 'log_level', 'use_sim_time', 'torque_topic',
                          'rviz', 'rviz_config', 'foxglove_layout')}
    if value['torque_source'] not in TORQUE_SOURCES:
        raise ValueError(f"torque_source:={value['torque_source']}: expected one of "
                         f"{', '.join(TORQUE_SOURCES)}")
    parameters: list = [value['params_file'],
                        {'use_sim_time': value['use_sim_time'] == 'true'}]
    if value['record_directory']:
        parameters.append({'record.directory': value['record_directory']})
    if value['record_path']:
        parameters.append({'record.path': value['record_path']})
    log_arguments = ['--log-level', value['log_level']]
    remappings = [('torque', value['torque_topic'])]
    actions: list = [Node(package=PACKAGE, executable='node', name='mount_analysis',
                          namespace=value['namespace'], parameters=parameters,
                          remappings=remappings, ros_arguments=log_arguments, output='screen')]
    if value['torque_source'] != 'none':
        actions.append(Node(package=PACKAGE, executable='torque_source', name='torque_source',
                            namespace=value['namespace'],
                            parameters=[{'mode': value['torque_source'],
                                         'use_sim_time': value['use_sim_time'] == 'true'}],
                            remappings=remappings, ros_arguments=log_arguments,
                            output='screen'))
    return actions + views(value)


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
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              choices=['true', 'false'],
                              description='use_sim_time of both nodes (/clock time)'),
        DeclareLaunchArgument('torque_topic', default_value='torque',
                              description='topic the node subscribes and the torque source '
                              'publishes (relative names are in the namespace)'),
        DeclareLaunchArgument('rviz', default_value='false', choices=['true', 'false'],
                              description='start rviz2 on the namespaced RViz config'),
        DeclareLaunchArgument('rviz_config', default_value='',
                              description='write the RViz config, namespaced, to this path'),
        DeclareLaunchArgument('foxglove_layout', default_value='',
                              description='write the Foxglove layout, namespaced, to this '
                              'path'),
        OpaqueFunction(function=nodes),
    ])
