"""Cached batched distance fields: the exact A* heuristic and the basis of planned paths."""

from __future__ import annotations

import numpy as np

from panama.maps.grid import GridMap, as_blocked
from panama.planning.bfs import UNREACHABLE, bfs_fields, greedy_descent
from panama.utils.cache import LRUCache, content_hash


class FieldCache(LRUCache[tuple[str, int, int], np.ndarray]):
    """LRU cache of read-only (H, W) int32 fields keyed by (map content hash, goal row, col).

    Bounded by bytes rather than entries, since a warehouse field is 10x a 32x32 one.
    """

    def __init__(self, max_bytes: int = 256 * 2**20) -> None:
        super().__init__(max_bytes)


FIELD_CACHE = FieldCache()


def _map_key(grid: GridMap | np.ndarray) -> str:
    return grid.content_hash if isinstance(grid, GridMap) else content_hash(as_blocked(grid))


def distance_fields(
    grid: GridMap | np.ndarray, goals: np.ndarray, cache: FieldCache | None = FIELD_CACHE
) -> np.ndarray:
    """BFS distance from every cell to each goal on the 4-connected grid.

    Args:
        grid: a GridMap or an (H, W) bool obstacle array.
        goals: (A, 2) int (row, col) goal cells.
        cache: where fields are kept between calls (``None`` disables caching).

    Returns:
        (A, H, W) int32 distances; ``UNREACHABLE`` (-1) on obstacles and cut-off cells, and
        everywhere when the goal itself is blocked or off the map.
    """
    blocked = as_blocked(grid)
    goals = np.asarray(goals, dtype=np.int64).reshape(-1, 2)
    free = np.ascontiguousarray(~blocked)
    if cache is None:
        return bfs_fields(free, goals)
    key = _map_key(grid)
    h, w = blocked.shape
    out = np.empty((len(goals), h, w), dtype=np.int32)
    missing: list[int] = []
    for i, (r, c) in enumerate(goals.tolist()):
        hit = cache.get((key, r, c))
        if hit is None:
            missing.append(i)
        else:
            out[i] = hit
    if missing:
        todo = goals[missing]
        uniq, inverse = np.unique(todo, axis=0, return_inverse=True)
        fresh = bfs_fields(free, np.ascontiguousarray(uniq))
        for j, (r, c) in enumerate(uniq.tolist()):
            field = fresh[j]
            field.setflags(write=False)
            cache.put((key, r, c), field)
        out[missing] = fresh[inverse.reshape(-1)]
    return out


def next_cells(fields: np.ndarray, pos: np.ndarray, k: int) -> np.ndarray:
    """Next ``k`` cells of each agent's planned path (greedy descent of its field).

    Args:
        fields: (A, H, W) int32 from :func:`distance_fields`.
        pos: (A, 2) int (row, col) current cells.
        k: number of planned steps.

    Returns:
        (A, k, 2) int64; padded with the goal once it is reached.
    """
    if k < 0:
        raise ValueError(f"k must be >= 0, got {k}")
    pos = np.ascontiguousarray(np.asarray(pos, dtype=np.int64).reshape(-1, 2))
    if len(pos) != len(fields):
        raise ValueError(f"{len(pos)} positions for {len(fields)} fields")
    h, w = np.shape(fields)[1:]
    off = (pos[:, 0] < 0) | (pos[:, 0] >= h) | (pos[:, 1] < 0) | (pos[:, 1] >= w)
    if off.any():
        i = int(np.argmax(off))
        raise ValueError(f"next_cells: agent {i} at (row, col) {tuple(pos[i].tolist())} is off "
                         f"the {h}x{w} map")
    return greedy_descent(np.ascontiguousarray(fields, dtype=np.int32), pos, int(k))


__all__ = ["FIELD_CACHE", "UNREACHABLE", "FieldCache", "distance_fields", "next_cells"]
