# Copyright 2026 The igwo_planner Authors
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
Start the planner node with config/planner.yaml: `ros2 launch igwo_planner planner.launch.py`.

Arguments: `namespace` (default none), `params_file` (default the installed
config/planner.yaml) and `use_sim_time`. launch is not on PyPI, so test/test_planner_launch.py
reads this file instead, checks its names and starts the node as this Node would start it.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description() -> LaunchDescription:
    """Declare the arguments and the one node."""
    default_params = os.path.join(
        get_package_share_directory('igwo_planner'), 'config', 'planner.yaml')
    return LaunchDescription([
        DeclareLaunchArgument('namespace', default_value='',
                              description='namespace of the planner (e.g. uav1)'),
        DeclareLaunchArgument('params_file', default_value=default_params,
                              description='ROS parameters file for the planner'),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description='use the /clock topic (simulation)'),
        Node(
            package='igwo_planner',
            executable='planner',
            name='igwo_planner',
            namespace=LaunchConfiguration('namespace'),
            parameters=[LaunchConfiguration('params_file'),
                        {'use_sim_time': LaunchConfiguration('use_sim_time')}],
            output='screen',
            emulate_tty=True,
        ),
    ])
