"""Dynamic priorities (see docs/env.md): recomputed every step from the distances to the goals."""

from __future__ import annotations

import torch

ON_GOAL_OFFSET = 1 << 50  # larger than any distance * N + tie-break


def priority_ranks(
    dist: torch.Tensor, on_goal: torch.Tensor, tiebreak: torch.Tensor
) -> torch.Tensor:
    """Rank agents by priority; rank 0 is the highest.

    Smaller distance-to-goal = higher priority; ties go to the smaller tie-break value (a random
    permutation drawn at reset); agents standing on their goal drop below everyone else (and are
    ordered among themselves by the tie-break).

    Args:
        dist: (..., N) int distance of each agent to its goal.
        on_goal: (..., N) bool.
        tiebreak: (..., N) int64, a permutation of 0..N-1 along the last dim.

    Returns:
        (..., N) int64 ranks, a permutation of 0..N-1 along the last dim.
    """
    n = dist.shape[-1]
    key = dist.to(torch.int64) * n + tiebreak
    key = torch.where(on_goal, key + ON_GOAL_OFFSET, key)
    order = torch.argsort(key, dim=-1)  # (..., N) agent ids from highest to lowest priority
    ranks = torch.arange(n, device=dist.device).expand_as(order)
    return torch.empty_like(order).scatter_(-1, order, ranks)


__all__ = ["priority_ranks"]
