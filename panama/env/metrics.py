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

from panama import keys
from panama.env.types import EnvState, LinkValues

L = keys.leaf
PRIORITY, ON_GOAL, COLLIDED, PATH_CONFLICT = (
    L(keys.INFO_PRIORITY), L(keys.INFO_ON_GOAL), L(keys.INFO_COLLIDED), L(keys.INFO_PATH_CONFLICT))
SINR_DB, RATE, BLACKOUT = L(keys.INFO_SINR_DB), L(keys.INFO_RATE), L(keys.INFO_BLACKOUT)
LENGTH, SUCCESS, MAKESPAN, SUM_OF_COSTS, ISR, COLLISIONS, PATH_CONFLICTS = (
    L(k) for k in (keys.EP_LENGTH, keys.EP_SUCCESS, keys.EP_MAKESPAN, keys.EP_SUM_OF_COSTS,
                   keys.EP_ISR, keys.EP_COLLISIONS, keys.EP_PATH_CONFLICTS))
MEAN_SINR, MIN_SINR, BLACKOUT_STEPS = L(keys.EP_MEAN_SINR), L(keys.EP_MIN_SINR), L(keys.EP_BLACKOUT)
# leaf dtypes, network off / network-only leaves
_INFO = {PRIORITY: torch.int64, ON_GOAL: torch.bool, COLLIDED: torch.bool,
         PATH_CONFLICT: torch.bool}
_INFO_NET = {SINR_DB: torch.float32, RATE: torch.float32, BLACKOUT: torch.bool}
_EP = {LENGTH: torch.int64, SUCCESS: torch.bool, MAKESPAN: torch.int64,
       SUM_OF_COSTS: torch.int64, ISR: torch.float32, COLLISIONS: torch.int64,
       PATH_CONFLICTS: torch.int64}
_EP_NET = {MEAN_SINR: torch.float32, MIN_SINR: torch.float32, BLACKOUT_STEPS: torch.int64}


def _leaf(shape: tuple[int, ...], dtype: torch.dtype, device: torch.device | str) -> Unbounded:
    if dtype == torch.bool:
        return Categorical(2, shape=shape, dtype=torch.bool, device=device)
    return Unbounded(shape=shape, dtype=dtype, device=device)


def _composite(dtypes: dict[str, torch.dtype], leaf_shape: tuple[int, ...],
               batch_shape: tuple[int, ...], device: torch.device | str) -> Composite:
    return Composite({k: _leaf(leaf_shape, d, device) for k, d in dtypes.items()},
                     shape=batch_shape, device=device)


def info_spec(batch_shape: torch.Size, n: int, network: bool,
              device: torch.device | str) -> Composite:
    """The ("agents", "info") Composite; leaves (*B, N)."""
    lead = (*batch_shape, n)
    return _composite(_INFO | _INFO_NET if network else _INFO, lead, lead, device)


def info_values(state: EnvState, blocked: torch.Tensor, conflict: torch.Tensor,
                link: LinkValues | None) -> dict[str, torch.Tensor]:
    """(B, N) values of every info leaf: the state's ranks and goal flags, the step's blocked
    and path-conflict flags, and (network on) the SINR dB, rate and blackout at the agents'
    cells."""
    out = {PRIORITY: state.rank, ON_GOAL: state.on_goal, COLLIDED: blocked,
           PATH_CONFLICT: conflict}
    if link is not None:
        out.update({SINR_DB: link.sinr_db, RATE: link.rate_bps, BLACKOUT: link.blackout})
    return out


def episode_spec(batch_shape: torch.Size, network: bool, device: torch.device | str) -> Composite:
    """The ("episode",) Composite; leaves (*B, 1)."""
    dtypes = _EP | _EP_NET if network else _EP
    return _composite(dtypes, (*batch_shape, 1), tuple(batch_shape), device)


def episode_values(state: EnvState, network: bool) -> dict[str, torch.Tensor]:
    """(B, 1) values of every episode metric for the current state."""
    t = state.t  # (B,)
    cost = torch.where(state.on_goal, state.arrival, t[:, None])  # (B, N)
    out = {
        LENGTH: t,
        SUCCESS: state.on_goal.all(-1),
        MAKESPAN: t,
        SUM_OF_COSTS: cost.sum(-1),
        ISR: state.on_goal.to(torch.float32).mean(-1),
        COLLISIONS: state.collisions,
        PATH_CONFLICTS: state.path_conflicts,
    }
    if network:
        steps = (t * state.on_goal.shape[-1]).clamp(min=1).to(torch.float64)
        out[MEAN_SINR] = (state.sinr_sum / steps).to(torch.float32)
        out[MIN_SINR] = torch.where(t > 0, state.sinr_min, torch.zeros_like(state.sinr_min))
        out[BLACKOUT_STEPS] = state.blackout_steps
    return {k: v.unsqueeze(-1) for k, v in out.items()}


__all__ = ["episode_spec", "episode_values", "info_spec", "info_values"]
