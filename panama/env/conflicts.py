"""Simultaneous moves with MAPF conflict rules, vectorized over envs and agents (design §2).

Rules, applied to a fixed point:
1. A move off the map or into an obstacle becomes a stay (a bump).
2. Vertex conflict: of all agents heading for one cell, only the highest-priority one moves;
   an agent that stays holds its cell against every mover.
3. Swap (two agents trading cells): both stay (the lower-priority one by rule, the higher one
   because its target is then held by a staying agent).
4. Steps 2-3 repeat until no agent loses: a blocked chain cascades backwards, while following
   (moving into a cell that is being vacated) and rotations of three or more agents are allowed.

A reverted move is never re-granted, which is safe: a cell claimed by a mover is lost to a later
stay only when its current occupant stays, and then every claimant loses it. Each round turns
at least one mover into a stayer, so there are at most N rounds.
"""

from __future__ import annotations

import numpy as np
import torch

from panama.maps.grid import ACTION_DELTAS

_FREE_KEY = torch.iinfo(torch.int64).max  # "no claim" in the claim buffer


def action_deltas(device: torch.device | str = "cpu") -> torch.Tensor:
    """(5, 2) int64 (drow, dcol) per action: stay, up, down, left, right."""
    return torch.tensor(np.array(ACTION_DELTAS), dtype=torch.int64, device=device)


def resolve_moves(
    cell: torch.Tensor,
    action: torch.Tensor,
    rank: torch.Tensor,
    free: torch.Tensor,
    width: int,
    *,
    occ: torch.Tensor | None = None,
    claim: torch.Tensor | None = None,
    deltas: torch.Tensor | None = None,
) -> tuple[torch.Tensor, torch.Tensor]:
    """One synchronous transition of all agents.

    Args:
        cell: (B, N) int64 flat cells ``row * width + col``; distinct within each env.
        action: (B, N) int64 in 0..4.
        rank: (B, N) int64 priority ranks, 0 = highest, distinct within each env.
        free: (B, H*W) bool, True on passable cells.
        width: W.
        occ: optional scratch (B, H*W) int64 filled with -1; restored before returning.
        claim: optional scratch (B, H*W) int64 filled with int64 max; restored before returning.
        deltas: optional (5, 2) int64 action deltas on the right device.

    Returns:
        new_cell: (B, N) int64 cells after the step (distinct, all free).
        blocked: (B, N) bool, the agent tried to move (action != 0) but stays.
    """
    b, n = cell.shape
    hw = free.shape[1]
    dev = cell.device
    if deltas is None:
        deltas = action_deltas(dev)
    if occ is None:
        occ = torch.full((b, hw), -1, dtype=torch.int64, device=dev)
    if claim is None:
        claim = torch.full((b, hw), _FREE_KEY, dtype=torch.int64, device=dev)
    row, col = cell // width, cell % width
    d = deltas[action]  # (B, N, 2)
    trow, tcol = row + d[..., 0], col + d[..., 1]
    height = hw // width
    inside = (trow >= 0) & (trow < height) & (tcol >= 0) & (tcol < width)
    target = torch.where(inside, trow * width + tcol, cell)  # (B, N) int64
    target = torch.where(free.gather(1, target), target, cell)  # obstacle bumps stay
    moving = target != cell  # (B, N) bool

    agent_ids = torch.arange(n, device=dev).expand(b, n)
    occ.scatter_(1, cell, agent_ids)
    occupant = occ.gather(1, target)  # (B, N) agent on the target cell now, or -1
    occ.scatter_(1, cell, -1)
    has_occ = occupant >= 0
    occupant = occupant.clamp(min=0)
    # A swap never dissolves on its own (both agents only lose moves), so detect it once.
    swap = moving & has_occ & (target.gather(1, occupant) == cell) & moving.gather(1, occupant)
    moving = moving & ~swap
    target = torch.where(swap, cell, target)

    for _ in range(n + 1):
        key = torch.where(moving, rank, -1)  # stayers hold their own cell against every mover
        claim.scatter_reduce_(1, target, key, reduce="amin")
        lose = moving & (claim.gather(1, target) != key)
        claim.scatter_(1, target, _FREE_KEY)
        if not bool(lose.any()):
            break
        moving = moving & ~lose
        target = torch.where(lose, cell, target)
    blocked = (action != 0) & ~moving
    return target, blocked


__all__ = ["action_deltas", "resolve_moves"]
