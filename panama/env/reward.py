"""Per-agent rewards (docs/env.md table): the weights, the injectable reward function, the specs.

A reward function maps the step's :class:`~panama.env.types.StepEvents` and the
:class:`RewardWeights` to named per-agent terms and their total. Every step backend reports the
same events, so the env takes any function with this interface (``PanamaEnv(reward_fn=...)``)
and pays identical rewards on every backend. The compiled backend computes :class:`ShapedReward`,
the default, inside its bookkeeping pass (``kernels.bookkeeping``, the same float operations;
tests check both agree bit for bit) and calls any other function as given.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

import torch
from torchrl.data import Composite, Unbounded

from panama import keys
from panama.env.config import RewardConfig
from panama.env.types import StepEvents

RewardTerms = tuple[dict[str, torch.Tensor], torch.Tensor]  # {name: (B, N)}, total (B, N)


class RewardWeights(NamedTuple):
    """The reward weights one step reads, by name (built from a :class:`RewardConfig`).

    ``network`` is 0 with the network off, so a reward function need not know whether it is on;
    ``network_on_goal`` is 1.0 when agents on their goals pay it too, 0.0 when they do not.
    """

    goal: float
    time: float
    collision: float
    pbrs_beta: float
    gamma: float
    path_conflict: float
    network: float
    network_on_goal: float = 1.0

    @classmethod
    def from_config(cls, cfg: RewardConfig, network: bool) -> RewardWeights:
        return cls(goal=float(cfg.goal), time=float(cfg.time), collision=float(cfg.collision),
                   pbrs_beta=float(cfg.pbrs_beta), gamma=float(cfg.gamma),
                   path_conflict=float(cfg.path_conflict),
                   network=float(cfg.network) if network else 0.0,
                   network_on_goal=1.0 if cfg.network_on_goal else 0.0)


class RewardFunction(Protocol):
    """``(events, weights) -> ({name: (B, N) float32}, (B, N) float32 total)``.

    ``term_names`` lists the terms in the order they are returned; the env reports each under
    ``("agents", "reward_terms", name)`` and pays the total as ``("agents", "reward")``.
    """

    term_names: tuple[str, ...]

    def __call__(self, events: StepEvents, weights: RewardWeights) -> RewardTerms: ...


class ShapedReward:
    """The default reward: goal bonus, time cost, collision, PBRS shaping, path conflict and the
    network term (docs/env.md table), each reported separately. Torch ops, so it runs anywhere.
    """

    term_names: tuple[str, ...] = keys.REWARD_TERM_NAMES

    def __call__(self, events: StepEvents, weights: RewardWeights) -> RewardTerms:
        w, blocked = weights, events.blocked
        out = torch.empty(len(self.term_names), *blocked.shape, device=blocked.device)  # (6, B, N)
        goal, time, collision, pbrs, conflict, network = out.unbind(0)
        torch.mul(events.first_arrival, w.goal, out=goal)
        time.fill_(w.time)
        torch.mul(blocked, w.collision, out=collision)
        # γΦ(s') − Φ(s) with Φ = −β·d, i.e. β·(d − γ·d'), in float64 with no fused multiply-add
        # (kernels.bookkeeping computes the same operations, so both backends agree bit for bit)
        d_after = events.dist_after.to(torch.float64) * w.gamma
        pbrs.copy_((events.dist_before.to(torch.float64) - d_after) * w.pbrs_beta)
        torch.mul(events.path_conflict, w.path_conflict, out=conflict)
        if events.sinr_after is not None:
            torch.mul(events.sinr_after, -w.network, out=network).add_(w.network)
            if not w.network_on_goal:
                network.masked_fill_(events.on_goal, 0.0)
        else:
            network.zero_()
        total = goal + time + collision + pbrs + conflict + network  # summed in this order
        return dict(zip(self.term_names, out.unbind(0), strict=True)), total


def reward_spec(batch_shape: torch.Size, n: int, device: torch.device) -> Composite:
    """Composite with ("agents", "reward") (*B, N, 1) float32."""
    lead = (*batch_shape, n)
    leaf = Unbounded(shape=(*lead, 1), dtype=torch.float32, device=device)
    return Composite({keys.AGENTS: Composite({keys.leaf(keys.REWARD): leaf}, shape=lead,
                                             device=device)},
                     shape=batch_shape, device=device)


def terms_spec(term_names: tuple[str, ...], batch_shape: torch.Size, n: int,
               device: torch.device) -> Composite:
    """The ("agents", "reward_terms") Composite: one (*B, N, 1) float32 leaf per term."""
    lead = (*batch_shape, n)
    leaves = {name: Unbounded(shape=(*lead, 1), dtype=torch.float32, device=device)
              for name in term_names}
    return Composite(leaves, shape=lead, device=device)


def zero_terms(term_names: tuple[str, ...], batch: int, n: int,
               device: torch.device) -> dict[str, torch.Tensor]:
    """(B, N) float32 zeros for every term (the reset output)."""
    zeros = torch.zeros(len(term_names), batch, n, device=device)
    return dict(zip(term_names, zeros.unbind(0), strict=True))


__all__ = ["RewardFunction", "RewardTerms", "RewardWeights", "ShapedReward", "reward_spec",
           "terms_spec", "zero_terms"]
