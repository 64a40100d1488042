"""The fewest blackout agent-steps any policy could reach on an instance (a lower bound).

Network awareness can only cut blackouts where the map leaves room to: in a narrow warehouse
aisle inside a weak cell every path is in blackout. To read a policy's blackout count against
what is possible, each agent gets the fewest blackout steps over its paths from start to goal
that are at most ``slack`` longer than its shortest one (waits included), other agents ignored,
counted like :func:`panama.evaluation.links.link_stats` counts them (positions at steps 0 up to
the arrival). The instance's bound is the sum over agents.

Computed by dynamic programming over (step, cell) on the cells that can lie on such a path
(distance from the start plus distance to the goal within the budget): ``best[v]`` is the
fewest blackout positions of a walk of exactly t steps from the start to v.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from panama.planning.bfs import bfs_fields


@numba.njit(cache=True)
def _fewest(free, black, d_start, d_goal, start, goal, budget):
    """Fewest blackout positions on walks start -> goal of at most ``budget`` steps."""
    h, w = free.shape
    inf = np.int64(1) << 40
    best = np.full((h, w), inf, dtype=np.int64)
    nxt = np.empty_like(best)
    sr, sc, gr, gc = start[0], start[1], goal[0], goal[1]
    best[sr, sc] = np.int64(black[sr, sc])
    answer = best[gr, gc] if (sr == gr and sc == gc) else inf
    for t in range(1, budget + 1):
        nxt[:] = inf
        left = budget - t
        for r in range(h):
            for c in range(w):
                if not free[r, c] or d_start[r, c] > t or d_goal[r, c] > left:
                    continue
                m = best[r, c]  # wait
                if r > 0 and best[r - 1, c] < m:
                    m = best[r - 1, c]
                if r < h - 1 and best[r + 1, c] < m:
                    m = best[r + 1, c]
                if c > 0 and best[r, c - 1] < m:
                    m = best[r, c - 1]
                if c < w - 1 and best[r, c + 1] < m:
                    m = best[r, c + 1]
                if m < inf:
                    nxt[r, c] = m + np.int64(black[r, c])
        best, nxt = nxt, best
        if best[gr, gc] < answer:
            answer = best[gr, gc]
    return answer


def blackout_lower_bound(
    free: np.ndarray, blackout: np.ndarray, starts: np.ndarray, goals: np.ndarray,
    slack: float = 0.1,
) -> np.ndarray:
    """Per agent, the fewest blackout positions over paths at most ``slack`` longer than shortest.

    Args:
        free: (H, W) bool passable cells.
        blackout: (H, W) bool cells whose SINR is below kappa.
        starts, goals: (N, 2) int (row, col).
        slack: allowed relative detour (0.1 = 10 % more steps than the shortest path).

    Returns:
        (N,) int64; the instance's bound is the sum. Raises ValueError if a goal is unreachable.
    """
    starts = np.asarray(starts, dtype=np.int64)
    goals = np.asarray(goals, dtype=np.int64)
    free = np.ascontiguousarray(free, dtype=bool)
    black = np.ascontiguousarray(blackout, dtype=bool)
    _check_cells(free, black, starts, goals)  # the kernel indexes the map with them
    d_from_start = bfs_fields(free, starts)  # (N, H, W)
    d_to_goal = bfs_fields(free, goals)
    out = np.empty(len(starts), dtype=np.int64)
    for i in range(len(starts)):
        d = int(d_to_goal[i, starts[i, 0], starts[i, 1]])
        if d < 0:
            raise ValueError(f"agent {i}: goal {tuple(goals[i])} unreachable from {tuple(starts[i])}")
        budget = math.floor(d * (1.0 + slack) + 1e-9)
        ds = np.where(d_from_start[i] < 0, budget + 1, d_from_start[i])
        dg = np.where(d_to_goal[i] < 0, budget + 1, d_to_goal[i])
        out[i] = _fewest(free, black, ds, dg, starts[i], goals[i], budget)
    return out


def _check_cells(free: np.ndarray, black: np.ndarray, starts: np.ndarray, goals: np.ndarray
                 ) -> None:
    if free.ndim != 2 or black.shape != free.shape:
        raise ValueError(f"free and blackout must be (H, W) of one shape, got {free.shape} and "
                         f"{black.shape}")
    if starts.ndim != 2 or starts.shape[1:] != (2,) or goals.shape != starts.shape:
        raise ValueError(f"starts and goals must be (N, 2) (row, col), got {starts.shape} and "
                         f"{goals.shape}")
    h, w = free.shape
    for label, cells in (("start", starts), ("goal", goals)):
        inside = (cells[:, 0] >= 0) & (cells[:, 0] < h) & (cells[:, 1] >= 0) & (cells[:, 1] < w)
        ok = inside.copy()
        ok[inside] = free[cells[inside, 0], cells[inside, 1]]
        if not ok.all():
            i = int(np.argmin(ok))
            raise ValueError(f"agent {i}: {label} {tuple(cells[i].tolist())} is not a free cell "
                             f"of the {h}x{w} map")


__all__ = ["blackout_lower_bound"]
