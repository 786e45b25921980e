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
What the Table I runs show, in words: orders, verdicts against the paper, the headline.

Every claim is computed from the runs (:class:`.benchmarks.Results`) and the paper's
printed values (:mod:`.benchmarks_paper`), so the prose of the report cannot drift from
the numbers.
"""

import itertools
import math

from igwo_planner.experiments.benchmarks import Results, shifted_functions, standard_functions
from igwo_planner.experiments.benchmarks_paper import (
    PAPER_CLAIM_IGWO_FIRST, PAPER_IMPOSSIBLE, paper_key, PAPER_ORDER, PAPER_PROTOCOL,
    PAPER_READINGS, PAPER_TABLE_I)
from igwo_planner.experiments.report import ALGORITHM_NAMES, fmt
from igwo_planner.experiments.stats import compare, LEVEL, ranks
from igwo_planner.optim import functions
import numpy as np


def order_string(means: dict[str, float]) -> str:
    """Order of algorithms by mean, e.g. ``IGWO < WOA = GWO < PSO``."""
    items = sorted(means.items(), key=lambda kv: (kv[1], kv[0]))
    out = ALGORITHM_NAMES.get(items[0][0], items[0][0])
    for (_, prev), (key, value) in itertools.pairwise(items):
        out += (' = ' if value == prev else ' < ') + ALGORITHM_NAMES.get(key, key)
    return out


def _verdict(ours: dict[str, float], paper: dict[str, float]) -> str:
    ro, rp = ranks(ours), ranks(paper)
    if ro == rp:
        return 'reproduced (same order)'
    if sorted(a for a in ro if ro[a] == 1) == sorted(a for a in rp if rp[a] == 1):
        return 'winner reproduced, order differs'
    return 'NOT reproduced'


def ranking_lines(results: Results, names: list[str], budget: str) -> list[str]:
    """Per function: our order, the paper's order, and whether the ranking reproduced."""
    algos = [a for a in results.protocol.algorithms if a in PAPER_ORDER]
    lines = []
    for fn in names:
        key = paper_key(fn)
        recs = {a: results.get(fn, a, budget) for a in algos}
        if key is None or any(r is None for r in recs.values()):
            continue
        ours = {a: float(np.mean(r.final)) for a, r in recs.items()}
        paper = {a: PAPER_TABLE_I[key][a][0] for a in algos}
        label = fn if key == fn else f'{fn} (vs paper {key})'
        line = (f'- {label}: ours `{order_string(ours)}`; paper `{order_string(paper)}` '
                f'-> **{_verdict(ours, paper)}**')
        fixed = {a: PAPER_READINGS.get((key, a), v) for a, v in paper.items()}
        if fixed != paper:
            line += (f'; reading the misprint as {fmt(fixed["igwo"])}: paper '
                     f'`{order_string(fixed)}` -> **{_verdict(ours, fixed)}**')
        dropped = [a for a in algos if (key, a) in PAPER_IMPOSSIBLE]
        if dropped:
            rest = [a for a in algos if a not in dropped]
            sub_ours = {a: ours[a] for a in rest}
            sub_paper = {a: paper[a] for a in rest}
            line += (f'; the paper\'s {", ".join(ALGORITHM_NAMES[a] for a in dropped)} entry '
                     f'is impossible, without it: ours `{order_string(sub_ours)}`, paper '
                     f'`{order_string(sub_paper)}` -> **{_verdict(sub_ours, sub_paper)}**')
        lines.append(line)
    return lines


def column_agreement(results: Results) -> list[str]:
    """
    Per algorithm: on how many functions our mean matches the paper's within 10x.

    Compared are errors to the known optimum (f - f*); two errors both below 1E-8 count
    as agreeing (both solved to working precision), impossible entries are skipped.
    """
    p = results.protocol
    lines = []
    for a in p.algorithms:
        if a not in PAPER_ORDER:
            continue
        agree, differ = [], []
        for fn in standard_functions(p.dim):
            key = paper_key(fn)
            rec = results.get(fn, a)
            if key is None or rec is None or (key, a) in PAPER_IMPOSSIBLE:
                continue
            opt = functions.get(fn, p.dim).optimum
            ours = float(np.mean(rec.final)) - opt
            theirs = PAPER_READINGS.get((key, a), PAPER_TABLE_I[key][a][0]) - opt
            same = (ours <= 1e-8 and theirs <= 1e-8) or (
                ours > 0 and theirs > 0 and abs(math.log10(ours / theirs)) <= 1.0)
            (agree if same else differ).append(fn)
        lines.append(f'- {ALGORITHM_NAMES[a]}: {len(agree)} of {len(agree) + len(differ)} '
                     f'functions within 10x of Table I'
                     + (f' (differs on {", ".join(differ)})' if differ else '') + '.')
    return lines


