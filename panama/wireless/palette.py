"""The one palette behind every picture: SINR colours, range and renderer, and agent colours.

The env's frames (``panama.env.viewer``), the evaluation's heat maps and animations
(``panama.viz``) and the twin plot (``panama.wireless.plot``) all colour a cell by its SINR
through :func:`sinr_colors` over :data:`SINR_RANGE_DB`, so a colour means the same SINR in every
figure, and agent i by ``agent_colors(n)[i]``, so an agent keeps its colour from the env's frames
to the evaluation's GIFs. numpy only: the env draws without matplotlib; :func:`sinr_colormap`
builds the matching matplotlib colormap (imported lazily) for colour bars.
"""

from __future__ import annotations

import colorsys
from typing import Any

import numpy as np

from panama.wireless.link import SINR_RANGE_DB, normalize_sinr

# Red (poor) -> yellow -> green (good), at normalised SINR 0, 0.5 and 1 (linear in between).
SINR_STOPS = np.array([[150, 30, 30], [240, 220, 90], [80, 190, 110]], dtype=np.float32)
OBSTACLE_RGB = np.array([40, 40, 48], dtype=np.uint8)
FREE_RGB = np.array([245, 245, 245], dtype=np.uint8)  # a free cell when no SINR is shown


def sinr_colors(sinr_norm: np.ndarray) -> np.ndarray:
    """(...) normalised SINR in [0, 1] (clipped; NaN as 0) -> (..., 3) uint8 palette colours."""
    x = np.clip(np.nan_to_num(np.asarray(sinr_norm), nan=0.0), 0.0, 1.0)[..., None]
    lo, mid, hi = SINR_STOPS
    rgb = np.where(x < 0.5, lo + (mid - lo) * (x / 0.5), mid + (hi - mid) * ((x - 0.5) / 0.5))
    return rgb.astype(np.uint8)


def sinr_rgb(
    blocked: np.ndarray,
    sinr_norm: np.ndarray | None = None,
    *,
    sinr_db: np.ndarray | None = None,
    alpha: float = 1.0,
) -> np.ndarray:
    """Render a map's SINR: (H, W) -> (H, W, 3) uint8, obstacles in ``OBSTACLE_RGB``.

    Args:
        blocked: (H, W) bool obstacles.
        sinr_norm: (H, W) normalised SINR in [0, 1] (what the env observes), or None.
        sinr_db: (H, W) SINR [dB] instead, normalised over ``SINR_RANGE_DB``.
        alpha: < 1 blends free cells towards white, so markers drawn on top stand out.

    Free cells are ``FREE_RGB`` when neither SINR is given.
    """
    if sinr_norm is None and sinr_db is not None:
        sinr_norm = normalize_sinr(sinr_db, *SINR_RANGE_DB)
    free = FREE_RGB if sinr_norm is None else sinr_colors(sinr_norm)
    if alpha < 1.0 and sinr_norm is not None:
        free = (alpha * free.astype(np.float32) + (1.0 - alpha) * 255.0).astype(np.uint8)
    return np.where(np.asarray(blocked, dtype=bool)[..., None], OBSTACLE_RGB, free).astype(np.uint8)


def agent_colors(n: int) -> np.ndarray:
    """(N, 3) uint8 agent colours: hues spaced by the golden ratio, so neighbours in index order
    differ for any N (a qualitative map would repeat after its 10 or 20 entries). matplotlib takes
    ``agent_colors(n) / 255``."""
    hues = (np.arange(n) * 0.618033988749895) % 1.0
    rgb = [colorsys.hsv_to_rgb(h, 0.75, 0.9) for h in hues]
    return (np.asarray(rgb).reshape(n, 3) * 255).astype(np.uint8)


def sinr_colormap(n: int = 256) -> Any:
    """The palette as a matplotlib ``ListedColormap`` of ``n`` colours (for colour bars)."""
    from matplotlib.colors import ListedColormap

    return ListedColormap(sinr_colors(np.linspace(0.0, 1.0, n)) / 255.0, name="panama_sinr")


def sinr_colorbar(fig: Any, ax: Any, **kwargs: Any) -> Any:
    """A colour bar of the palette over ``SINR_RANGE_DB`` next to ``ax`` (labelled SINR [dB])."""
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    mappable = ScalarMappable(norm=Normalize(*SINR_RANGE_DB), cmap=sinr_colormap())
    return fig.colorbar(mappable, ax=ax, label="SINR [dB]", **kwargs)


__all__ = [
    "FREE_RGB",
    "OBSTACLE_RGB",
    "SINR_RANGE_DB",
    "SINR_STOPS",
    "agent_colors",
    "sinr_colorbar",
    "sinr_colormap",
    "sinr_colors",
    "sinr_rgb",
]
