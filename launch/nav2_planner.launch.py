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
Nav2's planner_server, replaced by this planner: include it in place of that Node.

Nav2's planner_server hosts the global costmap itself; this planner plans on a costmap it
subscribes to. So this file starts both halves under Nav2's names: the global costmap
(``nav2_costmap_2d``, node ``global_costmap/global_costmap``, the parameters of the
``global_costmap:`` section of a Nav2 params file, publishing ``global_costmap/costmap``
and ``global_costmap/costmap_updates``) with a lifecycle manager of its own, and the planner
named ``planner_server`` (managed: the bringup's lifecycle manager, which lists
``planner_server``, configures and activates it and keeps a bond with it). The planner
reads the robot pose from TF with the costmap's defaults (``global_frame`` the costmap's
frame, ``robot_base_frame`` base_link, ``transform_tolerance`` 0.3 s) and blocks lethal and
inscribed cells (``occupied_threshold`` 99), as Nav2's planners do, with no inflation of its
own (``inflation_radius`` 0: the costmap is inflated already); nothing else needs
configuring. The arguments are navigation_launch.py's.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

# As navigation_launch.py: TF in the bringup's namespace.
REMAPPINGS = [('/tf', 'tf'), ('/tf_static', 'tf_static')]


def generate_launch_description() -> LaunchDescription:
    """Declare navigation_launch.py's arguments; the costmap, its manager, the planner."""
    namespace = LaunchConfiguration('namespace')
    params_file = LaunchConfiguration('params_file')
    use_sim_time = LaunchConfiguration('use_sim_time')
    autostart = LaunchConfiguration('autostart')
    return LaunchDescription([
        DeclareLaunchArgument('namespace', default_value='',
                              description='top-level namespace of the bringup'),
        DeclareLaunchArgument('params_file',
                              description="the bringup's Nav2 parameters file (its "
                                          'global_costmap section configures the costmap)'),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description='use the /clock topic (simulation)'),
        DeclareLaunchArgument('autostart', default_value='true',
                              description='configure and activate the costmap at start-up'),
        Node(
            package='nav2_costmap_2d',
            executable='nav2_costmap_2d',
            name='global_costmap',
            namespace=[namespace, '/global_costmap'],
            output='screen',
            parameters=[params_file, {'use_sim_time': use_sim_time}],
            remappings=REMAPPINGS,
        ),
        Node(
            package='nav2_lifecycle_manager',
            executable='lifecycle_manager',
            name='lifecycle_manager_global_costmap',
            namespace=namespace,
            output='screen',
            parameters=[{'use_sim_time': use_sim_time, 'autostart': autostart,
                         'node_names': ['global_costmap/global_costmap']}],
        ),
        Node(
            package='igwo_planner',
            executable='planner',
            name='planner_server',
            namespace=namespace,
            output='screen',
            parameters=[params_file, {'use_sim_time': use_sim_time, 'managed': True,
                                      'occupied_threshold': 99, 'inflation_radius': 0.0}],
            remappings=[*REMAPPINGS, ('map', 'global_costmap/costmap')],
        ),
    ])
