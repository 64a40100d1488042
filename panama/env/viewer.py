"""RGB frames of one env drawn with numpy (no matplotlib): map, SINR, goals, intentions, agents.

Cells and agents are coloured by the one palette (``panama.wireless.palette``), imported with
this module, which the env loads only when it renders.
"""

from __future__ import annotations

import numpy as np

from panama.wireless.palette import agent_colors, sinr_rgb


def render_frame(blocked: np.ndarray, cells: np.ndarray, goals: np.ndarray,
                 intentions: np.ndarray | None = None, sinr: np.ndarray | None = None,
                 scale: int = 8) -> np.ndarray:
    """Draw one env.

    Args:
        blocked: (H, W) bool obstacles.
        cells, goals: (N,) int flat agent and goal cells (row * W + col).
        intentions: (N, m) int flat communicated cells, or None.
        sinr: (H, W) normalized SINR in [0, 1] shown under free cells, or None.
        scale: pixels per cell (>= 3).

    Returns:
        (H·scale, W·scale, 3) uint8.
    """
    _h, w = blocked.shape
    s = max(3, int(scale))
    img = np.repeat(np.repeat(sinr_rgb(blocked, sinr), s, 0), s, 1)
    colors = agent_colors(len(cells))
    q = max(1, s // 4)
    if intentions is not None:
        for i, path in enumerate(np.asarray(intentions)):
            for c in path:
                r, col = divmod(int(c), w)
                img[r * s + s // 2 - q // 2 : r * s + s // 2 + q - q // 2,
                    col * s + s // 2 - q // 2 : col * s + s // 2 + q - q // 2] = colors[i]
    for i, c in enumerate(np.asarray(goals)):  # hollow square
        r, col = divmod(int(c), w)
        y0, x0 = r * s, col * s
        img[y0 : y0 + s, x0 : x0 + q] = colors[i]
        img[y0 : y0 + s, x0 + s - q : x0 + s] = colors[i]
        img[y0 : y0 + q, x0 : x0 + s] = colors[i]
        img[y0 + s - q : y0 + s, x0 : x0 + s] = colors[i]
    for i, c in enumerate(np.asarray(cells)):  # filled square with a dark rim
        r, col = divmod(int(c), w)
        y0, x0 = r * s, col * s
        img[y0 + 1 : y0 + s - 1, x0 + 1 : x0 + s - 1] = (colors[i] * 0.6).astype(np.uint8)
        img[y0 + 2 : y0 + s - 2, x0 + 2 : x0 + s - 2] = colors[i]
    return img


__all__ = ["render_frame"]
