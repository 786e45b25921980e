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
The Table I report: ``benchmarks.md`` (tables, rankings, ablations), Fig. 3 PNGs, the JSON.

Layout and file names are the shared ones of :func:`igwo_planner.experiments.report.write_report`.
"""

from collections.abc import Iterable
from pathlib import Path

from igwo_planner.experiments import report
from igwo_planner.experiments.benchmarks import (
    ABLATION, OPTION_VARIANTS, Results, shifted_functions, standard_functions, write_json)
from igwo_planner.experiments.benchmarks_findings import (
    counts, headline, ranking_lines, shift_survival)
from igwo_planner.experiments.benchmarks_paper import (
    paper_checks, paper_key, PAPER_PROTOCOL, PAPER_TABLE_I)
from igwo_planner.experiments.report import ALGORITHM_NAMES, COLOURS, fmt
from igwo_planner.experiments.stats import compare, LEVEL, mean_std, ranks
from igwo_planner.optim import functions
import numpy as np


def _budget_line(results: Results, budget: str) -> str:
    p = results.protocol
    if budget == 'paper':
        kind = ("the paper's protocol" if (p.agents, p.iterations) == PAPER_PROTOCOL[1:3]
                else "equal iterations as in the paper's protocol, which has "
                f'{PAPER_PROTOCOL[1]} x {PAPER_PROTOCOL[2]}')
        return (f'{p.agents} agents x {p.iterations} iterations for every algorithm ({kind}; '
                f'IGWO evaluates 3 x {p.agents} rows per iteration, so it '
                f'uses {results.evaluation_budget} evaluations, GWO/PSO/WOA '
                f'{p.agents * (p.iterations + 1)}).')
    its = ', '.join(f'{ALGORITHM_NAMES.get(k, k)} {results.equal_iterations[k]}'
                    for k in p.algorithms)
    return (f'{results.evaluation_budget} objective evaluations for every algorithm '
            f'(iterations: {its}).')


def _table_rows(results: Results, names: list[str], budget: str,
                with_paper: bool) -> list[str]:
    algos = list(results.protocol.algorithms)
    head = '| F | Algorithm | Mean | Std | Rank |'
    sep = '|---|---|---|---|---|'
    if with_paper:
        head += ' Paper avg | Paper std | Paper rank |'
        sep += '---|---|---|'
    head += ' IGWO vs it (p) |' if 'igwo' in algos else ''
    sep += '---|' if 'igwo' in algos else ''
    lines = [head, sep]
    for fn in names:
        recs = {a: results.get(fn, a, budget) for a in algos}
        if any(r is None for r in recs.values()):
            continue
        stats = {a: mean_std(r.final) for a, r in recs.items()}
        our_rank = ranks({a: s[0] for a, s in stats.items()})
        paper_fn = paper_key(fn)
        paper = PAPER_TABLE_I.get(paper_fn) if with_paper else None
        paper_rank = ranks({a: paper[a][0] for a in algos if a in paper}) if paper else {}
        for a in sorted(algos, key=lambda k: our_rank[k]):
            mean, std = stats[a]
            cells = [fn, ALGORITHM_NAMES[a], fmt(mean), fmt(std), str(our_rank[a])]
            if with_paper:
                if paper and a in paper:
                    cells += [fmt(paper[a][0]), fmt(paper[a][1]), str(paper_rank[a])]
                else:
                    cells += ['', '', '']
            if 'igwo' in algos:
                if a == 'igwo':
                    cells.append('')
                else:
                    sign, p = compare(recs['igwo'].final, recs[a].final)
                    cells.append(f'{sign} ({p:.1g})')
            if our_rank[a] == 1:
                cells[1] = f'**{cells[1]}**'
            lines.append('| ' + ' | '.join(cells) + ' |')
    return lines


def ablation_table(results: Results, names: list[str], budget: str,
                   labels: Iterable[str]) -> list[str]:
    """Means per function (rows) and variant (columns), best in bold, sign vs column 1."""
    labels = list(labels)
    pretty = {'gwo': 'GWO', 'gwo+acp': 'GWO+ACP', 'gwo+lobl': 'GWO+LOBL', 'igwo': 'IGWO'}
    head = '| F | ' + ' | '.join(pretty.get(lbl, lbl) for lbl in labels) + ' |'
    lines = [head, '|---' * (len(labels) + 1) + '|']
    signs: dict[str, list[str]] = {lbl: [] for lbl in labels[1:]}
    for fn in names:
        recs = {lbl: results.get(fn, lbl, budget) for lbl in labels}
        if not all(recs.values()):
            continue
        means = {lbl: float(np.mean(r.final)) for lbl, r in recs.items()}
        best = min(means.values())
        cells = [fn]
        for lbl in labels:
            text = fmt(means[lbl])
            if lbl != labels[0]:
                sign, _ = compare(recs[lbl].final, recs[labels[0]].final)
                signs[lbl].append(sign)
                text += f' ({sign})'
            cells.append(f'**{text}**' if means[lbl] == best else text)
        lines.append('| ' + ' | '.join(cells) + ' |')
    lines.append('| win/tie/loss vs ' + pretty.get(labels[0], labels[0]) + ' | | '
                 + ' | '.join(counts(signs[lbl]) for lbl in labels[1:]) + ' |')
    return lines


def options_table(results: Results) -> list[str]:
    """One-at-a-time IGWO option alternatives vs the defaults: win/tie/loss per suite."""
    p = results.protocol
    suites = [('F1-F13', standard_functions(p.dim))]
    if p.shifted:
        suites.append(('shifted', shifted_functions(p.dim)))
    head = '| Alternative to the default | ' + ' | '.join(
        f'{name}: better/same/worse' for name, _ in suites) + ' |'
    lines = [head, '|---' * (len(suites) + 1) + '|']
    for label in OPTION_VARIANTS:
        cells = [f'`{label}`']
        for _, fns in suites:
            signs = []
            for fn in fns:
                a, b = results.get(fn, 'igwo[' + label + ']'), results.get(fn, 'igwo')
                if a is not None and b is not None:
                    signs.append(compare(a.final, b.final)[0])
            cells.append(counts(signs))
        lines.append('| ' + ' | '.join(cells) + ' |')
    return lines


def options_detail(results: Results, names: list[str]) -> list[str]:
    """Mean per function for the default IGWO and every one-at-a-time alternative."""
    labels = ['igwo'] + ['igwo[' + lbl + ']' for lbl in OPTION_VARIANTS]
    head = '| F | default | ' + ' | '.join(f'`{lbl}`' for lbl in OPTION_VARIANTS) + ' |'
    lines = [head, '|---' * (len(labels) + 1) + '|']
    for fn in names:
        recs = [results.get(fn, lbl) for lbl in labels]
        if not all(recs):
            continue
        means = [float(np.mean(r.final)) for r in recs]
        cells = [fn, fmt(means[0])]
        for rec, mean in zip(recs[1:], means[1:], strict=True):
            sign, _ = compare(rec.final, recs[0].final)
            cells.append(f'{fmt(mean)} ({sign})')
        lines.append('| ' + ' | '.join(cells) + ' |')
    return lines


def f8_section(results: Results) -> list[str]:
    """F8 with and without bound handling: where values below -12569.5 come from."""
    bench = functions.get('F8', results.protocol.dim)
    lines = ['| Variant | Mean | Std | Min | Max |', '|---|---|---|---|---|']
    for label in ('igwo', 'igwo[boundary=random]', 'igwo[boundary=none]', 'gwo',
                  'gwo[boundary=none]'):
        rec = results.get('F8', label)
        if rec is None:
            continue
        mean, std = mean_std(rec.final)
        lines.append(f'| {label} | {fmt(mean)} | {fmt(std)} | {fmt(float(rec.final.min()))} '
                     f'| {fmt(float(rec.final.max()))} |')
    lines.append('')
    lines.append(f"F8's minimum on [-500, 500]^{bench.dim} is {bench.optimum:.4f} "
                 f'(x_i = 420.9687). Outside the box -x sin(sqrt|x|) is unbounded below, so an '
                 'implementation that lets agents leave the box (or evaluates them before '
                 'clipping) reports arbitrarily low values; with no bound handling at all the '
                 "runs diverge to the values above. The paper's -1.63E+6 +- 1.87E+6 lies "
                 'between the two: some agents were evaluated outside the box. It is not a '
                 'result on F8 and should not be ranked.')
    return lines


def convergence_plot(results: Results, function: str, path: Path) -> bool:
    """
    Plot Fig. 3 style: mean best-so-far error (f - f*) per iteration, log scale, 4 curves.

    Left: paper budget against iterations; right: equal evaluations against evaluations.
    Exact zeros are drawn at the bottom of the axis.
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    p = results.protocol
    bench = functions.get(function, p.dim)
    budgets = ['paper'] + (['equal'] if p.equal_evaluations else [])
    curves = {}
    for budget in budgets:
        for a in p.algorithms:
            rec = results.get(function, a, budget)
            if rec is None:
                return False
            err = np.maximum(rec.history.mean(axis=0) - bench.optimum, 0.0)
            per_iter = (rec.evaluations - p.agents) / max(rec.task.iterations, 1)
            x = (np.arange(1, rec.task.iterations + 1) if budget == 'paper'
                 else p.agents + per_iter * np.arange(1, rec.task.iterations + 1))
            curves[budget, a] = (x, err)
    positive = [e[e > 0].min() for _, e in curves.values() if np.any(e > 0)]
    floor = max(min(positive) / 10, 1e-300) if positive else 1e-300
    fig, axes = plt.subplots(1, len(budgets), figsize=(4.2 * len(budgets), 3.2), dpi=80,
                             squeeze=False)
    dashes = {'igwo': '-', 'gwo': '--', 'pso': '-.', 'woa': ':'}
    for ax, budget in zip(axes[0], budgets, strict=True):
        for a in p.algorithms:
            x, err = curves[budget, a]
            color, style = COLOURS.get(a, 'k'), dashes.get(a, '-')
            ax.semilogy(x, np.maximum(err, floor), style, color=color,
                        label=ALGORITHM_NAMES.get(a, a), linewidth=1.4)
        ax.set_xlabel('iteration' if budget == 'paper' else 'objective evaluations')
        ax.set_title(f'{function} {bench.title}\n'
                     + ('paper budget' if budget == 'paper' else 'equal evaluations'),
                     fontsize=9)
        ax.grid(True, which='major', alpha=0.3)
    axes[0][0].set_ylabel('mean best f - f*' if bench.optimum else 'mean best f')
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return True


