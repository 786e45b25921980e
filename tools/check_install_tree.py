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
Build the package with colcon into a temporary prefix and check what `ros2 run` needs.

`ros2 run igwo_planner planner` looks the package up in the ament index of every prefix on
AMENT_PREFIX_PATH and then executes `<prefix>/lib/igwo_planner/planner`. This script makes
the same lookup against a fresh colcon install tree, so a packaging mistake (a wrong
setup.cfg, a missing resource marker or data file) fails `make test` instead of a user's
first `ros2 run`.

The build is a workspace build: colcon discovers the packages under the source directory
itself, as it would in a user's ~/ros2_ws/src. It must find and install only igwo_planner:
the nav2_msgs subset the Makefile builds for the PyPI set-up (interfaces/nav2_msgs) would
shadow a real Nav2's nav2_msgs in such a workspace.
"""

import argparse
import os
from pathlib import Path
import subprocess
import sys
import tempfile

EXECUTABLES = ('planner', 'mission_bridge')
SHARED_FILES = ('package.xml', 'config/planner.yaml', 'config/mission_bridge.yaml',
                'launch/planner.launch.py', 'launch/nav2_planner.launch.py', 'maps/demo.yaml',
                'maps/demo.pgm')


def check(source: Path, base: Path) -> list[str]:
    """Build `source` into `base` and return the problems found (empty when all is well)."""
    colcon = Path(sys.prefix) / 'bin' / 'colcon'
    subprocess.run(
        [str(colcon), '--log-base', str(base / 'log'), 'build', '--base-paths', str(source),
         '--build-base', str(base / 'build'), '--install-base', str(base / 'install')],
        check=True, cwd=base, stdout=subprocess.DEVNULL)
    prefix = base / 'install' / 'igwo_planner'
    installed = sorted(path.name for path in (base / 'install').iterdir() if path.is_dir())
    problems = ([] if installed == ['igwo_planner'] else
                [f'the workspace build installed {installed}, not only igwo_planner'])
    subset = subprocess.run(
        [str(colcon), '--log-base', os.devnull, 'list', '--names-only',
         '--base-paths', str(source / 'interfaces')],
        check=True, cwd=base, capture_output=True, text=True).stdout.split()
    problems += [f'colcon discovers {name} under interfaces/ (COLCON_IGNORE missing?)'
                 for name in subset]
    problems += [f'missing {prefix}/lib/igwo_planner/{name}' for name in EXECUTABLES
                 if not os.access(prefix / 'lib' / 'igwo_planner' / name, os.X_OK)]
    problems += [f'missing share/igwo_planner/{name}' for name in SHARED_FILES
                 if not (prefix / 'share' / 'igwo_planner' / name).is_file()]
    env = dict(os.environ, AMENT_PREFIX_PATH=os.pathsep.join(
        [str(prefix), sys.prefix, os.environ.get('AMENT_PREFIX_PATH', '')]))
    lookup = subprocess.run(
        [sys.executable, '-c',
         'from ament_index_python.packages import get_package_prefix as p;'
         'print(p("igwo_planner"))'],
        env=env, capture_output=True, text=True)
    if lookup.returncode != 0 or Path(lookup.stdout.strip()) != prefix:
        problems.append(f'ament index does not find igwo_planner at {prefix}: '
                        f'{lookup.stdout.strip()} {lookup.stderr.strip()[-200:]}')
    site = prefix / 'lib' / f'python{sys.version_info[0]}.{sys.version_info[1]}' / \
        'site-packages'
    compiled = subprocess.run(
        [sys.executable, '-c',
         'import igwo_planner._collision as a, igwo_planner.planning._grid_search as b;'
         'print(a.__file__); print(b.__file__)'],
        env=dict(env, PYTHONPATH=str(site)), cwd=base, capture_output=True, text=True)
    found = compiled.stdout.split()
    if compiled.returncode != 0 or len(found) != 2 or not all(
            Path(path).is_relative_to(prefix) for path in found):
        problems.append(f'the compiled extensions do not import from {site}: '
                        f'{found} {compiled.stderr.strip()[-200:]}')
    return problems


def main() -> int:
    """Run the check; exit 1 with one line per problem."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--source', type=Path, default=Path(__file__).resolve().parents[1],
                        help='package source directory (default: this repository)')
    parser.add_argument('--keep', type=Path, default=None,
                        help='build into this directory and keep it, instead of a '
                             'temporary one that is deleted afterwards')
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix='igwo-colcon-') as tmp:
        base = args.keep or Path(tmp)
        base.mkdir(parents=True, exist_ok=True)
        problems = check(args.source.resolve(), base.resolve())
    for problem in problems:
        print(f'install tree: {problem}', file=sys.stderr)
    if not problems:
        print('install tree: colcon workspace build OK, only igwo_planner; ament index finds it; '
              f'lib/igwo_planner/{{{",".join(EXECUTABLES)}}} present; C extensions import')
    return 1 if problems else 0


if __name__ == '__main__':
    sys.exit(main())
