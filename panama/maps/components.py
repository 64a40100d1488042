"""Connected components of the free space (4-connected)."""

from __future__ import annotations

import numba
import numpy as np

from panama.maps.grid import GridMap, as_blocked


@numba.njit(cache=True)
def _label(free: np.ndarray) -> np.ndarray:  # (H, W) bool -> (H, W) int32, -1 on blocked
    h, w = free.shape
    labels = np.full((h, w), -1, dtype=np.int32)
    queue = np.empty(h * w, dtype=np.int64)
    nxt = 0
    for start in range(h * w):
        sr, sc = start // w, start % w
        if not free[sr, sc] or labels[sr, sc] >= 0:
            continue
        labels[sr, sc] = nxt
        head, tail = 0, 1
        queue[0] = start
        while head < tail:
            cell = queue[head]
            head += 1
            r, c = cell // w, cell % w
            for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
                nr, nc = r + dr, c + dc
                if 0 <= nr < h and 0 <= nc < w and free[nr, nc] and labels[nr, nc] < 0:
                    labels[nr, nc] = nxt
                    queue[tail] = nr * w + nc
                    tail += 1
        nxt += 1
    return labels


def component_labels(blocked: np.ndarray) -> np.ndarray:
    """(H, W) bool obstacles -> (H, W) int32 component id per free cell, -1 on obstacles."""
    return _label(~np.ascontiguousarray(as_blocked(blocked), dtype=bool))


def largest_component(grid: GridMap | np.ndarray) -> np.ndarray:
    """(H, W) bool mask of the largest 4-connected free component (ties: lowest label)."""
    labels = component_labels(as_blocked(grid))
    if (labels >= 0).sum() == 0:
        return np.zeros(labels.shape, dtype=bool)
    counts = np.bincount(labels[labels >= 0])
    return labels == int(np.argmax(counts))
