"""Seeds of an env: an int reproduces exactly, ``None`` draws fresh OS entropy.

Both conventions the env lives under say the same thing: Gymnasium's ``reset(seed=None)`` seeds
from entropy the first time, and TorchRL's batched envs (``SerialEnv``, ``ParallelEnv``) build
workers from one factory and expect unseeded copies to differ, and ``set_seed(s)`` to hand each
worker its own seed (``s``, then TorchRL's ``seed_generator`` chain). A fixed default seed made
every copy play the same maps, starts and goals.
"""

from __future__ import annotations

import numpy as np

# Seeds drawn from entropy stay below 2**32, the range TorchRL's seed chain and torch's
# ``manual_seed`` use, so a drawn seed can be passed to either unchanged.
SEED_BOUND = 2**32


def fresh_seed() -> int:
    """A seed drawn from OS entropy, in ``[0, 2**32)``."""
    return int(np.random.SeedSequence().generate_state(1, np.uint32)[0])


def resolve_seed(seed: int | None) -> int:
    """``seed`` as a non-negative int, or a fresh one when it is None."""
    if seed is None:
        return fresh_seed()
    if isinstance(seed, bool) or int(seed) != seed or seed < 0:
        raise ValueError(f"seed must be a non-negative int or None, got {seed!r}")
    return int(seed)


__all__ = ["SEED_BOUND", "fresh_seed", "resolve_seed"]