def write_markdown(results: Results, path: Path, figures: dict[str, str],
                   command: str) -> None:
    """Write the report: headline, Table I side by side, rankings, shift, ablations."""
    p = results.protocol
    fns = standard_functions(p.dim)
    out = ["# Benchmark functions: the paper's Table I, reproduced and stress-tested", '',
           f'Generated by `{command}` ({p.runs} runs per cell, dim {p.dim}, seeds '
           f'{p.seed}..{p.seed + p.runs - 1}; {len(results.records) * p.runs} optimizer runs '
           f'in {results.wall_time:.0f} s wall). Do not edit by hand: `make bench` reruns '
           'this command with `--out results/benchmarks` and copies `benchmarks.md` and '
           "`benchmarks_figures/` here; the run's `benchmarks.json` stays in "
           '`results/benchmarks/` (not shipped here: its histories are large), and '
           '`--from-json results/benchmarks/benchmarks.json` rebuilds the report from it '
           'without rerunning.', '',
           'Implementations: `igwo_planner.optim` (IGWO eq. 1-10 with defaults '
           '`acp_selection=greedy, lobl_selection=greedy, lens_k=adaptive, '
           'leader_refresh=iteration, boundary=clip`; GWO with leader demotion; PSO and WOA with '
           "the settings of the GWO/WOA authors' reference codes). Functions: "
           '`igwo_planner.optim.functions`. Mean/std are over the final best-so-far values; '
           'std uses ddof=1. Ranks are by mean. "IGWO vs it": two-sided Mann-Whitney U, '
           f'`+` IGWO significantly better, `-` worse, `=` no difference at p < {LEVEL}.', '',
           '## Headline', '']
    out += headline(results)
    out += ['', '## Table I, paper budget', '', _budget_line(results, 'paper'), '']
    out += _table_rows(results, fns, 'paper', with_paper=True)
    out += ['', 'F6 is the step function as the papers write it; F6c is F6 as the GWO '
            "reference code computes it, which is what Table I's F6 column matches, so the "
            'paper columns are shown beside F6c.', '', "### Did the paper's ranking "
            'reproduce? (paper budget)', '']
    out += ranking_lines(results, fns, 'paper')
    if p.equal_evaluations:
        out += ['', '## Equal objective evaluations', '', _budget_line(results, 'equal'), '']
        out += _table_rows(results, fns, 'equal', with_paper=False)
        out += ['', '### Ranking against the paper at equal evaluations', '']
        out += ranking_lines(results, fns, 'equal')
    if p.shifted:
        sh = shifted_functions(p.dim)
        out += ['', '## Shifted suite', '',
                'Same landscapes with the optimum moved to centre + s x half-width, '
                '|s_i| in [0.2, 0.6] (F8 unshifted: its optimum is already near the edge). '
                'Eq. (8) multiplies the centroid by r3 < 1 (a pull towards the origin) and '
                'eq. (10) with k > 1 maps x to centre - (x - centre) / k (a pull towards the '
                'box centre). GWO and WOA have a milder form of the same bias: their step '
                '|C X_p - X| with C in [0, 2] scales with |X_p|, the distance of the leader '
                'from the origin, so they converge far more precisely near the origin. '
                "PSO's update is translation invariant.", '',
                "### How much of IGWO's advantage survives the shift (paper budget)", '',
                'IGWO/GWO is the ratio of mean errors to the known optimum (< 1: IGWO '
                'better).', '']
        out += shift_survival(results)
        out += ['', '### Shifted, paper budget', '']
        out += _table_rows(results, sh, 'paper', with_paper=False)
        if p.equal_evaluations:
            out += ['', '### Shifted, equal evaluations', '']
            out += _table_rows(results, sh, 'equal', with_paper=False)
    if p.ablation:
        out += ['', '## Ablation: GWO, GWO+ACP, GWO+LOBL, IGWO', '',
                'GWO+ACP = `minimize(..., algorithm="igwo", lobl=False)`, GWO+LOBL = '
                '`acp=False` (IGWO with both off is bit-for-bit GWO). Signs compare with '
                'GWO (Mann-Whitney U).', '', '### F1-F13, paper budget', '']
        out += ablation_table(results, fns, 'paper', ABLATION)
        if p.equal_evaluations:
            its = ', '.join(f'{lbl} {results.equal_iterations[lbl]}' for lbl in ABLATION)
            out += ['', f'### F1-F13, equal evaluations (iterations: {its})', '']
            out += ablation_table(results, fns, 'equal', ABLATION)
        if p.shifted:
            out += ['', '### Shifted, paper budget', '']
            out += ablation_table(results, shifted_functions(p.dim), 'paper', ABLATION)
            if p.equal_evaluations:
                out += ['', '### Shifted, equal evaluations', '']
                out += ablation_table(results, shifted_functions(p.dim), 'equal', ABLATION)
    if p.options_ablation:
        out += ['', "## IGWO's open choices, one at a time", '',
                "Each row changes one option of IGWO's defaults and compares "
                f'{p.runs} runs per function with default IGWO at the paper budget '
                f'(better/same/worse: Mann-Whitney U, p < {LEVEL}).', '']
        out += options_table(results)
        out += ['', '### Means per function (sign: alternative vs default)', '']
        out += options_detail(results, standard_functions(p.dim))
        if p.shifted:
            out += ['', '### Shifted', '']
            out += options_detail(results, shifted_functions(p.dim))
    out += ['', '## F8 and bound handling', '']
    out += f8_section(results)
    out += ['', '## Table I consistency', '',
            'Automatic checks of the printed values (allowing for 3-digit rounding), plus '
            'notes:', '']
    out += [f'- {note}' for note in paper_checks()]
    if figures:
        out += ['', '## Convergence (paper Fig. 3)', '',
                'Mean over runs of the best-so-far error f - f* (log scale; exact zeros at '
                'the bottom of the axis).', '']
        out += [f'![{fn}]({rel})' for fn, rel in figures.items()]
    path.write_text('\n'.join(out) + '\n')


def _draw(results: Results, directory: Path) -> dict[str, str]:
    """Write one convergence PNG per function that has every curve; {function: file}."""
    names = standard_functions(results.protocol.dim)
    if results.protocol.shifted:
        names += shifted_functions(results.protocol.dim)
    return {fn: f'convergence_{fn}.png' for fn in names
            if convergence_plot(results, fn, directory / f'convergence_{fn}.png')}


def write_report(results: Results, out_dir: Path, command: str,
                 figures: bool = True) -> dict[str, Path]:
    """Write benchmarks.json, benchmarks.md and the convergence PNGs under ``out_dir``."""
    return report.write_report(results, out_dir, 'benchmarks', command,
                               write_json=write_json, write_markdown=write_markdown,
                               draw=_draw if figures else None)
