"""Coverage-weighted cost-to-go: steps to the goal, each step spent in a blackout cell costing more.

A shortest path that crosses a blackout zone loses the robot's link for every step inside it;
a path a few steps longer may stay covered. To let PIBT (and the shield that runs the learned
ranking through it) take such detours, its per-goal distance table is replaced by

    D(goal) = 0,   D(v) = cost(v) + min over free neighbours u of D(u),   cost(v) = 1 + c * blackout(v)

i.e. every position an agent holds before it reaches its goal costs one step, plus ``c`` when
that cell is in blackout (the positions :func:`panama.evaluation.links.link_stats` counts). The
cost is charged for the cell being left, so ranking a cell's neighbours by ``D`` alone is the
cheapest continuation, waiting included, and ``D`` strictly decreases along every cheapest
path, which is what PIBT's progress (the highest-priority agent always gets closer) needs.
With ``c = 0`` the table is the BFS distance exactly.
"""

from __future__ import annotations

import numba
import numpy as np

from panama.planning.bfs import _DC, _DR, UNREACHABLE
from panama.utils.validate import require_int


@numba.njit(cache=True)
def _heap_push(heap_d, heap_v, size, d, v):  # pragma: no cover - compiled
    i = size
    heap_d[i], heap_v[i] = d, v
    while i > 0:
        p = (i - 1) // 2
        if heap_d[p] <= heap_d[i]:
            break
        heap_d[p], heap_d[i] = heap_d[i], heap_d[p]
        heap_v[p], heap_v[i] = heap_v[i], heap_v[p]
        i = p
    return size + 1


@numba.njit(cache=True)
def _heap_pop(heap_d, heap_v, size):  # pragma: no cover - compiled
    d, v = heap_d[0], heap_v[0]
    size -= 1
    heap_d[0], heap_v[0] = heap_d[size], heap_v[size]
    i = 0
    while True:
        left, right, best = 2 * i + 1, 2 * i + 2, i
        if left < size and heap_d[left] < heap_d[best]:
            best = left
        if right < size and heap_d[right] < heap_d[best]:
            best = right
        if best == i:
            break
        heap_d[best], heap_d[i] = heap_d[i], heap_d[best]
        heap_v[best], heap_v[i] = heap_v[i], heap_v[best]
        i = best
    return d, v, size


@numba.njit(cache=True)
def _cost_fields(free, cost, goals):  # pragma: no cover - compiled
    h, w = free.shape
    n = goals.shape[0]
    out = np.full((n, h, w), -1, dtype=np.int32)
    # every cell enters the heap at most once per neighbour that lowers it: 4 V + 1 entries
    heap_d = np.empty(4 * h * w + 1, dtype=np.int64)
    heap_v = np.empty(4 * h * w + 1, dtype=np.int64)
    done = np.zeros(h * w, dtype=np.bool_)
    for a in range(n):
        gr, gc = goals[a, 0], goals[a, 1]
        if gr < 0 or gr >= h or gc < 0 or gc >= w or not free[gr, gc]:
            continue
        dist = out[a]
        done[:] = False
        dist[gr, gc] = 0
        size = _heap_push(heap_d, heap_v, 0, 0, gr * w + gc)
        while size > 0:
            d, cell, size = _heap_pop(heap_d, heap_v, size)
            if done[cell]:
                continue
            done[cell] = True
            r, c = cell // w, cell % w
            for k in range(4):
                nr, nc = r + _DR[k], c + _DC[k]
                if 0 <= nr < h and 0 <= nc < w and free[nr, nc]:
                    nd = d + cost[nr, nc]  # a step from (nr, nc) into this cell costs its own cost
                    if dist[nr, nc] < 0 or nd < dist[nr, nc]:
                        dist[nr, nc] = nd
                        size = _heap_push(heap_d, heap_v, size, nd, nr * w + nc)
    return out


def step_costs(free: np.ndarray, blackout: np.ndarray, blackout_cost: int) -> np.ndarray:
    """(H, W) int32 cost of one step spent on each cell: 1, plus ``blackout_cost`` in blackout."""
    free, blackout = np.asarray(free, dtype=bool), np.asarray(blackout, dtype=bool)
    if blackout.shape != free.shape:
        raise ValueError(f"blackout map has shape {blackout.shape}, the map {free.shape}")
    require_int("blackout_cost", blackout_cost, 0)
    return np.where(blackout & free, 1 + blackout_cost, 1).astype(np.int32)


def cost_fields(free: np.ndarray, cost: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """Per goal, every cell's cost-to-go with ``cost`` (H, W) int >= 1 per step held in a cell
    (:func:`step_costs`); (A, H, W) int32, ``UNREACHABLE`` where the goal cannot be reached."""
    free = np.ascontiguousarray(free, dtype=bool)
    cost = np.ascontiguousarray(cost, dtype=np.int32)
    if cost.shape != free.shape or (cost[free] < 1).any():
        raise ValueError(f"cost must be an int >= 1 per free cell of the {free.shape} map")
    goals = np.ascontiguousarray(np.asarray(goals, dtype=np.int64).reshape(-1, 2))
    return _cost_fields(free, cost, goals)


def coverage_fields(
    free: np.ndarray, goals: np.ndarray, blackout: np.ndarray, blackout_cost: int
) -> np.ndarray:
    """Per goal, every cell's coverage-weighted cost-to-go (module docstring).

    Args:
        free: (H, W) bool passable cells.
        goals: (A, 2) int (row, col).
        blackout: (H, W) bool cells in blackout (SINR below kappa).
        blackout_cost: extra cost of a step spent in blackout (0: the BFS distance).

    Returns:
        (A, H, W) int32; ``UNREACHABLE`` (-1) on obstacles and on cells cut off from the goal.
    """
    return cost_fields(free, step_costs(free, blackout, blackout_cost), goals)


__all__ = ["UNREACHABLE", "cost_fields", "coverage_fields", "step_costs"]
