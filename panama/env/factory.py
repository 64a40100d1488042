"""Picklable env factory for collectors (``functools.partial(make_env, cfg, batch_size=[8])``)."""

from __future__ import annotations

from collections.abc import Sequence

import torch

from panama.env.config import EnvConfig
from panama.env.env import PanamaEnv


def make_env(cfg: EnvConfig | None = None, batch_size: Sequence[int] = (),
             device: torch.device | str = "cpu", seed: int | None = None,
             backend: str = "auto") -> PanamaEnv:
    """Build a :class:`PanamaEnv`; a top-level function, so it pickles by reference.

    Args:
        cfg: the env config (default ``EnvConfig()``).
        batch_size: () or (B,).
        device: torch device.
        seed: pool / episode seed (default ``cfg.seed``).
        backend: "auto", "torch" or "compiled" (see :class:`PanamaEnv`).
    """
    return PanamaEnv(cfg, batch_size=batch_size, device=device, seed=seed, backend=backend)


__all__ = ["make_env"]
