"""Episode animations (GIF): SINR heat map under the agents, their goals and intentions.

Each frame shows the agents (filled circles; a red ring when the agent's cell is in blackout),
their goals (crosses of the same colour) and their intentions: the cells ahead of each agent
that the caller gives, drawn as a thin polyline with dots. Which cells those are depends on the
policy, so the caller decides (``panama.evaluation.animate``); this module only draws and
encodes. Artists are created once and updated per frame; frames go from the Agg canvas to
Pillow, which writes the GIF.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from panama.viz.heatmap import (
    cell_points,
    draw_sinr,
    map_figure_size,
    new_figure,
    outline,
)


def frame_indices(num_steps: int, max_frames: int) -> np.ndarray:
    """Timesteps to draw: all when they fit, else evenly spaced (first and last kept)."""
    if num_steps <= max_frames:
        return np.arange(num_steps)
    return np.unique(np.linspace(0, num_steps - 1, max_frames).round().astype(int))


def render_gif(
    file: str | Path,
    blocked: np.ndarray,
    paths: np.ndarray,
    goals: np.ndarray,
    *,
    sinr_db: np.ndarray | None = None,
    intentions: np.ndarray | None = None,
    kappa_db: float | None = None,
    title: str = "",
    max_frames: int = 200,
    frame_ms: int = 200,
    dpi: int = 90,
) -> Path:
    """Write an episode animation.

    Args:
        file: output ``.gif``.
        blocked: (H, W) bool obstacles.
        paths: (T+1, N, 2) int (row, col).
        goals: (N, 2) int (row, col).
        sinr_db: (H, W) SINR in dB for the heat map (None: plain map).
        intentions: (T+1, N, m, 2) cells drawn ahead of each agent at each step (None: none).
        kappa_db: blackout threshold; agents on cells below it get a red ring.
        title: prefix of every frame's title (the step counter is appended).
        max_frames: subsample longer episodes to this many frames.
    """
    from PIL import Image

    from panama.wireless.palette import agent_colors  # with draw_sinr's palette, on use only

    paths = np.asarray(paths)
    n = paths.shape[1]
    if intentions is None:
        intentions = np.empty((paths.shape[0], n, 0, 2), dtype=paths.dtype)
    fig = new_figure(*map_figure_size(blocked.shape), dpi=dpi)
    ax = fig.add_subplot(1, 1, 1)
    draw_sinr(ax, blocked, sinr_db, alpha=0.55)
    colors = agent_colors(n) / 255.0
    cell = cell_points(blocked.shape)
    size = max(30.0, (0.9 * cell) ** 2)  # marker area (pt^2): most of a cell, visible on big maps
    ax.scatter(
        goals[:, 1],
        goals[:, 0],
        marker="X",
        c=colors,
        s=size * 0.7,
        edgecolors="k",
        linewidths=0.5,
        zorder=2,
    )
    # On small cells a black under-stroke would swamp the colour; use it only on larger cells.
    effects = [outline(0.3 * cell)] if cell >= 8 else []
    lines = [
        ax.plot(
            [],
            [],
            "-",
            color=colors[i],
            lw=max(1.0, 0.18 * cell),
            alpha=0.95,
            path_effects=effects,
            zorder=2.5,
            animated=True,
        )[0]
        for i in range(n)
    ]
    dots = ax.scatter([], [], s=max(1.0, size * 0.08), c="k", zorder=2.6, animated=True)
    agents = ax.scatter(
        paths[0, :, 1],
        paths[0, :, 0],
        s=size,
        c=colors,
        edgecolors="k",
        linewidths=0.8,
        zorder=3,
        animated=True,
    )
    rings = ax.scatter(
        [],
        [],
        s=size * 2.4,
        facecolors="none",
        edgecolors="magenta",
        linewidths=max(1.2, 0.15 * cell),
        zorder=4,
        animated=True,
    )
    heading = ax.set_title(f"{title}\nt=0" if title else "t=0", fontsize=8)
    heading.set_animated(True)
    fig.tight_layout()
    # Blitting: the map, heat map and colorbar are drawn once; each frame restores that
    # background and draws only the moving artists (about 10x faster than a full redraw).
    canvas = fig.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    frames = []
    horizon = paths.shape[0] - 1
    for t in frame_indices(paths.shape[0], max_frames):
        pos = paths[t]  # (N, 2)
        agents.set_offsets(pos[:, ::-1])
        plan = intentions[t]  # (N, m, 2)
        for i, line in enumerate(lines):
            cells = np.concatenate([pos[i : i + 1], plan[i]], axis=0)
            line.set_data(cells[:, 1], cells[:, 0])
        dots.set_offsets(plan.reshape(-1, 2)[:, ::-1])
        dark = 0
        if sinr_db is not None and kappa_db is not None:
            bad = sinr_db[pos[:, 0], pos[:, 1]] < kappa_db
            dark = int(bad.sum())
            rings.set_offsets(pos[bad][:, ::-1] if dark else np.empty((0, 2)))
        status = f"t={t}/{horizon}" + (f"  blackout: {dark}" if kappa_db is not None else "")
        heading.set_text(f"{title}\n{status}" if title else status)
        canvas.restore_region(background)
        for artist in (*lines, dots, agents, rings, heading):
            ax.draw_artist(artist)
        rgba = np.asarray(canvas.buffer_rgba())
        frames.append(Image.fromarray(rgba[..., :3].copy()))
    file = Path(file)
    file.parent.mkdir(parents=True, exist_ok=True)
    # Palette-quantize once from the first frame so colours do not flicker between frames.
    palette = frames[0].quantize(colors=255, method=Image.Quantize.MEDIANCUT)
    images = [f.quantize(palette=palette, dither=Image.Dither.NONE) for f in frames]
    durations = [frame_ms] * (len(images) - 1) + [max(frame_ms, 1500)]  # linger on the end
    images[0].save(
        file, save_all=True, append_images=images[1:], duration=durations, loop=0, optimize=False
    )
    return file


__all__ = ["frame_indices", "render_gif"]
