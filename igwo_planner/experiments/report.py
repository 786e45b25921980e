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
What the two paper-experiment reports share: algorithm names and colours, the file layout.

Each experiment writes ``<stem>.json`` (every run, so the report can be rebuilt),
``<stem>.md`` and, unless figures are off, PNGs under ``<stem>_figures/`` linked from it.
"""

from __future__ import annotations

from collections.abc import Callable
import math
from pathlib import Path
from typing import Any

#: Display name of each algorithm, in the order the experiments run them by default.
ALGORITHM_NAMES = {'igwo': 'IGWO', 'gwo': 'GWO', 'pso': 'PSO', 'woa': 'WOA'}
#: One colour per algorithm in every figure (matplotlib's tab: palette).
COLOURS = {'igwo': '#d62728', 'gwo': '#1f77b4', 'pso': '#2ca02c', 'woa': '#9467bd'}


def fmt(value: float) -> str:
    """Format like the paper's tables (``1.94E-76``); exact zero as ``0``."""
    if value == 0:
        return '0'
    if not math.isfinite(value):
        return str(value)
    return f'{value:.2E}'


def write_report(results: Any, out_dir: Path, stem: str, command: str, *,
                 write_json: Callable[[Any, Path], None],
                 write_markdown: Callable[[Any, Path, dict[str, str], str], None],
                 draw: Callable[[Any, Path], dict[str, str]] | None) -> dict[str, Path]:
    """
    Write ``<stem>.json``, the figures (``draw``; None: none) and ``<stem>.md`` in ``out_dir``.

    ``draw(results, directory)`` writes the PNGs and returns {label: file name}; the report
    links them relative to ``out_dir``.  Returns the paths written, by kind.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = {'json': out_dir / f'{stem}.json', 'md': out_dir / f'{stem}.md'}
    write_json(results, written['json'])
    links: dict[str, str] = {}
    if draw is not None:
        fig_dir = out_dir / f'{stem}_figures'
        fig_dir.mkdir(exist_ok=True)
        links = {label: f'{fig_dir.name}/{name}' for label, name in
                 draw(results, fig_dir).items()}
        written['figures'] = fig_dir
    write_markdown(results, written['md'], links, command)
    return written
