"""Simultaneous moves with MAPF conflict rules, vectorized over envs and agents (see docs/env.md).

Rules, applied to a fixed point:
1. A move off the map or into an obstacle becomes a stay (a bump).
2. Vertex conflict: of all agents heading for one cell, only the highest-priority one moves;
   an agent that stays holds its cell against every mover.
3. Swap (two agents trading cells): both stay (the lower-priority one by rule, the higher one
   because its target is then held by a staying agent).
4. Repeat 2-3 until no agent loses: a blocked chain cascades backwards, while following
   (moving into a cell that is being vacated) and rotations of three or more agents are allowed.

How the fixed point is computed (no data-dependent loop): swaps and vertex conflicts are settled
once, then every remaining mover points at the agent that occupies its target (or at "empty").
A reverted move is never re-granted, and after the vertex round each target has a single
claimant, so the only further losses are cascades along these pointers: a mover succeeds iff its
chain does not end at a staying agent (it ends at an empty cell, or in a rotation). Pointer
doubling resolves all chains in ceil(log2(N + 2)) gathers. This equals iterating "find losers,
revert them" to convergence (a property test checks it against such a reference).

Path conflicts (a reward event, not a move rule; :func:`path_conflict`): after the move, an agent
is in a path conflict when its new cell is one of the next m cells that a higher-priority agent
within Chebyshev range R communicated to it at time t (what its intention channel showed).
"""

from __future__ import annotations

import math

import numpy as np
import torch

from panama.maps.grid import ACTION_DELTAS

_FREE_KEY = torch.iinfo(torch.int64).max  # "no claim" in the claim buffer


def action_deltas(device: torch.device | str = "cpu") -> torch.Tensor:
    """(5, 2) int64 (drow, dcol) per action: stay, up, down, left, right."""
    return torch.tensor(np.array(ACTION_DELTAS), dtype=torch.int64, device=device)


def move_table(free: torch.Tensor, width: int) -> torch.Tensor:
    """Target of every action from every cell, bumps applied (rule 1).

    Args:
        free: (P, H*W) bool passable cells of P maps.
        width: W.

    Returns:
        (P, H*W, 5) int64 flat target cell (the cell itself where the move is off the map or
        into an obstacle).
    """
    p, hw = free.shape
    cell = torch.arange(hw, device=free.device).expand(p, hw)
    return torch.stack([bumped_targets(cell, torch.full_like(cell, a), free, width)
                        for a in range(5)], -1)


def bumped_targets(cell: torch.Tensor, action: torch.Tensor, free: torch.Tensor, width: int,
                   deltas: torch.Tensor | None = None) -> torch.Tensor:
    """(B, N) cells and actions -> (B, N) int64 targets; off-map/obstacle moves stay."""
    if deltas is None:
        deltas = action_deltas(cell.device)
    height = free.shape[1] // width
    row, col = cell // width, cell % width
    d = deltas[action]  # (B, N, 2)
    trow, tcol = row + d[..., 0], col + d[..., 1]
    inside = (trow >= 0) & (trow < height) & (tcol >= 0) & (tcol < width)
    target = torch.where(inside, trow * width + tcol, cell)
    return torch.where(free.gather(1, target), target, cell)


def resolve_moves(
    cell: torch.Tensor,
    action: torch.Tensor,
    rank: torch.Tensor,
    free: torch.Tensor,
    width: int,
    *,
    occ: torch.Tensor | None = None,
    claim: torch.Tensor | None = None,
) -> tuple[torch.Tensor, torch.Tensor]:
    """One synchronous transition of all agents (rules 1-4).

    Args:
        cell: (B, N) int64 flat cells ``row * width + col``; distinct within each env.
        action: (B, N) int64 in 0..4.
        rank: (B, N) int64 priority ranks, 0 = highest, distinct within each env.
        free: (B, H*W) bool, True on passable cells.
        width: W.
        occ, claim: optional scratch buffers, see :func:`resolve_conflicts`.

    Returns:
        new_cell: (B, N) int64 cells after the step (distinct, all free).
        blocked: (B, N) bool, the agent tried to move (action != 0) but stays.
    """
    target = bumped_targets(cell, action, free, width)
    new_cell = resolve_conflicts(cell, target, rank, free.shape[1], occ=occ, claim=claim)
    return new_cell, (action != 0) & (new_cell == cell)


