"""SINR heat maps: the network under the map, and an episode's trajectories on top of it.

matplotlib is imported inside the functions (Agg canvas, no pyplot state), so importing
``panama.viz`` stays cheap and works headless. Cells and agents take the one palette and SINR
range (``panama.wireless.palette``), as in the env's frames and the twin plot.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


def new_figure(width_in: float, height_in: float, dpi: int = 100) -> Any:
    """A matplotlib Figure attached to an Agg canvas (no global backend switch)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def map_base_inches(shape: tuple[int, int]) -> float:
    """Longest side of the map drawing: 6 in for small maps, up to 11 in for large ones."""
    return float(np.clip(max(shape) / 12.0, 6.0, 11.0))


def cell_points(shape: tuple[int, int]) -> float:
    """Edge of one map cell in points at ``map_base_inches``."""
    return map_base_inches(shape) * 72.0 / max(shape)


def map_figure_size(shape: tuple[int, int], *, extra_w_in: float = 1.2) -> tuple[float, float]:
    """Figure size for an (H, W) map so cells stay square (plus room for a colorbar)."""
    h, w = shape
    scale = map_base_inches(shape) / max(h, w)
    return max(w * scale, 3.0) + extra_w_in, max(h * scale, 2.0) + 0.8


def draw_sinr(
    ax: Any,
    blocked: np.ndarray,
    sinr_db: np.ndarray | None,
    *,
    colorbar: bool = True,
    alpha: float = 1.0,
) -> Any:
    """Draw the SINR heat map (dB, D-Net's palette) with obstacles dark; ``sinr_db=None``:
    obstacles only. Returns the image.

    ``alpha`` < 1 washes the heat map out so coloured markers drawn on top stand out.
    """
    from panama.wireless.palette import sinr_colorbar, sinr_rgb  # D-Net (and torch) on use only

    h, w = blocked.shape
    extent = (-0.5, w - 0.5, h - 0.5, -0.5)
    rgb = sinr_rgb(blocked, sinr_db=sinr_db, alpha=alpha)
    image = ax.imshow(rgb, extent=extent, interpolation="nearest")
    if sinr_db is not None and colorbar:
        sinr_colorbar(ax.figure, ax, fraction=0.046, pad=0.02)
    ax.set_xlim(-0.5, w - 0.5)
    ax.set_ylim(h - 0.5, -0.5)
    ax.set_xticks([])
    ax.set_yticks([])
    return image


def outline(width: float) -> Any:
    """A black under-stroke that keeps a coloured line readable on any background."""
    from matplotlib import patheffects

    return patheffects.withStroke(linewidth=width, foreground="black", alpha=0.7)


def plot_episode(
    file: str | Path,
    blocked: np.ndarray,
    paths: np.ndarray,
    goals: np.ndarray,
    *,
    sinr_db: np.ndarray | None = None,
    title: str = "",
) -> Path:
    """Static PNG: the SINR heat map with every agent's trajectory, start (o) and goal (x).

    Args:
        paths: (T+1, N, 2) int (row, col).
        goals: (N, 2) int (row, col).
    """
    from panama.wireless.palette import agent_colors

    fig = new_figure(*map_figure_size(blocked.shape))
    ax = fig.add_subplot(1, 1, 1)
    draw_sinr(ax, blocked, sinr_db, alpha=0.6)
    colors = agent_colors(paths.shape[1]) / 255.0
    ms = max(2.0, 0.7 * cell_points(blocked.shape))
    for i in range(paths.shape[1]):
        ax.plot(
            paths[:, i, 1],
            paths[:, i, 0],
            "-",
            color=colors[i],
            lw=1.6,
            alpha=0.95,
            path_effects=[outline(2.8)],
        )
        ax.plot(paths[0, i, 1], paths[0, i, 0], "o", color=colors[i], ms=ms, mec="k", mew=0.8)
        ax.plot(goals[i, 1], goals[i, 0], "X", color=colors[i], ms=ms, mec="k", mew=0.6)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    file = Path(file)
    file.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(file)
    return file


__all__ = [
    "cell_points",
    "draw_sinr",
    "map_figure_size",
    "new_figure",
    "outline",
    "plot_episode",
]