def counts(signs: list[str]) -> str:
    """Return wins/ties/losses as ``w/t/l`` from a list of ``+``, ``=``, ``-``."""
    return f'{signs.count("+")}/{signs.count("=")}/{signs.count("-")}'


def _igwo_first(results: Results, names: list[str], budget: str) -> list[str]:
    algos = list(results.protocol.algorithms)
    out = []
    for fn in names:
        recs = {a: results.get(fn, a, budget) for a in algos}
        if all(recs.values()) and ranks({a: float(np.mean(r.final))
                                         for a, r in recs.items()})['igwo'] == 1:
            out.append(fn)
    return out


def _wins(results: Results, names: list[str], budget: str, other: str) -> list[str]:
    out = []
    for fn in names:
        a, b = results.get(fn, 'igwo', budget), results.get(fn, other, budget)
        if a is not None and b is not None:
            out.append(compare(a.final, b.final)[0])
    return out


def _names(items: list[str]) -> str:
    return ', '.join(items) if items else 'none'


def headline(results: Results) -> list[str]:
    """Summarise, in plain words, where the paper reproduced and where it did not."""
    p = results.protocol
    algos = list(p.algorithms)
    if not {'igwo', 'gwo'} <= set(algos):
        return ['- (IGWO and GWO are needed for the headline.)']
    fns = [f for f in standard_functions(p.dim) if paper_key(f)]
    first = _igwo_first(results, fns, 'paper')
    claimed = [f for f in fns if paper_key(f) in PAPER_CLAIM_IGWO_FIRST]
    held = [f for f in claimed if f in first]
    failed = [f for f in claimed if f not in first]
    exact = [f for f in first if float(np.mean(results.get(f, 'igwo').final))
             <= functions.get(f, p.dim).optimum + 4.5e-16]
    last = []
    for f in failed:
        recs = {a: results.get(f, a) for a in algos}
        if ranks({a: float(np.mean(r.final)) for a, r in recs.items()})['igwo'] == len(algos):
            last.append(f)
    paper = (p.runs, p.agents, p.iterations, p.dim) == PAPER_PROTOCOL
    budget = ("the paper's budget" if paper else 'equal iterations') + \
        f' ({p.agents} agents x {p.iterations} iterations, {p.runs} runs, dim {p.dim})'
    lines = [] if paper else [
        f"- **Not the paper's protocol** ({PAPER_PROTOCOL[0]} runs of {PAPER_PROTOCOL[1]} "
        f'agents x {PAPER_PROTOCOL[2]} iterations, dim {PAPER_PROTOCOL[3]}): the verdicts '
        'below describe this run only, not whether the paper reproduces.']
    lines += [
        f'- **Reproduced:** at {budget} IGWO has the best mean on {_names(first)}; of the '
        'ten functions where the paper says IGWO ranks first (F1-F5, F7, F9-F12) that holds '
        f'on {len(held)}: {_names(held)}. '
        + (f'On {_names(exact)} every IGWO run ends at the optimum to double precision '
           '(0; 4.44E-16 on F10), where the paper prints small non-zero means (F1 1.94E-76, '
           'F3 1.91E-62).' if exact else 'No IGWO run ends at the optimum to double '
           'precision.'),
        (f'- **Not reproduced:** {_names(failed)}: IGWO is not first'
         + (f', and on {_names(last)} it is behind every baseline' if last else '')
         if failed else '- **Not reproduced:** no claimed first: IGWO is first on all of '
         'them') + ". The paper's F8 entry for IGWO is impossible for a bounded run, and its "
        'F2 and F10 entries contradict its own text (section "Table I consistency").',
    ]
    printed = corrected = 0
    for line in ranking_lines(results, fns, 'paper'):
        verdicts = line.split('-> **')[1:]
        printed += verdicts[0].startswith('reproduced')
        corrected += verdicts[-1].startswith('reproduced')
    lines.append(f'- The full four-algorithm order of Table I reproduces on {printed} of '
                 f'{len(fns)} functions as printed, on {corrected} when the F10 misprint is '
                 'read as E-16 and the impossible F8 IGWO entry is set aside. Our mean within '
                 'a factor 10 of the printed mean (errors to the optimum; both below 1E-8 '
                 'counts as equal):')
    lines += ['  ' + ln for ln in column_agreement(results)]
    centre = [f for f in fns if not np.any(functions.get(f, p.dim).argmin)]
    other = [f for f in fns if f not in centre]
    for budget, title in (('paper', 'paper budget'), ('equal', 'equal evaluations')):
        if budget == 'equal' and not p.equal_evaluations:
            continue
        best = _igwo_first(results, fns, budget)
        lines.append(
            f'- **Where IGWO wins ({title}):** best on {len([f for f in best if f in centre])} '
            f'of the {len(centre)} functions whose optimum is the centre of the box '
            f'({_names(centre)}) and on {len([f for f in best if f in other])} of the '
            f'{len(other)} others ({_names(other)})'
            + (f'; at equal evaluations ({results.evaluation_budget} per run) the baselines '
               f'run {results.equal_iterations.get("gwo", "?")} iterations'
               if budget == 'equal' else '') + '.')
    if p.shifted:
        sh = shifted_functions(p.dim)
        first_sh = _igwo_first(results, sh, 'paper')
        wins_gwo = _wins(results, sh, 'paper', 'gwo')
        text = (f'- **Shifted optimum:** with the same landscapes moved away from the origin '
                f'IGWO is best on {_names(first_sh)} of F1s-F13s and against GWO wins/ties/'
                f'loses {counts(wins_gwo)}. ACP (eq. 8 scales the centroid by r3 < 1) and '
                'LOBL (eq. 10 with k > 1 shrinks towards the box centre) pull agents towards '
                'the origin.')
        if p.ablation:
            def vs_gwo(label: str, names: list[str]) -> str:
                signs = []
                for fn in names:
                    a, b = results.get(fn, label), results.get(fn, 'gwo')
                    if a is not None and b is not None:
                        signs.append(compare(a.final, b.final)[0])
                return counts(signs)

            text += (' Ablation, win/tie/loss against GWO on F1-F13 vs on the shifted suite: '
                     f'GWO+ACP {vs_gwo("gwo+acp", fns)} vs {vs_gwo("gwo+acp", sh)}, '
                     f'GWO+LOBL {vs_gwo("gwo+lobl", fns)} vs {vs_gwo("gwo+lobl", sh)}.')
        lines.append(text)
    for other in [a for a in algos if a != 'igwo']:
        parts = [f'paper budget {counts(_wins(results, fns, "paper", other))}']
        if p.equal_evaluations:
            parts.append(f'equal evaluations {counts(_wins(results, fns, "equal", other))}')
        if p.shifted:
            sh = shifted_functions(p.dim)
            parts.append(f'shifted {counts(_wins(results, sh, "paper", other))}')
            if p.equal_evaluations:
                parts.append(f'shifted at equal evaluations '
                             f'{counts(_wins(results, sh, "equal", other))}')
        lines.append(f'- IGWO vs {ALGORITHM_NAMES[other]}, win/tie/loss over the functions '
                     f'(Mann-Whitney U, p < {LEVEL}): ' + '; '.join(parts) + '.')
    return lines


