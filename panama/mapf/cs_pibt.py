"""CS-PIBT: PIBT's priority inheritance over a learned policy's action ranking (compiled).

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
"""

from __future__ import annotations

import numba
import numpy as np

# The shield's stall fallback (panama.models.shield; docs/deployment.md): on
# warehouse-10-20-10-2-1 (3 MovingAI scenarios, run 2's warehouse graduate) success at
# N = 32 / 64 rose from 1/3 / 0/3 (published CS-PIBT, 0) to 3/3 / 3/3, with the lowest makespan
# of 2, 4, 8, 16.
STALL_STEPS = 2


@numba.njit(cache=True)
def _push(i0, cell, ranked, nxt, occ_now, occ_next, stack):
    """PIBT(i0) with priority inheritance, recursion written as an explicit stack.

    A frame is (agent, the agent pushing it or -1, its next candidate index). Trying candidate
    v reserves v; when another unassigned agent stands on v, a frame for it goes on top. A frame
    that runs out of candidates keeps its agent on its cell and reports failure to the frame
    below, which then tries its own next candidate.
    """
    num_cand = ranked.shape[1]
    top = 0
    stack[0, 0], stack[0, 1], stack[0, 2] = i0, -1, 0
    child_failed = False
    while top >= 0:
        i, parent, k = stack[top, 0], stack[top, 1], stack[top, 2]
        pushed = False
        done = False
        if child_failed:
            child_failed = False  # the agent on i's last try stays there: go on with k
        while k < num_cand:
            v = ranked[i, k]
            k += 1
            if occ_next[v] != -1:  # reserved by a higher-priority agent (or by one that stays)
                continue
            if parent >= 0 and v == cell[parent]:  # would swap with the agent pushing i
                continue
            occ_next[v] = i
            nxt[i] = v
            j = occ_now[v]
            if j != -1 and j != i and nxt[j] == -1:
                stack[top, 2] = k
                top += 1
                stack[top, 0], stack[top, 1], stack[top, 2] = j, i, 0
                pushed = True
            else:
                done = True
            break
        if pushed:
            continue
        if not done:  # no candidate left: stay, and let the pusher try its next one
            nxt[i] = cell[i]
            occ_next[cell[i]] = i
            child_failed = True
        top -= 1
        # a success makes every frame below succeed too (their reservation stands)
        if done:
            return True
    return False


@numba.njit(cache=True)
def cs_pibt_step(cell, ranked, order, num_cells):
    """One joint move of one env.

    Args:
        cell: (N,) int64 current flat cells.
        ranked: (N, K) int64 candidate targets per agent, most preferred first.
        order: (N,) int64 agents from highest to lowest priority.
        num_cells: H * W.

    Returns:
        (N,) int64 next cells: no two equal, no two agents trading cells.
    """
    n = cell.shape[0]
    occ_now = np.full(num_cells, -1, dtype=np.int64)
    occ_next = np.full(num_cells, -1, dtype=np.int64)
    for i in range(n):
        occ_now[cell[i]] = i
    nxt = np.full(n, -1, dtype=np.int64)
    stack = np.empty((n + 1, 3), dtype=np.int64)
    for i in order:
        if nxt[i] == -1:
            _push(i, cell, ranked, nxt, occ_now, occ_next, stack)
    return nxt


@numba.njit(cache=True)
def cs_pibt_batch(cell, ranked, priority, num_cells):
    """``cs_pibt_step`` for B envs: (B, N) cells, (B, N, K) ranked, (B, N) float64 priority
    (higher moves first) -> (B, N) int64 next cells."""
    out = np.empty_like(cell)
    for b in range(cell.shape[0]):
        order = np.argsort(-priority[b], kind="mergesort")
        out[b] = cs_pibt_step(cell[b], ranked[b], order, num_cells)
    return out


def update_priority(priority: np.ndarray, on_goal: np.ndarray) -> np.ndarray:
    """PIBT's rule: +1 while away from the goal, back to the fractional part on it. Shapes agree."""
    return np.where(on_goal, priority - np.floor(priority), priority + 1.0)


def initial_priority(distance: np.ndarray, num_cells: int, tiebreak: np.ndarray) -> np.ndarray:
    """Farther agents first, then the per-episode tie-break (smaller wins); all in [0, 1)."""
    n = distance.shape[-1]
    return (distance + (n - tiebreak) / (n + 1.0)) / (num_cells + 1.0)


__all__ = ["STALL_STEPS", "cs_pibt_batch", "cs_pibt_step", "initial_priority", "update_priority"]
