"""Collector batches -> per-agent n-step transitions, the items the replay buffer stores.

Every agent's step is one transition (parameter sharing): a batch ``[*B, T]`` with agents
``[*B, T, N]`` becomes ``[B*T*N]`` items with the same nested keys. With ``n_step = n`` the item
of step t carries the discounted return of the next k <= n rewards,
G = r_t + gamma r_{t+1} + ... + gamma^{k-1} r_{t+k-1}, the observation k steps later and the
bootstrap discount gamma^k (``("next", "agents", "discount")``), so the loss forms
y = G + gamma^k (1 - terminated) max_a' Q'(s_{t+k}, a'). k is shorter than n when the episode
ends first (terminated: no bootstrap; truncated by the time limit: bootstrap from the last
observation) or when the batch ends first (the truncated window is still an exact k-step target,
since every env row of a batch is one contiguous stretch of experience). n = 1 is TD(0).

Termination is the episode's (all agents on their goals), broadcast to every agent; time-limit
truncation bootstraps (terminated stays False); post-arrival transitions are kept: agents on
their goal must learn to step aside.

Optional per-step keys of the batch: ``"mask"`` ``(*B, T)`` bool marks the steps that exist
(padded demonstration batches; a masked-out step is never part of a return, because every valid
episode ends with done before its padding starts), and ``expert=True`` marks every item as a
demonstration (``("agents", "expert")``), which the DQfD loss and priorities read.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase

from panama import keys as K
from panama.keys import DISCOUNT, EXPERT, MASK

L = K.leaf


def _shift(x: torch.Tensor, j: int, fill: float | bool) -> torch.Tensor:
    """``x[:, t + j]`` for every t of a (B, T, ...) tensor, ``fill`` past the end."""
    if j == 0:
        return x
    out = torch.full_like(x, fill)
    out[:, :-j] = x[:, j:]
    return out


def n_step_returns(
    reward: torch.Tensor, done: torch.Tensor, n: int, gamma: float
) -> tuple[torch.Tensor, torch.Tensor]:
    """Discounted k-step returns and step counts, k = min(n, steps to the end of episode/batch).

    Args:
        reward: (B, T, N, 1) float32 per-agent rewards of step t (received on arriving at t+1).
        done: (B, T) bool, the episode ended with step t (terminated or truncated).
        n: steps of lookahead (>= 1).
        gamma: discount.

    Returns:
        returns (B, T, N, 1) float32 and k (B, T) int64 in [1, n].
    """
    if n < 1:
        raise ValueError(f"n_step must be >= 1, got {n}")
    b, t = done.shape
    ret = torch.zeros_like(reward, dtype=torch.float64)
    k = torch.zeros(b, t, dtype=torch.int64)
    alive = torch.ones(b, t, dtype=torch.bool)  # the window of step t still extends
    for j in range(n):
        step_ok = alive & _shift(torch.ones(b, t, dtype=torch.bool), j, False)
        r = _shift(reward, j, 0.0).to(torch.float64)
        ret += (gamma**j) * step_ok[..., None, None] * r
        k += step_ok
        alive = step_ok & ~_shift(done, j, True)
    return ret.to(reward.dtype), k


def per_agent_transitions(
    batch: TensorDictBase, n_step: int = 1, gamma: float = 0.99, expert: bool = False
) -> TensorDict:
    """Collector batch ``[*B, T]`` -> per-agent n-step transitions ``[M]`` (keys under ``agents``).

    Keeps only what the loss reads: observation and action at t (and the expert flag); the
    observation k steps later, the k-step return as ``reward``, the done flags of the last step
    of the window and the bootstrap discount gamma^k at ``next``. The episode's root
    ``terminated``/``truncated`` (``[..., 1]``) are broadcast to every agent, overriding whatever
    per-agent flags the env reports. Steps whose ``"mask"`` is False are dropped.
    """
    if batch.batch_dims == 1:  # a single env row of T steps
        batch = batch.unsqueeze(0)
    flat = batch.reshape(-1, batch.shape[-1])  # (B, T)
    b, t = flat.shape
    agents = flat.get(K.AGENTS)  # (B, T, N)
    nxt = flat.get((K.NEXT, K.AGENTS))
    n = agents.batch_size[-1]
    terminated = flat.get((K.NEXT, K.TERMINATED)).reshape(b, t)  # (B, T) bool
    truncated = flat.get((K.NEXT, K.TRUNCATED)).reshape(b, t)
    done = terminated | truncated
    returns, k = n_step_returns(nxt.get(L(K.REWARD)), done, n_step, gamma)
    last = torch.arange(t).expand(b, t) + k - 1  # (B, T) index of the window's last step
    rows = torch.arange(b)[:, None].expand(b, t)
    end_obs = nxt.get(L(K.OBSERVATION))[rows, last]  # (B, T, N, ...)
    end_term = terminated[rows, last][..., None, None].expand(b, t, n, 1)  # (B, T, N, 1)
    end_trunc = truncated[rows, last][..., None, None].expand(b, t, n, 1)
    discount = (gamma ** k.to(torch.float64)).to(torch.float32)[..., None, None]
    now = TensorDict(
        {L(K.OBSERVATION): agents.get(L(K.OBSERVATION)), L(K.ACTION): agents.get(L(K.ACTION)),
         L(EXPERT): torch.full((b, t, n, 1), expert, dtype=torch.bool)},
        batch_size=(b, t, n),
    )
    later = TensorDict(
        {L(K.OBSERVATION): end_obs,
         L(K.REWARD): returns,
         K.TERMINATED: end_term.clone(),
         K.TRUNCATED: end_trunc.clone(),
         K.DONE: end_term | end_trunc,
         L(DISCOUNT): discount.expand(b, t, n, 1).clone()},
        batch_size=(b, t, n),
    )
    out = TensorDict(
        {K.AGENTS: now, K.NEXT: TensorDict({K.AGENTS: later}, batch_size=(b, t, n))},
        batch_size=(b, t, n),
    )
    if MASK in flat:
        return out[flat.get(MASK).reshape(b, t)].reshape(-1)  # (M,) valid steps only
    return out.reshape(-1)


__all__ = ["DISCOUNT", "EXPERT", "MASK", "n_step_returns", "per_agent_transitions"]
