"""Per-agent rewards (design §2 table), each term reported separately; owns the reward specs."""

from __future__ import annotations

import torch
from torchrl.data import Composite, Unbounded

from panama.env import keys
from panama.env.config import RewardConfig


class RewardFn:
    """Weighted reward terms of one step.

    Args:
        cfg: the weights.
        network: whether the network term is active (it is reported as zeros otherwise).
        device: where the specs live.
    """

    def __init__(self, cfg: RewardConfig, num_agents: int, network: bool,
                 device: torch.device | str = "cpu") -> None:
        self.cfg, self.n, self.network, self.device = cfg, num_agents, network, device

    def reward_spec(self, batch_shape: torch.Size) -> Composite:
        """Composite with ("agents", "reward") (*B, N, 1) float32."""
        lead = (*batch_shape, self.n)
        return Composite(
            {keys.AGENTS: Composite(
                reward=Unbounded(shape=(*lead, 1), dtype=torch.float32, device=self.device),
                shape=lead, device=self.device)},
            shape=batch_shape, device=self.device,
        )

    def terms_spec(self, batch_shape: torch.Size) -> Composite:
        """The ("agents", "reward_terms") Composite: one (*B, N, 1) float32 leaf per term."""
        lead = (*batch_shape, self.n)
        leaves = {name: Unbounded(shape=(*lead, 1), dtype=torch.float32, device=self.device)
                  for name in keys.REWARD_TERM_NAMES}
        return Composite(leaves, shape=lead, device=self.device)

    def terms(
        self,
        *,
        first_arrival: torch.Tensor,
        blocked: torch.Tensor,
        dist_before: torch.Tensor,
        dist_after: torch.Tensor,
        path_conflict: torch.Tensor,
        sinr_after: torch.Tensor | None,
    ) -> dict[str, torch.Tensor]:
        """All weighted terms, each (B, N) float32.

        Args:
            first_arrival: (B, N) bool, on the goal now and never before in the episode.
            blocked: (B, N) bool, its move was blocked.
            dist_before, dist_after: (B, N) int distance to the goal at s and s'.
            path_conflict: (B, N) bool.
            sinr_after: (B, N) float normalized SINR at the new cell, or None (network off).
        """
        c = self.cfg
        f32 = torch.float32
        d0, d1 = dist_before.to(f32), dist_after.to(f32)
        terms = {
            keys.TERM_GOAL: first_arrival.to(f32) * c.goal,
            keys.TERM_TIME: torch.full_like(d0, c.time),
            keys.TERM_COLLISION: blocked.to(f32) * c.collision,
            # γΦ(s') − Φ(s) with Φ = −β·d
            keys.TERM_PBRS: c.pbrs_beta * (d0 - c.gamma * d1),
            keys.TERM_PATH_CONFLICT: path_conflict.to(f32) * c.path_conflict,
        }
        if self.network and sinr_after is not None:
            terms[keys.TERM_NETWORK] = (1.0 - sinr_after.to(f32)) * c.network
        else:
            terms[keys.TERM_NETWORK] = torch.zeros_like(d0)
        return terms

    def zero_terms(self, batch: int, device: torch.device | str) -> dict[str, torch.Tensor]:
        """(B, N) zeros for every term (the reset output)."""
        return {name: torch.zeros(batch, self.n, device=device)
                for name in keys.REWARD_TERM_NAMES}


__all__ = ["RewardFn"]
