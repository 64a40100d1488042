"""Benchmark plots as the field draws them: CSR against N and SoC ratio (to the published
LaCAM) against N, one panel per suite, one line per solver. This project's solvers are solid
lines with circles, the published ones dashed with squares, so the two are told apart at a glance.

Rows are anything with the ``comparison.csv`` attributes (suite, agents, solver, source, CSR,
soc_ratio).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from panama.viz.heatmap import new_figure
from panama.viz.plots import n_axis, save_panels

PANELS = (("CSR", "CSR", (-0.05, 1.05)), ("soc_ratio", "SoC / published LaCAM's", None))


def _colors(ours: Sequence[str], theirs: Sequence[str]) -> dict[str, Any]:
    """Strong colours for this project's solvers, a second palette for the published ones."""
    from matplotlib import colormaps

    mine, other = colormaps["tab10"], colormaps["Dark2"]
    return {
        **{s: mine(k % 10) for k, s in enumerate(ours)},
        **{s: other(k % 8) for k, s in enumerate(theirs)},
    }


def plot_metric_vs_n(
    rows: Sequence[Any], file: Path, value: str, ylabel: str, ylim: tuple[float, float] | None
) -> Path:
    """``value`` against N, one panel per suite (in the rows' order)."""
    suites = list(dict.fromkeys(r.suite for r in rows))
    ours = list(dict.fromkeys(r.solver for r in rows if r.source == "panama"))
    theirs = list(dict.fromkeys(r.solver for r in rows if r.source != "panama"))
    solvers = ours + [s for s in theirs if s not in ours]
    color = _colors(ours, theirs)
    fig = new_figure(3.6 * len(suites) + 1.0, 3.6)
    axes = np.array(fig.subplots(1, len(suites), squeeze=False))
    for col, suite in enumerate(suites):
        ax = axes[0, col]
        mine = [r for r in rows if r.suite == suite]
        for solver in solvers:
            pts = sorted((r.agents, getattr(r, value)) for r in mine if r.solver == solver)
            pts = [(n, y) for n, y in pts if not math.isnan(y)]
            if not pts:
                continue
            own = solver in ours
            ns, ys = zip(*pts, strict=True)
            ax.plot(
                ns,
                ys,
                label=solver,
                color=color[solver],
                marker="o" if own else "s",
                ms=4 if own else 3,
                lw=2.0 if own else 1.0,
                linestyle="-" if own else "--",
            )
        n_axis(ax, sorted({int(r.agents) for r in mine}))
        ax.set_title(suite, fontsize=10)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        if ylim is not None:
            ax.set_ylim(*ylim)
    return save_panels(fig, axes, file)


def plot_benchmark(rows: Sequence[Any], out_dir: str | Path, prefix: str = "") -> dict[str, Path]:
    """``<prefix>csr_vs_n.png`` and ``<prefix>soc_ratio_vs_n.png`` into ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if not rows:
        return {}
    return {
        f"plot_{value}": plot_metric_vs_n(
            rows, out_dir / f"{prefix}{value.lower()}_vs_n.png", value, label, ylim
        )
        for value, label, ylim in PANELS
    }


__all__ = ["plot_benchmark", "plot_metric_vs_n"]
