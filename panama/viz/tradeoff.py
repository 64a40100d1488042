"""The network trade-off figure of one panel: a column per N, blackout agent-steps (top) and mean
SINR (bottom) against makespan: every setting of a learned policy is a labelled point and its
curve joins the settings on its frontier (none of its other settings has both a shorter makespan
and a better value); one marker per planner; the blackout lower bound as a dashed line.

Points are anything with the attributes of :class:`Point` (the evaluation's
``tradeoff_sweep.Point``: means over the instances every drawn entry solved, so the curves
compare the same instances); this module reads them and imports nothing of the evaluation.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol

from panama.viz.heatmap import new_figure
from panama.viz.plots import save_panels


class Point(Protocol):
    """One entry's means on a panel's common instances (NaN makespan: not drawn)."""

    entry: str
    blackout: float
    sinr_db: float
    makespan: float


def _frontier(xs: Sequence[float], ys: Sequence[float], better: int) -> list[tuple[float, float]]:
    """The points no other point beats on both makespan (lower) and ``y`` (higher when
    ``better`` is 1, lower when -1), by makespan: what the settings reach, not their order."""
    pts = sorted(zip(xs, ys, strict=True))
    out: list[tuple[float, float]] = []
    for x, y in pts:
        if not out or better * y > better * out[-1][1]:
            out.append((x, y))
    return out


def _curves(pts: Sequence[Point]) -> dict[str, list[Point]]:
    out: dict[str, list[Point]] = {}
    for p in pts:
        if not math.isnan(p.makespan):
            out.setdefault(p.entry.split("@")[0], []).append(p)
    return {name: sorted(curve, key=lambda p: p.makespan) for name, curve in out.items()}


def plot_tradeoff(
    panel: Mapping[int, tuple[Sequence[Point], int, float]], title: str, file: Path
) -> Path:
    """``panel``: N -> (points, common instances, mean lower bound on them or NaN)."""
    from matplotlib import colormaps

    ns = sorted(panel)
    fig = new_figure(4.0 * len(ns) + 0.6, 6.6)
    axes = fig.subplots(2, len(ns), squeeze=False)
    names = sorted({p.entry.split("@")[0] for pts, _, _ in panel.values() for p in pts})
    color = {name: colormaps["tab10"](k % 10) for k, name in enumerate(names)}
    for col, n in enumerate(ns):
        pts, common, bound = panel[n]
        for name, curve in _curves(pts).items():
            learned = name.startswith("panama")
            for row, value, better in ((0, "blackout", -1), (1, "sinr_db", 1)):
                ax: Any = axes[row, col]
                xs = [p.makespan for p in curve]
                ys = [getattr(p, value) for p in curve]
                ax.plot(xs, ys, "o" if learned else "s", color=color[name], label=name,
                        markersize=5 if learned else 6)
                front = _frontier(xs, ys, better)
                if len(front) > 1:  # the policy's trade-off over its settings
                    ax.plot(*zip(*front, strict=True), "-", color=color[name], lw=1.2)
                tags: dict[tuple[float, float], list[str]] = {}  # coincident points: one label
                for p, x, y in zip(curve, xs, ys, strict=True):
                    tags.setdefault((x, y), []).append(p.entry.split("@")[1] if "@" in p.entry
                                                       else "default")
                for (x, y), names in tags.items():
                    if learned:
                        ax.annotate(",".join(names), (x, y), textcoords="offset points",
                                    xytext=(3, 3), fontsize=7, color=color[name])
        if not math.isnan(bound):
            axes[0, col].axhline(bound, color="grey", ls="--", lw=1, label="lower bound")
        axes[0, col].set_title(f"N = {n} ({common} instances all drawn entries solved)",
                               fontsize=9)
        axes[0, col].set_ylabel("mean blackout agent-steps")
        axes[1, col].set_ylabel("mean SINR along paths [dB]")
        for row in (0, 1):
            axes[row, col].set_xlabel("mean makespan")
            axes[row, col].grid(alpha=0.3)
    fig.suptitle(title, fontsize=10)
    return save_panels(fig, axes, file)


__all__ = ["plot_tradeoff"]
