"""The env's data types for B envs of N agents (flat cells are ``row * W + col``): the state a
step backend advances, the per-agent events of one step that the reward function reads, the link
values at the agents' cells, and what a backend hands back to the env."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import NamedTuple

import torch


@dataclass
class EnvState:
    """Everything the transition reads; tensors are replaced, never written in place, once they
    may have been handed out in a TensorDict (a rollout keeps references to them).

    Attributes:
        cell: (B, N) int64 agents' flat cells.
        goal: (B, N) int64 goals' flat cells.
        map_id: (B,) int64 index into the map pool.
        free: (B, H*W) bool passable cells of each env's map.
        paths: (B, N, H*W, 1 + K) int16/int32 path table of each agent's goal: per cell, the
            BFS distance and the next K planned cells (see fields.py).
        tiebreak: (B, N) int64 per-episode random permutation (smaller = wins ties).
        rank: (B, N) int64 priority of the current state, 0 = highest.
        plan: (B, N, K) int64 next K = max(k, m) planned cells.
        d: (B, N) int64 distance to goal now.
        on_goal: (B, N) bool.
        reached: (B, N) bool reached the goal at least once this episode.
        arrival: (B, N) int64 step of the latest arrival on the goal (0 if started there).
        t: (B,) int64 steps taken this episode.
        collisions: (B,) int64 blocked agent-steps so far.
        path_conflicts: (B,) int64 path-conflict agent-steps so far.
        sinr_sum: (B,) float64 sum of SINR dB over agent-steps (network on).
        sinr_min: (B,) float32 minimum SINR dB so far (+inf before the first step).
        blackout_steps: (B,) int64 agent-steps in blackout.
    """

    cell: torch.Tensor
    goal: torch.Tensor
    map_id: torch.Tensor
    free: torch.Tensor
    paths: torch.Tensor
    tiebreak: torch.Tensor
    rank: torch.Tensor
    plan: torch.Tensor
    d: torch.Tensor
    on_goal: torch.Tensor
    reached: torch.Tensor
    arrival: torch.Tensor
    t: torch.Tensor
    collisions: torch.Tensor
    path_conflicts: torch.Tensor
    sinr_sum: torch.Tensor
    sinr_min: torch.Tensor
    blackout_steps: torch.Tensor

    @classmethod
    def empty(cls, batch: int, num_agents: int, cells: int, plan_len: int,
              device: torch.device | str, table_dtype: torch.dtype = torch.int32) -> EnvState:
        """Zero-filled state (every env must be reset before use)."""
        b, n = batch, num_agents

        def z(*shape: int, dtype: torch.dtype = torch.int64) -> torch.Tensor:
            return torch.zeros(shape, dtype=dtype, device=device)

        return cls(
            cell=z(b, n), goal=z(b, n), map_id=z(b), free=z(b, cells, dtype=torch.bool),
            paths=z(b, n, cells, 1 + plan_len, dtype=table_dtype), tiebreak=z(b, n),
            rank=z(b, n), plan=z(b, n, plan_len), d=z(b, n), on_goal=z(b, n, dtype=torch.bool),
            reached=z(b, n, dtype=torch.bool), arrival=z(b, n), t=z(b), collisions=z(b),
            path_conflicts=z(b), sinr_sum=z(b, dtype=torch.float64),
            sinr_min=torch.full((b,), float("inf"), device=device), blackout_steps=z(b),
        )

    def assign_rows(self, rows: torch.Tensor, **values: torch.Tensor) -> None:
        """Out-of-place ``field[rows] = value`` (the old tensor may live in a TensorDict).

        The large per-agent tables (free, paths) never leave the env and are written in place.
        """
        for name, value in values.items():
            old = getattr(self, name)
            if name in ("free", "paths"):
                old[rows] = value.to(old.dtype)
                continue
            new = old.clone()
            new[rows] = value.to(old.dtype)
            setattr(self, name, new)

    def field_names(self) -> tuple[str, ...]:
        return tuple(f.name for f in fields(self))


class StepEvents(NamedTuple):
    """What happened to every agent in one step: the reward function's whole input.

    Every step backend reports the same events (bit for bit), so one reward function serves
    them all and can be replaced without touching a backend.

    Attributes:
        first_arrival: (B, N) bool, on its goal now and never before in the episode.
        on_goal: (B, N) bool, on its goal after the step.
        blocked: (B, N) bool, it tried to move (action != stay) but stayed.
        path_conflict: (B, N) bool, it ended on a cell of a higher-priority agent's path that
            was communicated to it (its intentions channel before the move).
        dist_before, dist_after: (B, N) int64 distance to its goal before and after the step.
        sinr_after: (B, N) float32 normalized SINR in [0, 1] at its new cell (the exposed map),
            or None with the network off.
    """

    first_arrival: torch.Tensor
    on_goal: torch.Tensor
    blocked: torch.Tensor
    path_conflict: torch.Tensor
    dist_before: torch.Tensor
    dist_after: torch.Tensor
    sinr_after: torch.Tensor | None = None


class LinkValues(NamedTuple):
    """D-Net's link quantities at the agents' cells, by name, so the backends, the env's link
    statistics and the info leaves agree without an order. ``network.LinkTables`` holds the same
    fields for every cell of the pool maps, and ``network.link_values`` reads them here.

    Attributes:
        exposed: (B, N) float32 normalized SINR in [0, 1] (what the observation and reward see).
        sinr_db: (B, N) float32 SINR in dB.
        rate_bps: (B, N) float32 achievable rate.
        blackout: (B, N) bool, SINR below the blackout threshold.
    """

    exposed: torch.Tensor
    sinr_db: torch.Tensor
    rate_bps: torch.Tensor
    blackout: torch.Tensor


class StepResult(NamedTuple):
    """One step as a backend reports it to the env.

    Attributes:
        events: what happened to every agent (the reward function's input).
        terms: {name: (B, N) float32} the reward function's terms, in its ``term_names`` order.
        total: (B, N) float32 reward.
        link: the link values at the new cells (network on), else None; see
            ``network.link_values``.
    """

    events: StepEvents
    terms: dict[str, torch.Tensor]
    total: torch.Tensor
    link: LinkValues | None


__all__ = ["EnvState", "LinkValues", "StepEvents", "StepResult"]
