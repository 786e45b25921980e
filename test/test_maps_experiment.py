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

"""The maps experiment (Table III / Fig. 2) on a tiny budget: bookkeeping, not figures."""

import json
import math
from pathlib import Path
import subprocess

from conftest import executable
from igwo_planner.collision import path_collides
from igwo_planner.experiments import maps as experiment
from igwo_planner.experiments import maps_report, paper_maps
from igwo_planner.planning import plan, PlanConfig
import numpy as np
import pytest

TINY = experiment.Protocol(runs=2, agents=6, iterations=8, maps=('map1', 'map2'), jobs=1)


@pytest.fixture(scope='module')
def results() -> experiment.Results:
    return experiment.run(TINY, progress=False)


def test_every_run_is_there_and_consistent(results: experiment.Results) -> None:
    assert len(results.runs) == 2 * 3 * 4 * 2
    for name in TINY.maps:
        assert results.shortest[name] == pytest.approx(paper_maps.paper_map(name).shortest()[0])
    grids = {name: paper_maps.paper_map(name).grid() for name in TINY.maps}
    for run in results.runs:
        assert run.seed == TINY.seed + run.run
        path = np.array(run.path)
        if run.feasible:
            assert not path_collides(grids[run.map_name], path)
            assert run.length == pytest.approx(np.hypot(*np.diff(path, axis=0).T).sum())
            assert run.length >= results.shortest[run.map_name] - 1e-9
        elif run.condition != 'default':
            # the colliding best path of a random-initialisation run is kept, with its nO
            assert run.n_obstacles > 0 and path_collides(grids[run.map_name], path)
        assert len(run.history) == run.iterations


def test_random_runs_are_what_plan_does(results: experiment.Results) -> None:
    # the paper conditions call minimize directly; plan(init='random') must be the same run
    m = paper_maps.paper_map('map2')
    for condition, objective in (('paper', 'paper'), ('default-objective', 'default')):
        run = results.select(condition, 'map2', 'igwo')[1]
        res = plan(m.grid(), m.start, m.goal, PlanConfig(
            agents=TINY.agents, iterations=TINY.iterations, objective=objective,
            seed=run.seed, max_planning_time=0.0, init='random'))
        assert np.asarray(res.history).tolist() == run.history
        assert res.feasible == run.feasible


def test_differences_are_the_papers_arithmetic() -> None:
    proto = experiment.Protocol(runs=1, maps=('map1', 'map2'), conditions=('paper',),
                                algorithms=('igwo', 'gwo'))
    res = experiment.Results(proto)
    lengths = {('map1', 'igwo'): 28.0, ('map1', 'gwo'): 30.0, ('map2', 'igwo'): 29.0,
               ('map2', 'gwo'): 28.0}
    for (name, algorithm), length in lengths.items():
        res.runs.append(experiment.Run(name, 'paper', algorithm, 0, 0, True, length, 0, length,
                                       1, 1, 20, 0.1, [], [length]))
    d = experiment.differences(res, 'paper')['gwo']
    assert d['per_map'] == {'map1': 2.0, 'map2': -1.0}
    assert d['mean'] == pytest.approx(0.5) and d['holds'] and d['paper'] == 1.70
    cell = experiment.summarize(res.select('paper', 'map1', 'gwo'))
    assert (cell.mean, cell.best, cell.std, cell.feasible) == (30.0, 30.0, 0.0, 1)


def test_report_files(results: experiment.Results, tmp_path: Path) -> None:
    written = maps_report.write_report(results, tmp_path, 'test command')
    doc = json.loads(written['json'].read_text())
    assert len(doc['runs']) == len(results.runs)
    assert doc['maps']['map1']['seed'] == paper_maps.MAP_SEEDS[0]
    assert doc['paper_table_iii']['map4']['woa'] == 30.98
    text = written['md'].read_text()
    assert 'test command' in text and '| map1 | IGWO |' in text and '28.68' in text
    for condition in TINY.conditions:
        png = tmp_path / 'maps_figures' / f'fig2_{condition}.png'
        assert png.read_bytes()[:4] == b'\x89PNG'
        assert f'maps_figures/fig2_{condition}.png' in text


def test_protocol_is_validated() -> None:
    for bad in ({'runs': 0}, {'algorithms': ('abc',)}, {'conditions': ('x',)},
                {'maps': ('map9',)}, {'jobs': -1}):
        with pytest.raises(ValueError):
            experiment.Protocol(**bad)
    assert math.isnan(experiment.summarize([]).mean)


def test_the_maps_command_runs_and_writes_its_report(tmp_path: Path) -> None:
    """``igwo-experiments maps`` as a user runs it: exit 0, the files, a line that says so."""
    out = tmp_path / 'results'
    done = subprocess.run(
        [executable('igwo-experiments'), 'maps', '--runs', '1', '--agents', '4',
         '--iterations', '3', '--algorithms', 'igwo,pso', '--conditions', 'default',
         '--jobs', '1', '--quiet', '--out', str(out)],
        capture_output=True, text=True, timeout=300, env={'PATH': '/usr/bin:/bin',
                                                          'MPLBACKEND': 'Agg'})
    assert done.returncode == 0, done.stderr
    assert done.stderr == ''   # --quiet: no bar
    doc = json.loads((out / 'maps.json').read_text())
    assert len(doc['runs']) == 4 * 2 and doc['protocol']['iterations'] == 3
    assert done.stdout.startswith('8 runs in ') and str(out / 'maps.md') in done.stdout
    text = (out / 'maps.md').read_text()
    assert '--runs 1 --agents 4 --iterations 3' in text   # the command that reruns it
    assert "Not the paper's protocol" in text and 'both compared' not in text
    assert (out / 'maps_figures' / 'fig2_default.png').read_bytes()[:4] == b'\x89PNG'
