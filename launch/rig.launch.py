"""The real rig (through hardware_bridge) with a chosen controller, on a real ROS 2 install.

    ros2 launch flexarm_ros rig.launch.py port:=/dev/ttyUSB0 controller:=adaptive

``controller``: open_loop | pid | robust | adaptive | wave.  The bridge publishes ``/clock``
from the rig's sample counter; every node uses it (``use_sim_time``).
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node


def generate_launch_description():
    share = get_package_share_directory('flexarm_ros')
    params = os.path.join(share, 'config', 'params')
    scenario = LaunchConfiguration('scenario')
    ns = LaunchConfiguration('namespace')
    controller = [LaunchConfiguration('controller'), '_controller']

    def node(executable, params_file, extra=None):
        return Node(package='flexarm_ros', executable=executable, namespace=ns,
                    parameters=[params_file, {'scenario': scenario, 'use_sim_time': True,
                                              **(extra or {})}],
                    output='screen')

    nodes = [node(name, os.path.join(params, name + '.yaml'))
             for name in ('strain_torque_estimator', 'payload_estimator', 'trajectory_server')]
    nodes.append(node('hardware_bridge', os.path.join(params, 'hardware_bridge.yaml'),
                      {'port': LaunchConfiguration('port')}))
    nodes.append(node(controller, PathJoinSubstitution([params, controller + ['.yaml']])))
    return LaunchDescription([
        DeclareLaunchArgument('controller', default_value='adaptive'),
        DeclareLaunchArgument('port', default_value='tcp://127.0.0.1:5600'),
        DeclareLaunchArgument('scenario', default_value=os.path.join(
            share, 'config', 'scenarios', 'adaptive_carbon.yaml')),
        DeclareLaunchArgument('namespace', default_value='/flexarm'),
    ] + nodes)
