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
The Table III report: ``maps.md`` (a table per condition, the paper's differences), Fig. 2.

Layout and file names are the shared ones of :func:`igwo_planner.experiments.report.write_report`.
"""

from __future__ import annotations

import math
from pathlib import Path

from igwo_planner.experiments import paper_maps, report
from igwo_planner.experiments.maps import (
    CONDITIONS, differences, PAPER_PROTOCOL, PAPER_TABLE_III, Results, summarize, write_json)
from igwo_planner.experiments.report import ALGORITHM_NAMES, COLOURS
import numpy as np


def _f(value: float, digits: int = 2) -> str:
    return '—' if value is None or not math.isfinite(value) else f'{value:.{digits}f}'


def _table(results: Results, condition: str) -> list[str]:
    proto = results.protocol
    lines = ['| map | method | mean | best | std | collision-free | Table III | shortest '
             '| mean / shortest | colliding best: length, nO | time / run |',
             '|---|---|---|---|---|---|---|---|---|---|---|']
    for name in proto.maps:
        shortest = results.shortest[name]
        for algorithm in proto.algorithms:
            c = summarize(results.select(condition, name, algorithm))
            paper = PAPER_TABLE_III.get(name, {}).get(algorithm, math.nan)
            colliding = (f'{_f(c.colliding_length)} m, {_f(c.colliding_contacts, 1)}'
                         if c.feasible < c.runs and math.isfinite(c.colliding_length) else '—')
            lines.append(
                f'| {name} | {ALGORITHM_NAMES[algorithm]} | {_f(c.mean)} | {_f(c.best)} '
                f'| {_f(c.std)} '
                f'| {c.feasible}/{c.runs} | {_f(paper)} | {_f(shortest)} '
                f'| {_f(c.mean / shortest, 4)} | {colliding} | {_f(c.time_s * 1e3, 0)} ms |')
    return lines


def _difference_lines(results: Results, condition: str) -> list[str]:
    diffs = differences(results, condition)
    if not diffs:
        return []
    n = len(results.protocol.maps)
    lines = ['| IGWO shorter than | paper | ours (mean over maps) | per map | IGWO shorter '
             'on average? | maps IGWO significantly shorter / longer | Mann-Whitney p per map |',
             '|---|---|---|---|---|---|---|']
    for other, d in diffs.items():
        per_map = ', '.join(f'{_f(v)}' for v in d['per_map'].values())
        p = ', '.join('—' if not math.isfinite(v) else f'{v:.2g}'
                      for v in d['p_values'].values())
        holds = 'yes' if d['holds'] else ('n/a' if not math.isfinite(d['mean']) else 'no')
        used = '' if d['maps_used'] == n else f' ({d["maps_used"]} of {n} maps)'
        lines.append(f'| {ALGORITHM_NAMES[other]} | {_f(d["paper"])} m '
                     f'| {_f(d["mean"])} m{used} '
                     f'| {per_map} | {holds} | {d["significantly_shorter_maps"]} / '
                     f'{d["significantly_longer_maps"]} | {p} |')
    return lines


def _headline(results: Results) -> list[str]:
    proto = results.protocol
    out = [] if (proto.runs, proto.agents, proto.iterations) == PAPER_PROTOCOL else [
        f"- **Not the paper's protocol** ({PAPER_PROTOCOL[0]} runs of {PAPER_PROTOCOL[1]} "
        f'agents x {PAPER_PROTOCOL[2]} iterations; this run: {proto.runs} of {proto.agents} x '
        f'{proto.iterations}): the figures below describe this run only.']
    total = {c: [r for r in results.runs if r.condition == c] for c in proto.conditions}
    for condition, runs in total.items():
        free = sum(r.feasible for r in runs)
        out.append(f'- **{condition}**: {free} of {len(runs)} runs (all methods and maps) '
                   'returned a collision-free path.')
    for condition in proto.conditions:
        diffs = differences(results, condition)
        if not diffs:
            continue
        parts = [f'{ALGORITHM_NAMES[o]} {_f(d["mean"])} m (paper {_f(d["paper"])} m)'
                 for o, d in diffs.items()]
        which = {1: 'the one compared', 2: 'both compared', 3: 'all three'}[len(diffs)]
        verdict = (f'IGWO is shorter than {which} on average' if all(
            d['holds'] for d in diffs.values()) else "the paper's ordering does not hold "
            f'for {which}' if all(math.isfinite(d['mean']) for d in diffs.values()) else
            'not computable where a method has no collision-free run')
        out.append(f'- **{condition}**, IGWO shorter than: {", ".join(parts)}; {verdict}.')
    for condition in proto.conditions:
        if 'igwo' not in proto.algorithms:
            continue
        ratios, shares = [], []
        for name in proto.maps:
            c = summarize(results.select(condition, name, 'igwo'))
            shares.append(f'{name} {c.feasible / c.runs:.0%}')
            if c.feasible:
                ratios.append(f'{name} {c.median / results.shortest[name]:.4f}')
        ratio = (f'median IGWO length / exact shortest: {", ".join(ratios)}' if ratios else
                 'no collision-free IGWO run')
        out.append(f'- **{condition}**: IGWO collision-free runs {", ".join(shares)}; '
                   f'{ratio}.')
    return out


def write_markdown(results: Results, path: Path, figures: dict[str, str], command: str) -> None:
    """Write the report: protocol, headline, a table per condition, differences, figures."""
    proto = results.protocol
    lines = [
        '# Paper map experiment (Table III, Fig. 2)', '',
        f'Generated by `{command}` ({len(results.runs)} runs, {results.wall_time:.0f} s wall '
        'time). Every run is in `maps.json`.', '',
        f'Protocol: {proto.runs} run{"s" if proto.runs != 1 else ""} per map, condition and '
        f'method (run r uses seed '
        f'{proto.seed} + r for every method), {proto.agents} agents, {proto.iterations} '
        f'iterations, m = {proto.waypoints}, P = {proto.penalty:g}, no time limit. Maps: '
        'igwo_planner.experiments.paper_maps (seeds '
        f'{", ".join(str(paper_maps.paper_map(n).seed) for n in proto.maps)}; 20 x 20 cells '
        "of 1 m, start (0.5, 0.5), goal (19.5, 19.5)); the paper's own maps are not "
        "published, so the Table III column is the paper's figure for *its* map of that "
        'number, a reference for the scale only. "shortest" is the exact any-angle shortest '
        'path (visibility graph, igwo_planner.visibility): a lower bound no collision-free '
        'path can beat. mean / best / std are over the collision-free runs; "colliding best" '
        'gives the mean length and number of touched blocked cells (nO) of the runs whose '
        'best path collides.', '',
        '## Headline', '', *_headline(results), '',
    ]
    for condition in proto.conditions:
        lines += [f'## Condition `{condition}`: {CONDITIONS[condition][2]}', '',
                  *_table(results, condition), '']
        diff = _difference_lines(results, condition)
        if diff:
            lines += ["The paper's three differences (mean over the maps of the other "
                      "method's mean minus IGWO's; positive = IGWO shorter). Means are over "
                      'collision-free runs only, so where the collision-free shares differ '
                      'the comparison flatters the method that succeeds less often:', '',
                      *diff, '']
        if condition in figures:
            lines += [f'![Fig. 2, {condition}]({figures[condition]})', '']
    path.write_text('\n'.join(lines))


def fig2(results: Results, condition: str, path: Path) -> None:
    """
    Fig. 2 layout: each map with every method's best path, then convergence curves.

    The legends sit under the maps (inside, they hid obstacles); each names only what is
    drawn, the start and goal included.
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    proto = results.protocol
    n = len(proto.maps)
    fig, axes = plt.subplots(2, n, figsize=(3.3 * n, 8.0), squeeze=False)
    for j, name in enumerate(proto.maps):
        m = paper_maps.paper_map(name)
        ax = axes[0, j]
        ax.imshow(~m.occupied, origin='lower', cmap='gray', extent=(0, 20, 0, 20), vmin=0,
                  vmax=1, interpolation='nearest')
        shortest = np.array(results.shortest_paths[name])
        ax.plot(shortest[:, 0], shortest[:, 1], '--', color='#ff9800', lw=1.2,
                label=f'shortest {results.shortest[name]:.2f}')
        for algorithm in proto.algorithms:
            runs = results.select(condition, name, algorithm)
            feasible = [r for r in runs if r.feasible]
            colliding = [r for r in runs if not r.feasible and len(r.path) >= 2]
            if feasible:
                best = min(feasible, key=lambda r: r.length)
                style, label = '-', f'{ALGORITHM_NAMES[algorithm]} {best.length:.2f}'
            elif colliding:   # show what the optimizer settled on (eq. 11's flaw)
                best = min(colliding, key=lambda r: r.objective)
                style = ':'
                label = f'{ALGORITHM_NAMES[algorithm]} collides (nO {best.n_obstacles})'
            else:
                continue
            p = np.array(best.path)
            ax.plot(p[:, 0], p[:, 1], style, color=COLOURS[algorithm], lw=1.3, label=label)
        ax.plot(*m.start, 'o', color='#00c853', ms=6, label='start', ls='none')
        ax.plot(*m.goal, '*', color='#ffd600', ms=10, mec='k', mew=0.5, label='goal',
                ls='none')
        ax.set_title(f'{name}', fontsize=9)
        ax.set_xlim(0, 20)
        ax.set_ylim(0, 20)
        ax.set_xticks([0, 5, 10, 15, 20])
        ax.set_yticks([0, 5, 10, 15, 20])
        ax.set_xlabel('x (m)', fontsize=8)
        if j == 0:
            ax.set_ylabel('y (m)', fontsize=8)
        ax.tick_params(labelsize=7)
        ax.legend(fontsize=6, loc='upper center', bbox_to_anchor=(0.5, -0.16), ncol=2,
                  frameon=False)
        ax = axes[1, j]
        for algorithm in proto.algorithms:
            histories = [r.history for r in results.select(condition, name, algorithm)
                         if r.history]
            if not histories:
                continue
            width = max(len(h) for h in histories)
            padded = np.array([h + [h[-1]] * (width - len(h)) for h in histories])
            ax.plot(np.arange(1, width + 1), np.median(padded, axis=0),
                    color=COLOURS[algorithm], lw=1.2, label=ALGORITHM_NAMES[algorithm])
        ax.axhline(results.shortest[name], color='#ff9800', ls='--', lw=0.8,
                   label='shortest')
        lo, hi = ax.get_ylim()
        if lo > 0 and hi / lo > 10:   # infeasible plateaus (P x nO or the offset) vs lengths
            ax.set_yscale('log')
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_xlabel('iteration', fontsize=8)
        if j == 0:
            ax.set_ylabel('objective (median over runs)', fontsize=8)
        ax.set_title(f'objective, {name}', fontsize=9)
        ax.legend(fontsize=6)
        ax.tick_params(labelsize=7)
    fig.suptitle(f'{condition}: {CONDITIONS[condition][2]}', fontsize=9)
    fig.tight_layout(h_pad=4.5)  # room for the legends under the maps
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _draw(results: Results, directory: Path) -> dict[str, str]:
    """Write one Fig. 2-style PNG per condition; {condition: file}."""
    out = {}
    for condition in results.protocol.conditions:
        out[condition] = f'fig2_{condition}.png'
        fig2(results, condition, directory / out[condition])
    return out


def write_report(results: Results, out_dir: Path, command: str,
                 figures: bool = True) -> dict[str, Path]:
    """Write maps.json, maps.md and one Fig. 2-style PNG per condition under ``out_dir``."""
    return report.write_report(results, out_dir, 'maps', command, write_json=write_json,
                               write_markdown=write_markdown,
                               draw=_draw if figures else None)
