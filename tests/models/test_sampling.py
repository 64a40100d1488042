"""Sampled actions: softmax(Q / T) draws, seeded, and greedy in the cold limit."""

from __future__ import annotations

import math

import pytest
import torch

from panama import keys
from panama.models.sampling import SampledPolicy, sample_actions


def test_draws_follow_softmax_of_q_over_temperature():
    # Q = (0, ln 3, -inf...) at T = 1: actions 0 and 1 with p = 1/4, 3/4, never 2..4
    q = torch.tensor([0.0, math.log(3.0), -1e9, -1e9, -1e9]).expand(40_000, 5)
    a = sample_actions(q, 1.0, torch.Generator().manual_seed(0))
    counts = torch.bincount(a, minlength=5)
    assert counts[2:].sum() == 0
    assert abs(counts[1].item() / 40_000 - 0.75) < 0.01  # 6 standard errors
    # T = 2 flattens the same values: p1 = sqrt(3) / (1 + sqrt(3)) = 0.634
    a2 = sample_actions(q, 2.0, torch.Generator().manual_seed(0))
    assert abs((a2 == 1).double().mean().item() - math.sqrt(3) / (1 + math.sqrt(3))) < 0.01


def test_cold_temperature_is_the_argmax_and_shape_is_kept():
    q = torch.randn(3, 7, 5, generator=torch.Generator().manual_seed(2))
    a = sample_actions(q, 1e-4, torch.Generator().manual_seed(0))
    assert a.shape == (3, 7) and a.dtype == torch.int64
    assert torch.equal(a, q.argmax(-1))


def test_sampled_policy_is_seeded_and_replaces_the_greedy_action():
    def qpolicy(td):
        td.set(keys.ACTION_VALUE, torch.zeros(2, 4, 5))  # flat: every action equally likely
        td.set(keys.ACTION, torch.zeros(2, 4, dtype=torch.int64))
        return td

    from tensordict import TensorDict

    def run(seed: int) -> torch.Tensor:
        pol = SampledPolicy(qpolicy, 1.0, seed=seed)
        return torch.stack([pol(TensorDict({}, [])).get(keys.ACTION) for _ in range(20)])

    assert torch.equal(run(3), run(3))
    assert not torch.equal(run(3), run(4))
    assert len(torch.unique(run(3))) == 5  # flat Q: every action is drawn
    with pytest.raises(ValueError, match="temperature"):
        SampledPolicy(qpolicy, 0.0)
