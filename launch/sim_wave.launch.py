"""Simulated arm with the wave controller (real ROS 2 installs: ros2 launch flexarm_ros ...)."""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    share = get_package_share_directory('flexarm_ros')
    params = os.path.join(share, 'config', 'params')
    scenario = LaunchConfiguration('scenario')
    ns = LaunchConfiguration('namespace')

    def node(executable):
        return Node(package='flexarm_ros', executable=executable, namespace=ns,
                    parameters=[os.path.join(params, executable + '.yaml'),
                                {'scenario': scenario, 'use_sim_time': True}],
                    output='screen')

    return LaunchDescription([
        DeclareLaunchArgument('scenario', default_value=os.path.join(
            share, 'config', 'scenarios', 'robust_carbon.yaml')),
        DeclareLaunchArgument('namespace', default_value='/flexarm'),
        node('strain_torque_estimator'),
        node('payload_estimator'),
        node('trajectory_server'),
        node('wave_controller'),
        node('plant_sim'),
    ])
