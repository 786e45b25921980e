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

"""The installed ``igwo-plan`` console script, run as a subprocess: output and exit codes."""

from __future__ import annotations

import json
import math
from pathlib import Path
import subprocess

from conftest import executable, MAPS
from igwo_planner import mapfile
from igwo_planner.experiments import paper_maps
from igwo_planner.planning.polyline import interpolate
import numpy as np
from PIL import Image
import pytest

KEYS = {'success', 'feasible', 'reason', 'message', 'length', 'cost', 'path', 'evaluations',
        'iterations', 'time_s', 'setup_s', 'algorithm', 'seed', 'exit_code'}
POINT = ('--inflation', '0')  # the paper maps are planned for a point (1 m cells)


def _run(*args: str | Path, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run([executable('igwo-plan'), *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, env={'MPLBACKEND': 'Agg',
                                                           'PATH': '/usr/bin:/bin'})


def _write(tmp_path: Path, picture: np.ndarray, name: str = 'm', yaw: float = 0.0) -> Path:
    """Write a map_server map of 1 m cells from a top-down picture (True = obstacle)."""
    Image.fromarray(np.where(picture, 0, 254).astype(np.uint8)).save(tmp_path / f'{name}.pgm')
    path = tmp_path / f'{name}.yaml'
    path.write_text(f'image: {name}.pgm\nresolution: 1.0\norigin: [0.0, 0.0, {yaw}]\n'
                    'negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.25\n')
    return path


@pytest.fixture(scope='module')
def map1(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return paper_maps.write_map_server(paper_maps.paper_map('map1'),
                                       tmp_path_factory.mktemp('maps'))


def _one_line_error(proc: subprocess.CompletedProcess[str]) -> str:
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert 'Traceback' not in proc.stderr
    assert lines[0].startswith('igwo-plan: error: ')
    assert proc.stdout == ''
    return lines[0]


def test_help_explains_every_flag() -> None:
    proc = _run('--help')
    assert proc.returncode == 0
    for flag in ('--start', '--goal', '--algorithm', '--seed', '--waypoints', '--agents',
                 '--iterations', '--objective', '--inflation', '--max-time', '--json',
                 '--plot', '--cost-weight', '--unknown-cost'):
        assert flag in proc.stdout


def test_json_result_on_a_paper_map_is_repeatable(map1: Path) -> None:
    args = (map1, '--start', '0.5', '0.5', '--goal', '19.5', '19.5', '--seed', '3',
            '--max-time', '0', '--json', *POINT)
    proc = _run(*args)
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert set(doc) == KEYS
    assert doc['feasible'] is True and doc['reason'] == 'NONE'
    assert doc['algorithm'] == 'igwo' and doc['seed'] == 3
    path = np.array(doc['path'])
    assert np.allclose(path[0], [0.5, 0.5]) and np.allclose(path[-1], [19.5, 19.5])
    assert doc['length'] == pytest.approx(np.hypot(*np.diff(path, axis=0).T).sum())
    assert doc['cost'] == doc['length']  # no cost field, weight 0: J is the length
    shortest, _ = paper_maps.paper_map('map1').shortest()
    assert shortest <= doc['length'] < 1.05 * shortest
    assert doc['evaluations'] > 0 and doc['iterations'] > 0 and doc['time_s'] > 0
    again = json.loads(_run(*args).stdout)
    assert again['path'] == doc['path']


def test_text_output_and_plot(map1: Path, tmp_path: Path) -> None:
    png = tmp_path / 'plan.png'
    proc = _run(map1, '--start', '0.5', '0.5', '--goal', '19.5', '19.5', '--algorithm',
                'pso', '--plot', png, *POINT)
    assert proc.returncode == 0, proc.stderr
    first = proc.stdout.splitlines()[0]
    assert first.startswith('path found: length ') and '(pso, seed ' in first
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    with Image.open(png) as image:
        assert image.width > 300 and image.height > 300


def test_cost_weight_plans_round_a_costly_band_and_plots_the_field(tmp_path: Path) -> None:
    # a 'scale' map: grey 128 reads as occupancy 50 (below the threshold 65), a band across
    # the middle with a wall through it, so the path must cross the band
    picture = np.full((20, 24), 254, dtype=np.uint8)
    picture[8:12, :] = 128
    picture[2:18, 12] = 0
    Image.fromarray(picture).save(tmp_path / 'band.pgm')
    yaml = tmp_path / 'band.yaml'
    yaml.write_text('image: band.pgm\nresolution: 0.5\norigin: [0.0, 0.0, 0]\nmode: scale\n'
                    'negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.25\n')
    args = (yaml, '--start', '2.0', '1.0', '--goal', '10.0', '9.0', '--seed', '1',
            '--max-time', '0', '--json')
    plain = json.loads(_run(*args).stdout)
    png = tmp_path / 'band.png'
    proc = _run(*args, '--cost-weight', '4', '--plot', png)
    assert proc.returncode == 0, proc.stderr
    costly = json.loads(proc.stdout)
    assert set(costly) == KEYS and costly['feasible']
    assert costly['cost'] > costly['length']  # the band costs 1 + 4 * 0.5 per metre
    assert plain['cost'] == plain['length']
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    refused = _run(*args, '--cost-weight', '-1')
    assert refused.returncode == 2 and '--cost-weight' in refused.stderr


def test_no_path_exits_1(tmp_path: Path) -> None:
    picture = np.zeros((6, 8), dtype=bool)
    picture[:, 4] = True     # a full wall
    path = _write(tmp_path, picture)
    proc = _run(path, '--start', '1.5', '1.5', '--goal', '6.5', '1.5', '--json')
    assert proc.returncode == 1, proc.stderr
    doc = json.loads(proc.stdout)
    assert doc['feasible'] is False and doc['reason'] == 'NO_VALID_PATH'
    assert doc['path'] == [] and doc['length'] is None and doc['exit_code'] == 1
    assert proc.stderr.startswith('igwo-plan: no path: NO_VALID_PATH')
    proc = _run(path, '--start', '4.5', '1.5', '--goal', '6.5', '1.5')
    assert proc.returncode == 1 and proc.stdout == ''
    assert proc.stderr.startswith('igwo-plan: no path: START_OCCUPIED: start (4.5, 1.5) lies '
                                  'on an occupied cell')
    proc = _run(path, '--start', '1.5', '1.5', '--goal', '60', '1.5', '--json')
    assert proc.returncode == 1
    assert json.loads(proc.stdout)['reason'] == 'GOAL_OUTSIDE_MAP'


def test_seed_refine_splits_the_cells_of_a_small_map(tmp_path: Path) -> None:
    """On this fresh paper-like map the whole-cell seed takes the side 3 % longer."""
    generated = paper_maps.generate(5175)
    path = paper_maps.write_map_server(generated, tmp_path)
    query = (path, '--start', *map(str, generated.start), '--goal', *map(str, generated.goal),
             *POINT, '--seed', '1', '--json')
    lengths = {}
    for refine in ('default', '4', '1'):
        proc = _run(*query, *(() if refine == 'default' else ('--seed-refine', refine)))
        assert proc.returncode == 0, proc.stderr
        lengths[refine] = json.loads(proc.stdout)['length']
    optimum = generated.shortest()[0]
    assert lengths['default'] == lengths['4'] < optimum * 1.001
    assert lengths['1'] > optimum * 1.02
    assert 'must be 1..256, got 0' in _one_line_error(_run(*query[:-1], '--seed-refine', '0'))


@pytest.mark.parametrize(('args', 'needle'), [
    (('--start', 'a', '1', '--goal', '1', '1'), 'not a number'),
    (('--start', 'nan', '1', '--goal', '1', '1'), 'not a finite number'),
    (('--start', '1', '1'), 'required: --goal'),
    (('--start', '1', '1', '--goal', '2', '2', '--algorithm', 'abc'), 'invalid choice'),
    (('--start', '1', '1', '--goal', '2', '2', '--agents', '0'), 'must be >= 1'),
])
def test_bad_arguments_exit_2(map1: Path, args: tuple[str, ...], needle: str) -> None:
    assert needle in _one_line_error(_run(map1, *args))


def test_bad_files_exit_2(tmp_path: Path) -> None:
    common = ('--start', '0.5', '0.5', '--goal', '1.5', '1.5')
    assert 'cannot read map file' in _one_line_error(_run(tmp_path / 'nope.yaml', *common))
    bad = tmp_path / 'bad.yaml'
    bad.write_text('image: [unclosed\n')
    assert 'malformed YAML' in _one_line_error(_run(bad, *common))
    rotated = _write(tmp_path, np.zeros((3, 3), dtype=bool), 'rot', yaw=0.5)
    assert 'yaw' in _one_line_error(_run(rotated, *common))
    plain = _write(tmp_path, np.zeros((3, 3), dtype=bool), 'plain')
    message = _one_line_error(_run(plain, *common, '--plot', tmp_path / 'no' / 'x.png'))
    assert 'no directory' in message


def test_inflation_keeps_the_path_out_of_the_band() -> None:
    """The path at --inflation 0.2 avoids the 0.2 m band, the one at 0 does not."""
    band = mapfile.load_grid(MAPS / 'depot.yaml', inflation_radius=0.2)
    query = (MAPS / 'depot.yaml', '--start', '2.0', '2.0', '--goal', '27.0', '13.0',
             '--seed', '1', '--json')
    entered = {}
    for radius in ('0.2', '0'):
        proc = _run(*query, '--inflation', radius)
        assert proc.returncode == 0, proc.stderr
        doc = json.loads(proc.stdout)
        assert doc['feasible'] and doc['length'] >= math.dist((2.0, 2.0), (27.0, 13.0))
        cells = band.world_to_cell(interpolate(np.array(doc['path']), 0.01))
        entered[radius] = int(band.blocked[cells[:, 1], cells[:, 0]].sum())
    assert entered['0.2'] == 0
    assert entered['0'] > 0  # else this query could not tell --inflation from no inflation


def test_grid_options_match_the_node(tmp_path: Path) -> None:
    """--occupied-threshold and --unknown-is-free act; an unknown start or goal is named so."""
    values = np.zeros((6, 8), dtype=np.uint8)   # raw mode: the pixel is the occupancy
    values[:, 4] = 255           # above 100: unknown
    values[2, 6] = 45            # free at threshold 65, occupied at 40
    Image.fromarray(values).save(tmp_path / 'u.pgm')
    path = tmp_path / 'u.yaml'
    path.write_text('image: u.pgm\nresolution: 1.0\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n'
                    'occupied_thresh: 0.65\nfree_thresh: 0.25\nmode: raw\n')
    common = (path, '--inflation', '0', '--seed', '1', '--json')
    proc = _run(*common, '--start', '1.5', '1.5', '--goal', '4.5', '1.5')
    assert proc.returncode == 1
    doc = json.loads(proc.stdout)
    assert doc['reason'] == 'GOAL_OCCUPIED' and 'unknown cell' in doc['message']
    assert 'unknown cell' in proc.stderr
    proc = _run(*common, '--start', '4.5', '1.5', '--goal', '1.5', '1.5')
    assert json.loads(proc.stdout)['reason'] == 'START_OCCUPIED'
    assert 'start (4.5, 1.5) lies on an unknown cell' in proc.stderr
    # On the edge of the unknown column (its own cell is free): the unknown cell it touches.
    proc = _run(*common, '--start', '1.5', '1.5', '--goal', '5', '1.5')
    assert 'goal (5, 1.5) lies on an unknown cell' in proc.stderr, proc.stderr
    proc = _run(*common, '--start', '1.5', '1.5', '--goal', '4.5', '1.5', '--unknown-is-free')
    assert proc.returncode == 0, proc.stderr
    goal = ('--start', '5.5', '1.5', '--goal', '6.5', '3.5')   # row 2 from the top = y 3
    assert _run(*common, *goal).returncode == 0
    proc = _run(*common, *goal, '--occupied-threshold', '40')
    assert proc.returncode == 1
    assert 'occupied cell (occupancy 45 >= --occupied-threshold 40)' in proc.stderr
