"""An independent MAPF solution checker and the standard solution metrics.

Deliberately shares no code with the planners (only the grid and the record types of
:mod:`panama.mapf.types`), so that a planner bug cannot hide behind the same bug in its checker.
Rules are the env's and LaCAM's: each step every agent waits or moves to a 4-neighbour inside
the map and off obstacles; no two agents share a cell (vertex conflict) or traverse the same edge
in opposite directions (swap conflict); following and rotations of three or more agents are
allowed.
"""

from __future__ import annotations

import numpy as np

from panama.mapf.types import ValidationReport, Violation
from panama.maps.grid import GridMap, as_blocked


def _cell(p: np.ndarray) -> str:
    return f"({int(p[0])}, {int(p[1])})"


def validate_solution(
    grid: GridMap | np.ndarray,
    starts: np.ndarray,
    goals: np.ndarray,
    paths: np.ndarray,
    *,
    max_errors: int = 1000,
) -> ValidationReport:
    """Check a plan against every MAPF rule.

    Args:
        grid: a GridMap or (H, W) bool obstacle array.
        starts, goals: (N, 2) int (row, col).
        paths: (T+1, N, 2) int (row, col), t=0 the start configuration.
        max_errors: stop collecting after this many violations.
    """
    blocked = as_blocked(grid)
    h, w = blocked.shape
    starts = np.asarray(starts).reshape(-1, 2)
    goals = np.asarray(goals).reshape(-1, 2)
    paths = np.asarray(paths)
    found: list[Violation] = []

    def add(kind: str, agent: int, t: int, msg: str, other: int | None = None) -> bool:
        found.append(Violation(kind, agent, t, f"agent {agent}, t={t}: {msg}", other))
        return len(found) >= max_errors

    n = len(starts)
    if paths.ndim != 3 or paths.shape[0] < 1 or paths.shape[1:] != (n, 2) or len(goals) != n:
        add(
            "shape",
            -1,
            0,
            f"paths of shape {paths.shape} do not match {n} starts and "
            f"{len(goals)} goals (expected (T+1, {n}, 2))",
        )
        return ValidationReport(tuple(found))
    paths = paths.astype(np.int64)
    for i in np.flatnonzero((paths[0] != starts).any(axis=1)).tolist():
        if add("start", i, 0, f"starts at {_cell(paths[0, i])}, not {_cell(starts[i])}"):
            return ValidationReport(tuple(found), True)

    inside = (paths[..., 0] >= 0) & (paths[..., 0] < h) & (paths[..., 1] >= 0) & (paths[..., 1] < w)
    rr, cc = np.where(inside, paths[..., 0], 0), np.where(inside, paths[..., 1], 0)
    on_obstacle = inside & blocked[rr, cc]
    for t, i in np.argwhere(~inside).tolist():
        if add("bounds", i, t, f"at {_cell(paths[t, i])}, outside the {h}x{w} map"):
            return ValidationReport(tuple(found), True)
    for t, i in np.argwhere(on_obstacle).tolist():
        if add("obstacle", i, t, f"on obstacle cell {_cell(paths[t, i])}"):
            return ValidationReport(tuple(found), True)

    step = np.abs(np.diff(paths, axis=0)).sum(axis=-1)  # (T, N) Manhattan length of each move
    for t, i in np.argwhere(step > 1).tolist():
        msg = f"jumps from {_cell(paths[t, i])} to {_cell(paths[t + 1, i])} (t={t}->{t + 1})"
        if add("move", i, t, msg):
            return ValidationReport(tuple(found), True)

    # Cell ids that stay distinct even off the map (a path may be wrong in several ways).
    ids = (paths[..., 0] + 1) * (w + 2) + (paths[..., 1] + 1)  # (T+1, N) int64
    for t in range(paths.shape[0]):
        cells, counts = np.unique(ids[t], return_counts=True)
        for cell in cells[counts > 1]:
            sharing = np.flatnonzero(ids[t] == cell).tolist()  # every pair is one conflict
            for a, i in enumerate(sharing):
                for j in sharing[a + 1 :]:
                    msg = f"vertex conflict with agent {j} at {_cell(paths[t, i])}"
                    if add("vertex", i, t, msg, j):
                        return ValidationReport(tuple(found), True)
        if t + 1 == paths.shape[0]:
            break
        here: dict[int, list[int]] = {}  # cell -> agents on it at t (several if in conflict)
        for a, c in enumerate(ids[t].tolist()):
            here.setdefault(c, []).append(a)
        for i in np.flatnonzero(ids[t] != ids[t + 1]).tolist():
            for j in here.get(int(ids[t + 1, i]), []):
                if j > i and ids[t + 1, j] == ids[t, i]:
                    msg = (
                        f"swap conflict with agent {j} on edge {_cell(paths[t, i])}-"
                        f"{_cell(paths[t + 1, i])} (t={t}->{t + 1})"
                    )
                    if add("swap", i, t, msg, j):
                        return ValidationReport(tuple(found), True)

    last = paths.shape[0] - 1
    for i in np.flatnonzero((paths[-1] != goals).any(axis=1)).tolist():
        if add("goal", i, last, f"ends at {_cell(paths[-1, i])}, not its goal {_cell(goals[i])}"):
            return ValidationReport(tuple(found), True)
    return ValidationReport(tuple(found))


def agent_costs(paths: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """(N,) int64: per agent, the last time it arrives at its goal and stays there until the end.

    An agent not on its goal at the end costs the full horizon T.
    """
    paths = np.asarray(paths)
    at_goal = (paths == np.asarray(goals)[None]).all(axis=-1)  # (T+1, N)
    horizon = paths.shape[0] - 1
    # Index of the last step the agent is *off* its goal; it arrives one step later.
    off = ~at_goal
    last_off = np.where(off.any(axis=0), horizon - np.argmax(off[::-1], axis=0), -1)
    return np.where(at_goal[-1], last_off + 1, horizon).astype(np.int64)


def sum_of_costs(paths: np.ndarray, goals: np.ndarray) -> int:
    return int(agent_costs(paths, goals).sum())


def sum_of_loss(paths: np.ndarray, goals: np.ndarray) -> int:
    """Agent-steps not spent resting on the goal (LaCAM*'s objective; <= sum of costs)."""
    at_goal = (np.asarray(paths) == np.asarray(goals)[None]).all(axis=-1)  # (T+1, N)
    return int((~(at_goal[:-1] & at_goal[1:])).sum())


def makespan(paths: np.ndarray, goals: np.ndarray) -> int:
    """First time from which everyone rests on its goal (the horizon T if never)."""
    costs = agent_costs(paths, goals)
    return int(costs.max()) if costs.size else 0


def isr(paths: np.ndarray, goals: np.ndarray) -> float:
    """Individual success rate: share of agents on their goal at the last step."""
    at_goal = (np.asarray(paths)[-1] == np.asarray(goals)).all(axis=-1)
    return float(at_goal.mean()) if at_goal.size else 1.0


def success(paths: np.ndarray, goals: np.ndarray) -> bool:
    """All agents on their goals at the last step (CSR for one instance)."""
    return bool((np.asarray(paths)[-1] == np.asarray(goals)).all())


__all__ = [
    "agent_costs",
    "isr",
    "makespan",
    "success",
    "sum_of_costs",
    "sum_of_loss",
    "validate_solution",
]
