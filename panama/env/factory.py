"""Picklable env factory for collectors (``functools.partial(make_env, cfg, batch_size=[8])``)."""

from __future__ import annotations

from collections.abc import Sequence

import torch

from panama.env.config import EnvConfig
from panama.env.env import PanamaEnv
from panama.env.reward import RewardFunction


def make_env(cfg: EnvConfig | None = None, batch_size: Sequence[int] = (),
             device: torch.device | str = "cpu", seed: int | None = None,
             backend: str = "auto", reward_fn: RewardFunction | None = None,
             action_encoding: str = "index") -> PanamaEnv:
    """Build a :class:`PanamaEnv`; a top-level function, so it pickles by reference.

    Args:
        cfg: the env config (default ``EnvConfig()``).
        batch_size: () or (B,).
        device: torch device.
        seed: pool / episode seed (default ``cfg.seed``; None in both: fresh entropy).
        backend: "auto", "torch" or "compiled" (see :class:`PanamaEnv`).
        reward_fn: the reward function (default ``ShapedReward()``); a top-level class
            instance, so that the factory still pickles.
        action_encoding: "index" or "one_hot" (see :class:`PanamaEnv`).
    """
    return PanamaEnv(cfg, batch_size=batch_size, device=device, seed=seed, backend=backend,
                     reward_fn=reward_fn, action_encoding=action_encoding)


__all__ = ["make_env"]
