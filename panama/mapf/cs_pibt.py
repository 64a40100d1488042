"""CS-PIBT: PIBT's priority inheritance over a learned policy's action ranking.

Veerapaneni et al. (ICAPS 2024, "Improving Learnt Local MAPF Policies with Heuristic Search")
keep a one-step policy's preferences but resolve the joint move the way PIBT does: agents are
visited from highest to lowest priority; each takes the most preferred target cell that no
higher-priority agent has reserved; an agent standing on that cell is asked, recursively, to
move away first (it inherits the priority), and when it cannot, the asker tries its next
preference. The result never has a vertex or a swap conflict, only following and rotations,
which the env's rules allow, so a shielded policy's moves are executed exactly.

Priorities are PIBT's: +1 per step away from the goal, reset to the fractional part on it,
which is what lets a far agent eventually push its way through (PIBT's reachability).

Cells are flat (``row * W + col``); ``ranked[i]`` lists agent i's candidate target cells best
first (moves into walls already mapped to the agent's own cell).

The joint move is PIBT's configuration generator run over the given candidate orders instead
of its distance sort (:func:`panama.mapf.pibt_kernels.set_new_config_ranked`), so CS-PIBT and
PIBT share one implementation of priority inheritance. ``swap=True`` (beyond the paper) adds
PIBT+swap's technique (Okumura, IJCAI 2023), as lacam3 does it: when an agent's first
preference is a step towards its goal onto an agent that must pass it in the other direction
along a corridor (``_swap_required``), and pulling that agent back along the corridor reaches a
branching cell (``_swap_possible``), the agent's candidate order is reversed, it steps away,
and the other agent is pulled into the cell it left. Without it, two agents that meet head-on
in a corridor get past each other only if the ranking sends one of them back all the way.

The kernels live in :mod:`panama.mapf.cs_pibt_kernels` and load on first use, so importing this
module (configs do, for the defaults) compiles nothing.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from panama.utils.lazy import lazy_attributes

if TYPE_CHECKING:  # compiled, loaded on first use (importing this module loads no kernel)
    from panama.mapf.cs_pibt_kernels import cs_pibt_batch, cs_pibt_step

# The shield's stall fallback (panama.models.shield; docs/deployment.md): 2 solves the 32- and
# 64-agent warehouse instances the published CS-PIBT (0) fails, with the lowest makespan of
# 2, 4, 8 and 16 (docs/experiments/2026-12-15-shield-stall-steps.md).
STALL_STEPS = 2
# The shield's swap technique (panama.models.shield; docs/deployment.md): on generated random
# 20x20 maps (20 % obstacles, 16 instances, 128 steps) the shipped policy's success at N = 64 rose
# from 5/16 (published CS-PIBT) to 15/16, and braided 17x17 mazes' at N = 16 from 0/16 to 8/16.
SWAP = True
# The learned ranking's defaults in the shield (panama.models.shield), measured on held-out
# generated instances (docs/deployment.md): each move's key is the network's probability minus
# DISTANCE_PRIOR x its change of the distance to the goal, plus fresh uniform noise of size
# TIE_NOISE (deterministic near-ties let agents livelock where PIBT's random ties do not).
DISTANCE_PRIOR = 0.5
TIE_NOISE = 0.5


def check_ranking(cell: np.ndarray, ranked: np.ndarray, free: np.ndarray, width: int) -> None:
    """Refuse a ranking the kernels must not see: every agent on a free cell, every candidate
    its own cell or a free neighbour of it. (B, N) cells, (B, N, K) ranked, (B, V) free."""
    b, n = ranked.shape[:2]
    num_cells = free.shape[1]
    if cell.shape != (b, n) or free.shape[0] != b or num_cells % width:
        raise ValueError(f"shapes disagree: cell {cell.shape}, ranked {ranked.shape}, free {free.shape}")
    here = np.broadcast_to(cell[..., None], ranked.shape)
    inside = (ranked >= 0) & (ranked < num_cells) & (here >= 0) & (here < num_cells)
    to, at = np.where(inside, ranked, 0), np.where(inside, here, 0)
    step = np.abs(to // width - at // width) + np.abs(to % width - at % width)
    rows = np.arange(b)[:, None, None]
    ok = inside & (step <= 1) & free[rows, to] & free[rows, at]
    if not ok.all():
        e, i, j = (int(x) for x in np.argwhere(~ok)[0])
        raise ValueError(
            f"env {e}, agent {i}: candidate {int(ranked[e, i, j])} is not the agent's free cell "
            f"{int(cell[e, i])} or a free neighbour of it (width {width})"
        )


def cs_pibt_grid(
    cell: np.ndarray,
    ranked: np.ndarray,
    priority: np.ndarray,
    free: np.ndarray,
    width: int,
    goal: np.ndarray | None = None,
    dist: np.ndarray | None = None,
    swap: bool = False,
) -> np.ndarray:
    """CS-PIBT's joint move of B envs on their maps, optionally with the swap technique.

    Args:
        cell: (B, N) int64 current flat cells.
        ranked: (B, N, K) int64 candidate targets per agent, most preferred first: each the
            agent's own cell or a free neighbour (checked; moves into walls map to the own cell).
        priority: (B, N) float64, higher moves first.
        free: (B, H*W) bool passable cells.
        width: W.
        goal: (B, N) int64 goals' flat cells (``swap`` only).
        dist: (B, N, H*W) integer distance of every cell to each agent's goal (``swap`` only;
            any layout, not copied). Only cells along the corridors around the agents are
            read, so walls and cut-off cells may hold anything; distances steer which moves
            are tried, never whether the joint move is legal.
        swap: add PIBT+swap's technique; off, the move is :func:`cs_pibt_step`'s.

    Returns:
        (B, N) int64 next cells: no two equal, no two agents trading cells.
    """
    cell = np.ascontiguousarray(cell, dtype=np.int64)
    ranked = np.ascontiguousarray(ranked, dtype=np.int64)
    free = np.ascontiguousarray(free, dtype=np.bool_)
    check_ranking(cell, ranked, free, width)
    b, n = cell.shape
    if swap:
        if goal is None or dist is None:
            raise ValueError("swap=True needs goal and dist")
        goal = np.ascontiguousarray(goal, dtype=np.int64)
        if not np.issubdtype(dist.dtype, np.integer):
            raise ValueError(f"dist must hold integers, got {dist.dtype}")
        if goal.shape != (b, n) or dist.shape != (b, n, free.shape[1]):
            raise ValueError(f"goal {goal.shape} / dist {dist.shape} do not match cell {cell.shape}")
        if ((goal < 0) | (goal >= free.shape[1])).any():
            raise ValueError("a goal outside the map")
    else:  # the generator reads neither without the swap technique
        goal, dist = np.zeros((b, n), np.int64), np.zeros((b, n, 0), np.int32)
    priority = np.ascontiguousarray(priority, dtype=np.float64)
    height = free.shape[1] // width
    from panama.mapf.cs_pibt_kernels import grid_batch

    return grid_batch(cell, ranked, priority, free, height, goal, dist, bool(swap))


def update_priority(priority: np.ndarray, on_goal: np.ndarray) -> np.ndarray:
    """PIBT's rule: +1 while away from the goal, back to the fractional part on it. Shapes agree."""
    return np.where(on_goal, priority - np.floor(priority), priority + 1.0)


def initial_priority(distance: np.ndarray, num_cells: int, tiebreak: np.ndarray) -> np.ndarray:
    """Farther agents first, then the per-episode tie-break (smaller wins); all in [0, 1)."""
    n = distance.shape[-1]
    return (distance + (n - tiebreak) / (n + 1.0)) / (num_cells + 1.0)


__getattr__ = lazy_attributes(
    __name__, "panama.mapf.cs_pibt_kernels:cs_pibt_batch", "panama.mapf.cs_pibt_kernels:cs_pibt_step"
)


__all__ = [
    "DISTANCE_PRIOR",
    "STALL_STEPS",
    "SWAP",
    "TIE_NOISE",
    "check_ranking",
    "cs_pibt_batch",
    "cs_pibt_grid",
    "cs_pibt_step",
    "initial_priority",
    "update_priority",
]
