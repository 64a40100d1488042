"""Compiled kernels: breadth-first distance fields and greedy descent along them.

Python loops over cells would cost seconds on a warehouse; numba keeps 256 fields of the
161x63 map in tens of milliseconds on one core.
"""

from __future__ import annotations

import numba
import numpy as np

UNREACHABLE = -1  # distance value on obstacles and on cells that cannot reach the goal

# Neighbour order = action order up, down, left, right (the planned-path tie-break).
_DR = np.array([-1, 1, 0, 0], dtype=np.int64)
_DC = np.array([0, 0, -1, 1], dtype=np.int64)


@numba.njit(cache=True)
def bfs_fields(free: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """(H, W) bool free, (A, 2) int64 goals -> (A, H, W) int32 4-connected distances."""
    h, w = free.shape
    n = goals.shape[0]
    if n and goals.shape[1] != 2:  # goals[a, 1] would read past a (A, 1) array
        raise ValueError("bfs_fields: goals must be (A, 2) (row, col)")
    out = np.full((n, h, w), -1, dtype=np.int32)
    queue = np.empty(h * w, dtype=np.int64)
    for a in range(n):
        gr, gc = goals[a, 0], goals[a, 1]
        if gr < 0 or gr >= h or gc < 0 or gc >= w or not free[gr, gc]:
            continue
        dist = out[a]
        dist[gr, gc] = 0
        queue[0] = gr * w + gc
        head, tail = 0, 1
        while head < tail:
            cell = queue[head]
            head += 1
            r, c = cell // w, cell % w
            d = dist[r, c] + 1
            for k in range(4):
                nr, nc = r + _DR[k], c + _DC[k]
                if 0 <= nr < h and 0 <= nc < w and free[nr, nc] and dist[nr, nc] < 0:
                    dist[nr, nc] = d
                    queue[tail] = nr * w + nc
                    tail += 1
    return out


@numba.njit(cache=True)
def greedy_descent(fields: np.ndarray, pos: np.ndarray, k: int) -> np.ndarray:
    """(A, H, W) int32 fields, (A, 2) int64 positions -> (A, k, 2) next k cells on a shortest path.

    At each step the first neighbour (up, down, left, right) one closer to the goal is taken;
    once on the goal (or if the goal is unreachable) the path stays put.
    """
    n, h, w = fields.shape
    if pos.shape[0] != n or (n and pos.shape[1] != 2):
        raise ValueError("greedy_descent: pos must be (A, 2), one position per field")
    out = np.empty((n, k, 2), dtype=np.int64)
    for a in range(n):
        r, c = pos[a, 0], pos[a, 1]
        if r < 0 or r >= h or c < 0 or c >= w:  # read outside the field otherwise
            raise ValueError("greedy_descent: a position is off the map")
        for t in range(k):
            d = fields[a, r, c]
            if d > 0:
                for j in range(4):
                    nr, nc = r + _DR[j], c + _DC[j]
                    if 0 <= nr < h and 0 <= nc < w and fields[a, nr, nc] == d - 1:
                        r, c = nr, nc
                        break
            out[a, t, 0] = r
            out[a, t, 1] = c
    return out
