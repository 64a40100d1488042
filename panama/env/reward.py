"""Per-agent rewards (docs/env.md table), each term reported separately; owns the reward specs."""

from __future__ import annotations

import numpy as np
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
    ) -> tuple[dict[str, torch.Tensor], torch.Tensor]:
        """All weighted terms and their sum.

        Args:
            first_arrival: (B, N) bool, on the goal now and never before in the episode.
            blocked: (B, N) bool, its move was blocked.
            dist_before, dist_after: (B, N) int distance to the goal at s and s'.
            path_conflict: (B, N) bool.
            sinr_after: (B, N) float normalized SINR at the new cell, or None (network off).

        Returns:
            {name: (B, N) float32} in ``keys.REWARD_TERM_NAMES`` order (views of one tensor),
            and the (B, N) float32 total.
        """
        c = self.cfg
        out = torch.empty(len(keys.REWARD_TERM_NAMES), *blocked.shape, device=blocked.device)
        goal, time, collision, pbrs, conflict, network = out.unbind(0)
        torch.mul(first_arrival, c.goal, out=goal)
        time.fill_(c.time)
        torch.mul(blocked, c.collision, out=collision)
        # γΦ(s') − Φ(s) with Φ = −β·d, i.e. β·(d − γ·d'), in float64 with no fused multiply-add
        # (kernels.bookkeeping computes the same operations, so both backends agree bit for bit)
        d_after = dist_after.to(torch.float64) * c.gamma
        pbrs.copy_((dist_before.to(torch.float64) - d_after) * c.pbrs_beta)
        torch.mul(path_conflict, c.path_conflict, out=conflict)
        if self.network and sinr_after is not None:
            torch.mul(sinr_after, -c.network, out=network).add_(c.network)
        else:
            network.zero_()
        total = goal + time + collision + pbrs + conflict + network  # summed in this order
        return dict(zip(keys.REWARD_TERM_NAMES, out.unbind(0), strict=True)), total

    def weights(self) -> np.ndarray:
        """float64 [goal, time, collision, pbrs_beta, gamma, path_conflict, network] for the
        compiled bookkeeping; the network weight is 0 with the network off."""
        c = self.cfg
        return np.array([c.goal, c.time, c.collision, c.pbrs_beta, c.gamma, c.path_conflict,
                         c.network if self.network else 0.0], dtype=np.float64)

    def zero_terms(self, batch: int, device: torch.device | str) -> dict[str, torch.Tensor]:
        """(B, N) zeros for every term (the reset output)."""
        zeros = torch.zeros(len(keys.REWARD_TERM_NAMES), batch, self.n, device=device)
        return dict(zip(keys.REWARD_TERM_NAMES, zeros.unbind(0), strict=True))


__all__ = ["RewardFn"]