def shift_survival(results: Results) -> list[str]:
    """How IGWO's advantage over GWO changes when the optimum moves away from the origin."""
    p = results.protocol
    lines = ['| F | IGWO mean | GWO mean | IGWO/GWO | IGWO rank | shifted: IGWO mean | '
             'GWO mean | IGWO/GWO | IGWO rank |', '|---|---|---|---|---|---|---|---|---|']
    algos = list(p.algorithms)
    for fn in functions.suite(p.dim):
        cells = [fn]
        for name in (fn, fn + 's'):
            recs = {a: results.get(name, a) for a in algos}
            if not all(recs.values()):
                cells += ['', '', '', '']
                continue
            means = {a: float(np.mean(r.final)) for a, r in recs.items()}
            ratio = _ratio(means['igwo'], means['gwo'], functions.get(name, p.dim).optimum)
            cells += [fmt(means['igwo']), fmt(means['gwo']), ratio,
                      str(ranks(means)['igwo'])]
        lines.append('| ' + ' | '.join(cells) + ' |')
    return lines


def _ratio(a: float, b: float, optimum: float) -> str:
    ea, eb = a - optimum, b - optimum  # errors to the known optimum
    if eb == 0:
        return '1' if ea == 0 else 'inf'
    return f'{ea / eb:.1E}'
