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

from glob import glob

from setuptools import Extension, find_packages, setup

package_name = 'igwo_planner'
# The compiled loops of the collision test, the path cost's line integral, the nested
# polygon walks' chord test and the seed's grid search (plain C API, no numpy headers).  No
# FP contraction: the collision counts and the chord test must stay bit-identical to their
# numpy references (no fused multiply-add changing a rounding).
C_FLAGS = ['-O3', '-ffp-contract=off', '-fno-math-errno', '-std=c11']
C_HEADER = 'igwo_planner/_buffers.h'  # the argument check the extensions share

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'bench']),
    ext_modules=[
        Extension('igwo_planner._collision', ['igwo_planner/_collision.c'],
                  depends=[C_HEADER], include_dirs=['igwo_planner'],
                  extra_compile_args=[*C_FLAGS, '-pthread'], extra_link_args=['-pthread']),
        Extension('igwo_planner._path_cost', ['igwo_planner/_path_cost.c'],
                  depends=[C_HEADER], include_dirs=['igwo_planner'], extra_compile_args=C_FLAGS),
        Extension('igwo_planner._band_chords', ['igwo_planner/_band_chords.c'],
                  depends=[C_HEADER], include_dirs=['igwo_planner'], extra_compile_args=C_FLAGS),
        Extension('igwo_planner.planning._grid_search',
                  ['igwo_planner/planning/_grid_search.c'], depends=[C_HEADER],
                  include_dirs=['igwo_planner'], extra_compile_args=C_FLAGS),
    ],
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
        ('share/' + package_name + '/maps', glob('maps/*.yaml') + glob('maps/*.pgm')),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='igwo_planner developers',
    maintainer_email='igwo-planner@example.org',
    description='Improved Grey Wolf Optimizer global path planner for UAVs, with a MAVLink '
                'mission bridge.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'planner = igwo_planner.ros.lifecycle:main',
            'mission_bridge = igwo_planner.ros.bridge_node:main',
            'igwo-plan = igwo_planner.cli.plan:main',
            'igwo-mission = igwo_planner.cli.mission:main',
            'igwo-experiments = igwo_planner.cli.experiments:main',
        ],
    },
)