def resolve_conflicts(
    cell: torch.Tensor,
    target: torch.Tensor,
    rank: torch.Tensor,
    cells: int,
    *,
    occ: torch.Tensor | None = None,
    claim: torch.Tensor | None = None,
) -> torch.Tensor:
    """Rules 2-4 on bump-free targets.

    Args:
        cell: (B, N) int64 current cells (distinct per env).
        target: (B, N) int64 wanted cells (free; equal to ``cell`` for a stay).
        rank: (B, N) int64 priority ranks, 0 = highest.
        cells: H*W.
        occ: optional scratch (B, H*W) int64 filled with -1; restored before returning.
        claim: optional scratch (B, H*W) int64 filled with int64 max; restored before returning.

    Returns:
        (B, N) int64 cells after the step.
    """
    b, n = cell.shape
    dev = cell.device
    if occ is None:
        occ = torch.full((b, cells), -1, dtype=torch.int64, device=dev)
    if claim is None:
        claim = torch.full((b, cells), _FREE_KEY, dtype=torch.int64, device=dev)
    moving = target != cell  # (B, N) bool

    ids = torch.arange(n, device=dev).expand(b, n)
    occ.scatter_(1, cell, ids)
    occupant = occ.gather(1, target)  # (B, N) agent on the target cell now, or -1 (self: stay)
    occ.scatter_(1, cell, -1)
    # Swaps: a's target is b's cell and b's target is a's cell (index clamped when empty).
    moving &= ~((occupant >= 0) & (target.gather(1, occupant.clamp(min=0)) == cell))
    target = torch.where(moving, target, cell)

    # Vertex round: stayers hold their own cell (key -1), else the best rank wins the cell.
    key = torch.where(moving, rank, -1)
    claim.scatter_reduce_(1, target, key, reduce="amin")
    moving &= claim.gather(1, target) == key
    claim.scatter_(1, target, _FREE_KEY)

    # Cascades: follow "the agent on my target" pointers; n = empty cell, n + 1 = a stayer.
    empty, stay = n, n + 1
    nxt = torch.where(occupant >= 0, occupant, empty)
    nxt = torch.where(moving, nxt, stay)
    nxt = torch.cat([nxt, torch.tensor([[empty, stay]], device=dev).expand(b, 2)], 1)
    for _ in range(max(1, math.ceil(math.log2(n + 2)))):
        nxt = nxt.gather(1, nxt)
    moving &= nxt[:, :n] != stay
    return torch.where(moving, target, cell)


def visible_pairs(cell: torch.Tensor, rank: torch.Tensor, width: int,
                  comm_range: int) -> torch.Tensor:
    """(B, N, N) bool [b, i, j]: agent i hears agent j's intentions (j ranks higher, a smaller
    rank, and is within Chebyshev range ``comm_range``). cell, rank: (B, N) int64."""
    row, col = cell // width, cell % width
    cheb = torch.maximum((row[:, :, None] - row[:, None, :]).abs(),
                         (col[:, :, None] - col[:, None, :]).abs())
    return (rank[:, None, :] < rank[:, :, None]) & (cheb <= comm_range)


def path_conflict(
    cell: torch.Tensor,
    new_cell: torch.Tensor,
    plan: torch.Tensor,
    rank: torch.Tensor,
    width: int,
    comm_range: int,
    heard_rank: torch.Tensor | None = None,
) -> torch.Tensor:
    """(B, N) bool: the agent's new cell lies on a path communicated to it at time t.

    Args:
        cell, new_cell: (B, N) int64 cells before and after the move.
        plan: (B, N, m) int64 communicated cells at time t (the next m planned cells).
        rank: (B, N) int64 priority ranks at time t, 0 = highest.
        width: map width W (cells are flat, ``row * W + col``).
        comm_range: Chebyshev range R of intentions.
        heard_rank: (B, N) float32, the smallest rank whose communicated path covers each
            agent's new cell (N where none), when the observer's intention layer holds it
            exactly (r + m <= R: every agent whose path reaches the cell is in range). The rule
            is then one comparison per agent; None evaluates it pairwise, O(N²·m).
    """
    if heard_rank is not None:
        return heard_rank < rank.to(heard_rank.dtype)
    vis = visible_pairs(cell, rank, width, comm_range)  # (B, N, N)
    on_path = (plan[:, None, :, :] == new_cell[:, :, None, None]).any(-1)  # (B, N, N)
    return (vis & on_path).any(-1)


__all__ = [
    "action_deltas",
    "bumped_targets",
    "move_table",
    "path_conflict",
    "resolve_conflicts",
    "resolve_moves",
    "visible_pairs",
]
