"""CS-PIBT's compiled joint move (numba), on PIBT's configuration generator.

:mod:`panama.mapf.cs_pibt` documents the algorithm and holds what imports cheaply (defaults,
priorities, the ranking check); this module is loaded on first use.
"""

from __future__ import annotations

import numba
import numpy as np

from panama.mapf.pibt_kernels import neighbour_table, rank_candidates, set_new_config_ranked

_NO_MAP = (
    np.zeros((0, 4), np.int32), np.zeros(0, np.int32), np.zeros((0, 0), np.int32),
    np.zeros(0, np.int32), np.zeros(0), 0.0,
)  # the generator's ``g`` when it reads no map (no swap technique)


@numba.njit(cache=True)
def _joint_move(cell, ranked, order, g, ws, swap):
    q_from = cell.astype(np.int32)
    q_to = np.full(cell.shape[0], -1, dtype=np.int32)
    rank_candidates(q_from, ranked, ws)
    if not set_new_config_ranked(q_from, q_to, order, g, ws, swap):
        raise RuntimeError("CS-PIBT: an agent found no cell, not even its own")
    return q_to.astype(np.int64)


@numba.njit(cache=True)
def _workspace(num_cells, num_agents, num_cand):
    """The generator's scratch arrays (occ, cand, aws, rng), clean."""
    return (
        np.full((2, num_cells), -1, dtype=np.int32),
        np.zeros((num_agents, num_cand), dtype=np.int32),
        np.zeros((4, num_agents), dtype=np.int32),
        np.ones(1, dtype=np.uint64),  # never drawn from: the order is given
    )


@numba.njit(cache=True)
def cs_pibt_step(cell, ranked, order, num_cells):
    """One joint move of one env, CS-PIBT as published (no map needed, no swap technique).

    Args:
        cell: (N,) int64 current flat cells.
        ranked: (N, K) int64 candidate targets per agent, most preferred first.
        order: (N,) int64 agents from highest to lowest priority.
        num_cells: H * W.

    Returns:
        (N,) int64 next cells: no two equal, no two agents trading cells. An agent whose
        candidates are all taken stays.
    """
    ws = _workspace(num_cells, cell.shape[0], ranked.shape[1] + 1)
    return _joint_move(cell, ranked, order, _NO_MAP, ws, False)


@numba.njit(cache=True)
def cs_pibt_batch(cell, ranked, priority, num_cells):
    """``cs_pibt_step`` for B envs: (B, N) cells, (B, N, K) ranked, (B, N) float64 priority
    (higher moves first) -> (B, N) int64 next cells."""
    out = np.empty_like(cell)
    for b in range(cell.shape[0]):
        order = np.argsort(-priority[b], kind="mergesort")
        out[b] = cs_pibt_step(cell[b], ranked[b], order, num_cells)
    return out


@numba.njit(cache=True)
def grid_batch(cell, ranked, priority, free, height, goal, dist, swap):
    """:func:`panama.mapf.cs_pibt.cs_pibt_grid` after its checks (same arguments, H for W)."""
    b_total, n = cell.shape
    num_cells = free.shape[1]
    out = np.empty_like(cell)
    ws = _workspace(num_cells, n, 5)  # own cell + 4 neighbours, checked by check_ranking
    for b in range(b_total):
        nbr, deg = neighbour_table(free[b].reshape((height, num_cells // height)))
        g = (nbr, deg, dist[b], goal[b].astype(np.int32), np.zeros(0), 0.0)
        order = np.argsort(-priority[b], kind="mergesort")
        # a constant flag, not the argument: numba then drops the branch not taken, and the
        # move without the technique runs as fast as cs_pibt_step (50x faster than with a
        # run-time False, measured at N = 128)
        if swap:
            out[b] = _joint_move(cell[b], ranked[b], order, g, ws, True)
        else:
            out[b] = _joint_move(cell[b], ranked[b], order, g, ws, False)
    return out


__all__ = ["cs_pibt_batch", "cs_pibt_step", "grid_batch"]
