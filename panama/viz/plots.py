"""Result plots (PNG), one column of panels per map:

- ``success_vs_n.png``: success rate vs number of agents N, one line per (policy, network).
- ``cost_vs_n.png``: mean makespan (top) and sum of costs (bottom) over solved runs vs N.
- ``sinr_vs_makespan.png``: mean SINR (top) and blackout agent-steps (bottom) vs makespan,
  one point per solved run, filled = network on, hollow = network off.

Rows are anything with the ``results.csv`` attributes (``ResultRow``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from panama.viz.heatmap import new_figure


def _series(rows: Sequence[Any]) -> dict[tuple[str, bool], list[Any]]:
    out: dict[tuple[str, bool], list[Any]] = {}
    for r in rows:
        out.setdefault((r.policy, bool(r.network)), []).append(r)
    return out


def _label(policy: str, network: bool, both: bool) -> str:
    return f"{policy} (net {'on' if network else 'off'})" if both else policy


def _by_n(
    rows: Sequence[Any], value: str, only_solved: bool, bounds: frozenset[str]
) -> tuple[list[int], list[float]]:
    """Mean of ``value`` per N (over solved rows, or reached rows of a lower bound)."""
    ns = sorted({r.agents for r in rows})
    ys = []
    for n in ns:
        vals = [
            float(getattr(r, value))
            for r in rows
            if r.agents == n and (not only_solved or r.solved or r.policy in bounds)
        ]
        vals = [v for v in vals if not math.isnan(v)]
        ys.append(float(np.mean(vals)) if vals else math.nan)
    return ns, ys


def _panels(maps: list[str], nrows: int) -> tuple[Any, np.ndarray]:
    fig = new_figure(4.2 * len(maps) + 1.8, 3.2 * nrows)
    axes = np.array(fig.subplots(nrows, len(maps), squeeze=False))
    return fig, axes


def _style(network: bool, both: bool, bound: bool) -> dict[str, Any]:
    """Dashed = network off (when both settings ran); dotted = a lower bound."""
    if bound:
        return {"linestyle": ":"}
    return {"linestyle": "--" if both and not network else "-"}


def _policy_colors(rows: Sequence[Any]) -> dict[str, Any]:
    """One colour per policy, the same in every plot of a run."""
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    return {p: cmap(k % 10) for k, p in enumerate(sorted({r.policy for r in rows}))}


def n_axis(ax: Any, ns: Sequence[int]) -> None:
    from matplotlib.ticker import FixedLocator, NullLocator, ScalarFormatter

    ax.set_xscale("log", base=2)
    ax.xaxis.set_major_locator(FixedLocator(sorted(ns)))
    ax.xaxis.set_major_formatter(ScalarFormatter())
    ax.xaxis.set_minor_locator(NullLocator())
    ax.set_xlabel("agents N")


def save_panels(fig: Any, axes: np.ndarray, file: Path) -> Path:
    handles, labels = axes[0, 0].get_legend_handles_labels()
    for ax in axes.flat[1:]:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    bottom = 0.0
    if handles:
        ncol = max(1, min(len(handles), int(fig.get_figwidth() // 2.2)))
        nrows = -(-len(handles) // ncol)
        bottom = min(0.4, (0.12 + 0.22 * nrows) / fig.get_figheight())
        fig.legend(handles, labels, loc="lower center", ncol=ncol, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, bottom, 1, 1))
    fig.savefig(file, dpi=110)
    return file


def plot_vs_n(
    rows: Sequence[Any],
    file: Path,
    panels: Sequence[tuple[str, str, bool]],
    bounds: frozenset[str] = frozenset(),
) -> Path:
    """Lines of ``value`` vs N; ``panels`` = [(attribute, y label, over solved only)]."""
    maps = sorted({r.map for r in rows})
    both = len({bool(r.network) for r in rows}) > 1
    color = _policy_colors(rows)
    fig, axes = _panels(maps, len(panels))
    for col, map_name in enumerate(maps):
        series = _series([r for r in rows if r.map == map_name])
        for row_i, (value, ylabel, solved_only) in enumerate(panels):
            ax = axes[row_i, col]
            for (policy, net), group in sorted(series.items()):
                ns, ys = _by_n(group, value, solved_only, bounds)
                bound = policy in bounds and value != "solved"
                label = _label(policy, net, both) + (" (lower bound)" if bound else "")
                ax.plot(
                    ns,
                    ys,
                    marker="o" if net or not both else "s",
                    ms=4,
                    label=label,
                    color=color[policy],
                    **_style(net, both, bound),
                )
            n_axis(ax, sorted({int(r.agents) for r in rows}))
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
            if row_i == 0:
                ax.set_title(map_name, fontsize=10)
            if value == "solved":
                ax.set_ylim(-0.05, 1.05)
    return save_panels(fig, axes, file)


def plot_sinr_tradeoff(rows: Sequence[Any], file: Path) -> Path:
    """Per solved run: mean SINR and blackout agent-steps against makespan."""
    maps = sorted({r.map for r in rows})
    fig, axes = _panels(maps, 2)
    policies = sorted({r.policy for r in rows})
    colors = _policy_colors(rows)
    for col, map_name in enumerate(maps):
        group = [r for r in rows if r.map == map_name and r.solved]
        for row_i, (value, ylabel) in enumerate(
            (
                ("mean_sinr_db", "mean SINR along paths [dB]"),
                ("blackout_steps", "blackout agent-steps"),
            )
        ):
            ax = axes[row_i, col]
            for policy in policies:
                for net in (False, True):
                    pts = [
                        (r.makespan, getattr(r, value))
                        for r in group
                        if r.policy == policy and bool(r.network) == net
                    ]
                    if not pts:
                        continue
                    x, y = np.array(pts, dtype=float).T
                    color = colors[policy]
                    ax.scatter(
                        x,
                        y,
                        s=22,
                        label=f"{policy} (net {'on' if net else 'off'})",
                        facecolors=color if net else "none",
                        edgecolors=color,
                    )
            ax.set_xlabel("makespan")
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
            if row_i == 0:
                ax.set_title(map_name, fontsize=10)
    return save_panels(fig, axes, file)


def plot_results(
    rows: Sequence[Any], out_dir: str | Path, bound_policies: frozenset[str] = frozenset()
) -> dict[str, Path]:
    """All result plots into ``out_dir``; returns {name: file}.

    ``bound_policies`` (e.g. ``independent``) are plotted with their bound costs (reached rows).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if not rows:
        return {}
    return {
        "plot_success": plot_vs_n(
            rows, out_dir / "success_vs_n.png", [("solved", "success rate", False)]
        ),
        "plot_cost": plot_vs_n(
            rows,
            out_dir / "cost_vs_n.png",
            [
                ("makespan", "makespan (solved)", True),
                ("sum_of_costs", "sum of costs (solved)", True),
            ],
            bound_policies,
        ),
        "plot_sinr": plot_sinr_tradeoff(rows, out_dir / "sinr_vs_makespan.png"),
    }


__all__ = ["plot_results", "plot_sinr_tradeoff", "plot_vs_n"]
