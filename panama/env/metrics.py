"""Per-agent step info and per-episode metrics (specs and values), carried in the TensorDict.

Episode metrics are running values under ("episode", ...), (*B, 1) each: read them at the step
where ``done`` is True. Definitions (MAPF usage, POGEMA vocabulary):
  length: steps taken; success: all agents on their goals at once (= terminated);
  makespan: steps until success (= length; max_steps when truncated);
  sum_of_costs: sum over agents of the step after which the agent stays on its goal
  (its latest arrival), the episode length for agents not on their goal;
  isr: share of agents on their goal; collisions / path_conflicts: agent-steps with a blocked
  move / a path conflict; network on: mean and minimum SINR (dB) over agent-steps (the cells
  after each step) and blackout agent-steps (SINR < κ).
"""

from __future__ import annotations

import torch
from torchrl.data import Categorical, Composite, Unbounded

from panama.env.types import EnvState


def _leaf(shape: tuple[int, ...], dtype: torch.dtype, device: torch.device | str) -> Unbounded:
    if dtype == torch.bool:
        return Categorical(2, shape=shape, dtype=torch.bool, device=device)
    return Unbounded(shape=shape, dtype=dtype, device=device)


def info_spec(batch_shape: torch.Size, n: int, network: bool,
              device: torch.device | str) -> Composite:
    """The ("agents", "info") Composite; leaves (*B, N)."""
    lead = (*batch_shape, n)
    leaves = {
        "priority": _leaf(lead, torch.int64, device),
        "on_goal": _leaf(lead, torch.bool, device),
        "collided": _leaf(lead, torch.bool, device),
        "path_conflict": _leaf(lead, torch.bool, device),
    }
    if network:
        leaves.update(sinr_db=_leaf(lead, torch.float32, device),
                      rate_bps=_leaf(lead, torch.float32, device),
                      blackout=_leaf(lead, torch.bool, device))
    return Composite(leaves, shape=lead, device=device)


def episode_spec(batch_shape: torch.Size, network: bool, device: torch.device | str) -> Composite:
    """The ("episode",) Composite; leaves (*B, 1)."""
    shape = (*batch_shape, 1)
    leaves = {
        "length": _leaf(shape, torch.int64, device),
        "success": _leaf(shape, torch.bool, device),
        "makespan": _leaf(shape, torch.int64, device),
        "sum_of_costs": _leaf(shape, torch.int64, device),
        "isr": _leaf(shape, torch.float32, device),
        "collisions": _leaf(shape, torch.int64, device),
        "path_conflicts": _leaf(shape, torch.int64, device),
    }
    if network:
        leaves.update(mean_sinr_db=_leaf(shape, torch.float32, device),
                      min_sinr_db=_leaf(shape, torch.float32, device),
                      blackout_agent_steps=_leaf(shape, torch.int64, device))
    return Composite(leaves, shape=batch_shape, device=device)


def episode_values(state: EnvState, network: bool) -> dict[str, torch.Tensor]:
    """(B, 1) values of every episode metric for the current state."""
    t = state.t  # (B,)
    success = state.on_goal.all(-1)
    cost = torch.where(state.on_goal, state.arrival, t[:, None])  # (B, N)
    out = {
        "length": t,
        "success": success,
        "makespan": t,
        "sum_of_costs": cost.sum(-1),
        "isr": state.on_goal.to(torch.float32).mean(-1),
        "collisions": state.collisions,
        "path_conflicts": state.path_conflicts,
    }
    if network:
        steps = (t * state.on_goal.shape[-1]).clamp(min=1).to(torch.float64)
        out["mean_sinr_db"] = (state.sinr_sum / steps).to(torch.float32)
        out["min_sinr_db"] = torch.where(t > 0, state.sinr_min, torch.zeros_like(state.sinr_min))
        out["blackout_agent_steps"] = state.blackout_steps
    return {k: v.unsqueeze(-1) for k, v in out.items()}


__all__ = ["episode_spec", "episode_values", "info_spec"]
