# Copyright 2026 spindle_sim_ros contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Start the virtual spindle node with the packaged parameter file.

Usage::

    ros2 launch spindle_sim_ros spindle.launch.py
    ros2 launch spindle_sim_ros spindle.launch.py namespace:=spindle2
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    """
    Describe the launch: one ``spindle_sim`` node in a namespace.

    Returns
    -------
    launch.LaunchDescription
        The ``namespace`` argument and the node.

    """
    params = os.path.join(get_package_share_directory('spindle_sim_ros'),
                          'config', 'spindle.yaml')
    return LaunchDescription([
        DeclareLaunchArgument(
            'namespace', default_value='',
            description='Namespace of the node and its topics'),
        Node(
            package='spindle_sim_ros',
            executable='sim',
            name='spindle_sim',
            namespace=LaunchConfiguration('namespace'),
            parameters=[params],
            output='screen',
        ),
    ])
