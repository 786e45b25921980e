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

"""The Table I experiment: the paper's consistency checks, ranking helpers and its CLI."""

import json
from pathlib import Path
import subprocess

from conftest import executable
from igwo_planner.experiments.benchmarks_findings import order_string
from igwo_planner.experiments.benchmarks_paper import paper_checks
from igwo_planner.experiments.stats import compare, ranks
import numpy as np
import pytest


def test_table_i_consistency_checks_flag_the_impossible_entries() -> None:
    notes = '\n'.join(paper_checks())
    assert 'F8 IGWO avg = -1.63E+06 is below the global minimum' in notes
    assert 'F2 IGWO: std 1.23E-39' in notes  # below one ulp of the mean
    assert 'F8 PSO: avg -6.84E-03 is worse than the mean best of 40 uniform' in notes
    assert 'ranks first on F2' in notes and 'ranks first on F10' in notes
    assert 'ranks first on F1,' not in notes and 'F1 IGWO' not in notes


def test_ranking_helpers() -> None:
    means = {'igwo': 0.0, 'gwo': 1.0, 'pso': 1.0, 'woa': -1.0}
    assert ranks(means) == {'igwo': 2, 'gwo': 3, 'pso': 3, 'woa': 1}
    assert order_string(means) == 'WOA < IGWO < GWO = PSO'
    a, b = np.arange(30.0), np.arange(30.0) + 100
    assert compare(a, b)[0] == '+' and compare(b, a)[0] == '-'
    assert compare(a, a.copy()) == ('=', 1.0)


def test_cli_writes_json_markdown_and_figures(tmp_path: Path) -> None:
    cmd = [executable('igwo-experiments'), 'benchmarks', '--runs', '2', '--agents', '6',
           '--iterations', '4', '--equal-evaluations', '--ablation', '--quiet',
           '--jobs', '2', '--out', str(tmp_path)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stderr
    doc = json.loads((tmp_path / 'benchmarks.json').read_text())
    igwo_f1 = [r for r in doc['records'] if r['function'] == 'F1' and r['label'] == 'igwo']
    assert len(igwo_f1) == 1 and len(igwo_f1[0]['final']) == 2
    assert len(igwo_f1[0]['history'][0]) == 4 and igwo_f1[0]['evaluations'] == 6 + 3 * 6 * 4
    gwo_equal = [r for r in doc['records'] if r['function'] == 'F1' and r['label'] == 'gwo'
                 and r['iterations'] == 12]
    assert gwo_equal and gwo_equal[0]['evaluations'] == igwo_f1[0]['evaluations']
    md = (tmp_path / 'benchmarks.md').read_text()
    for heading in ('## Headline', '## Table I, paper budget', '## Equal objective evaluations',
                    '## Ablation', '## F8 and bound handling', '## Table I consistency'):
        assert heading in md
    assert md.count('-> **') >= 13  # one ranking line per function
    assert (tmp_path / 'benchmarks_figures' / 'convergence_F1.png').stat().st_size > 1000
    # Rebuilding from the JSON gives the same report (wall time aside).
    again = tmp_path / 'again'
    done = subprocess.run([executable('igwo-experiments'), 'benchmarks', '--from-json',
                           str(tmp_path / 'benchmarks.json'), '--no-figures', '--out',
                           str(again)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    rebuilt = (again / 'benchmarks.md').read_text()
    assert rebuilt.split('## Headline')[1].split('## Convergence')[0].strip() == \
        md.split('## Headline')[1].split('## Convergence')[0].strip()


@pytest.mark.parametrize('args', [['--algorithms', 'igwo,cmaes'], ['--runs', '0']])
def test_cli_errors_are_one_line(args: list[str], tmp_path: Path) -> None:
    done = subprocess.run([executable('igwo-experiments'), 'benchmarks', *args, '--out',
                           str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) <= 2 and 'Traceback' not in done.stderr
