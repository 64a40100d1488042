"""Independent shortest paths: every agent follows its own BFS path and ignores the others.

A collision-ignoring lower bound on makespan and sum of costs (each agent's cost is its
single-agent distance). The plan is usually *not* a valid MAPF solution; ``info`` counts the
vertex and swap conflicts it contains so reports can say how far from feasible it is.
"""

from __future__ import annotations

import time
from collections import Counter

import numpy as np

from panama.mapf.types import PlanResult
from panama.maps.grid import GridMap
from panama.planning import UNREACHABLE, distance_fields, next_cells


def count_conflicts(paths: np.ndarray) -> tuple[int, int]:
    """(vertex, swap) conflict counts of a (T+1, N, 2) plan.

    Vertex: pairs of agents (i < j) on one cell at one timestep. Swap: pairs (i < j) that
    exchange cells between t and t+1.
    """
    paths = np.asarray(paths, dtype=np.int64)
    ids = paths[..., 0] * (int(paths[..., 1].max(initial=0)) + 1) + paths[..., 1]  # (T+1, N)
    vertex = 0
    for row in ids:
        _, counts = np.unique(row, return_counts=True)
        vertex += int((counts * (counts - 1) // 2).sum())
    swap = 0
    for t in range(len(ids) - 1):
        moved = ids[t] != ids[t + 1]
        if not moved.any():
            continue
        edges = Counter(zip(ids[t][moved].tolist(), ids[t + 1][moved].tolist(), strict=True))
        swap += sum(k * edges.get((v, u), 0) for (u, v), k in edges.items() if u < v)
    return vertex, swap


def plan_independent(
    grid: GridMap | np.ndarray,
    starts: np.ndarray,
    goals: np.ndarray,
    *,
    time_limit_s: float = 10.0,
    seed: int = 0,
    max_steps: int | None = None,
    sinr: np.ndarray | None = None,
) -> PlanResult:
    """Each agent's greedy descent of its distance field (tie-break up, down, left, right).

    ``solved`` means every agent reaches its goal within ``max_steps``, *not* that the plan is
    conflict-free; see ``info["collision_free"]``. ``time_limit_s``, ``seed`` and ``sinr`` are
    accepted for interface compatibility and unused (the result is deterministic).
    """
    del time_limit_s, seed, sinr
    t0 = time.perf_counter()
    starts = np.asarray(starts, dtype=np.int64).reshape(-1, 2)
    goals = np.asarray(goals, dtype=np.int64).reshape(-1, 2)
    fields = distance_fields(grid, goals)  # (N, H, W) int32
    lengths = fields[np.arange(len(starts)), starts[:, 0], starts[:, 1]].astype(np.int64)
    reachable = lengths != UNREACHABLE
    horizon = int(lengths[reachable].max(initial=0))
    if max_steps is not None:
        horizon = min(horizon, int(max_steps))
    paths = np.concatenate([starts[None], next_cells(fields, starts, horizon).transpose(1, 0, 2)])
    solved = bool(reachable.all() and (paths[-1] == goals).all())
    vertex, swap = count_conflicts(paths)
    wall = time.perf_counter() - t0
    costs = np.where(reachable, np.minimum(lengths, horizon), horizon)
    info = {
        "planner": "independent",
        "vertex_conflicts": vertex,
        "swap_conflicts": swap,
        "collision_free": vertex == 0 and swap == 0,
        "reachable": bool(reachable.all()),
        "lower_bound_soc": int(costs.sum()),
        "lower_bound_makespan": horizon,
    }
    return PlanResult(paths.astype(np.int64), solved, wall, wall if solved else None, 0, info)


__all__ = ["count_conflicts", "plan_independent"]
