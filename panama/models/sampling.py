"""Acting by sampling: each agent draws its action from softmax(Q / temperature).

A greedy (argmax) policy is deterministic given its observation, so two agents that block each
other see the same thing every step and stay blocked for the rest of the episode. A policy
fitted as a classifier of the expert's actions (``python -m panama.imitate``: its Q-values are
the logits of a cross-entropy fit) has a calibrated action distribution; drawing from it lets
blocked agents try their second choice now and then, as the field's imitation-learned solvers
act (MAPF-GPT samples its tokens). No agent looks at another's draw: this is still the raw,
decentralized policy, with no shield or planner. The evaluation's default temperature
(``panama.evaluation.types.SAMPLE_TEMPERATURE``) was chosen on held-out generated instances
(docs/deployment.md).
"""

from __future__ import annotations

from typing import Any

import torch
from torch import nn

from panama import keys


class SampledPolicy(nn.Module):
    """Wraps a Q-value policy (observations -> ``("agents", "action_value")``); overwrites its
    greedy ``("agents", "action")`` with a draw from softmax(Q / temperature).

    A module, so whatever takes a policy module takes it too (its parameters are the wrapped
    policy's; the temperature is a buffer, so a digest of the state dict tells it apart).

    Args:
        policy: a TensorDict module writing ``keys.ACTION_VALUE`` (``make_qvalue_policy``).
        temperature: > 0; small values approach the greedy policy, large ones uniform.
        seed: the draws' generator seed (the same seed replays the same episode).
    """

    def __init__(self, policy: Any, temperature: float, seed: int = 0) -> None:
        if not temperature > 0:
            raise ValueError(f"temperature must be > 0, got {temperature}")
        super().__init__()
        self.policy, self.temperature = policy, float(temperature)
        self.register_buffer("sample_temperature", torch.tensor(self.temperature))
        self.generator = torch.Generator().manual_seed(int(seed))

    def forward(self, td: Any) -> Any:
        td = self.policy(td)
        q = td.get(keys.ACTION_VALUE)  # (*B, N, A)
        td.set(keys.ACTION, sample_actions(q, self.temperature, self.generator))
        return td


def sample_actions(q: torch.Tensor, temperature: float,
                   generator: torch.Generator | None = None) -> torch.Tensor:
    """(*L, A) Q-values -> (*L,) int64 actions drawn from softmax(q / temperature), on q's
    device (drawn on CPU: one generator replays the same draws on any device)."""
    probs = torch.softmax(q.detach().to("cpu", torch.float32) / temperature, -1)
    flat = probs.reshape(-1, probs.shape[-1])
    actions = torch.multinomial(flat, 1, generator=generator).reshape(probs.shape[:-1])
    return actions.to(q.device)


__all__ = ["SampledPolicy", "sample_actions"]
