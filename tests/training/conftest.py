"""Hand-made TensorDicts with the env contract's keys (no env needed) and shared helpers."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict


def make_batch(
    b: int = 3, t: int = 4, n: int = 2, v: int = 15, d: int = 13, seed: int = 0
) -> TensorDict:
    """A collector-like batch [B, T] with agents [B, T, N]: binary channels 0-2, SINR on the
    1/255 grid in channel 3, vectors that float16 represents exactly."""
    g = torch.Generator().manual_seed(seed)

    def obs() -> TensorDict:
        spatial = (torch.rand(b, t, n, 4, v, v, generator=g) < 0.3).float()
        spatial[..., 3, :, :] = torch.randint(0, 256, (b, t, n, v, v), generator=g).float() / 255
        vector = torch.randint(-32, 33, (b, t, n, d), generator=g).float() / 32
        return TensorDict(spatial=spatial, vector=vector, batch_size=(b, t, n))

    terminated = torch.rand(b, t, 1, generator=g) < 0.2
    truncated = (torch.rand(b, t, 1, generator=g) < 0.2) & ~terminated
    flags = torch.zeros(b, t, n, 1, dtype=torch.bool)
    agents = TensorDict(
        observation=obs(), action=torch.randint(0, 5, (b, t, n), generator=g), batch_size=(b, t, n)
    )
    next_agents = TensorDict(
        observation=obs(),
        reward=torch.randn(b, t, n, 1, generator=g),
        done=flags,
        terminated=flags.clone(),
        truncated=flags.clone(),
        batch_size=(b, t, n),
    )
    nxt = TensorDict(
        agents=next_agents,
        terminated=terminated,
        truncated=truncated,
        done=terminated | truncated,
        batch_size=(b, t),
    )
    return TensorDict(agents=agents, next=nxt, batch_size=(b, t))


@pytest.fixture(name="make_batch")
def make_batch_fixture():
    """The :func:`make_batch` factory (tests call it with their own sizes)."""
    return make_batch
