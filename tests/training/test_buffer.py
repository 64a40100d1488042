"""Per-agent transitions, priorities p = (|delta| + eps)^alpha, importance weights, beta."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from panama.training.buffer import BufferConfig, make_replay_buffer, update_priorities
from panama.training.transitions import per_agent_transitions


def _filled(n: int, alpha: float = 0.6, beta: float = 0.4, eps: float = 1e-6, make_batch=None):
    cfg = BufferConfig(capacity=n, alpha=alpha, beta_init=beta, priority_eps=eps)
    rb, sched = make_replay_buffer(cfg, batch_size=n)
    rb.extend(per_agent_transitions(make_batch(b=1, t=n // 2, n=2))[:n])
    return rb, sched


def test_update_priorities_sets_abs_td_plus_expert_bonus(make_batch):
    alpha, eps, bonus = 0.6, 1e-6, 1.0
    rb, _ = _filled(8, alpha=alpha, eps=eps, make_batch=make_batch)
    sample = rb.sample()
    delta = torch.linspace(0.1, 3.0, 8)
    expert = torch.tensor([True, False] * 4).unsqueeze(-1)
    sample.set(("agents", "expert"), expert)
    index = sample.get("index")
    update_priorities(rb, sample, delta, expert_bonus=bonus)
    tree = torch.as_tensor([rb.sampler._sum_tree[int(i)] for i in index])
    # DQfD: p = (|delta| + eps + eps_d * expert) ** alpha; the last write of each index wins
    last = {int(i): float(d) + bonus * float(e) for i, d, e in zip(index, delta, expert, strict=True)}
    expected = torch.tensor([(last[int(i)] + eps) ** alpha for i in index])
    torch.testing.assert_close(tree, expected, rtol=1e-5, atol=1e-6)


def test_protected_demonstrations_are_never_overwritten(make_batch):
    cfg = BufferConfig(capacity=20)
    rb, _ = make_replay_buffer(cfg, batch_size=4)
    demos = per_agent_transitions(make_batch(b=1, t=3, n=2, seed=5), expert=True)  # 6 items
    rb.extend(demos)
    assert rb.writer.protect() == 6
    for seed in range(6):  # 6 x 8 = 48 agent items cycle through the 14 free slots
        rb.extend(per_agent_transitions(make_batch(b=1, t=4, n=2, seed=seed)))
    assert len(rb) == 20
    stored = rb.storage[torch.arange(20)]
    assert stored.get(("agents", "expert"))[:6].all()
    assert not stored.get(("agents", "expert"))[6:].any()
    # the last agent batch wrapped around behind the demonstrations: 6 + (40 % 14 ...) slots
    last = per_agent_transitions(make_batch(b=1, t=4, n=2, seed=5))
    written = 6 + (torch.arange(40, 48) % 14)
    torch.testing.assert_close(
        stored.get(("agents", "action"))[written].long(), last.get(("agents", "action"))
    )
    rb.empty()
    assert rb.writer.protected == 0


def test_importance_weights_and_sampling_match_direct_computation(make_batch):
    alpha, beta, eps = 0.6, 0.4, 1e-6
    rb, _ = _filled(10, alpha=alpha, beta=beta, eps=eps, make_batch=make_batch)
    delta = torch.tensor([0.05, 0.1, 0.2, 0.4, 0.8, 1.0, 1.5, 2.0, 4.0, 8.0])
    rb.update_priority(torch.arange(10), delta)
    p = (delta.double() + eps) ** alpha  # stored priority per item
    prob = p / p.sum()
    expected_w = (p / p.min()) ** (-beta)  # (N P_i)^-beta normalised by its max
    np.random.seed(0)
    counts = torch.zeros(10)
    for _ in range(8):
        sample = rb.sample(500)
        idx = sample.get("index")
        torch.testing.assert_close(
            sample.get("priority_weight").double(), expected_w[idx], rtol=1e-5, atol=1e-6
        )
        counts += torch.bincount(idx, minlength=10)
    freq = counts / counts.sum()
    assert torch.allclose(freq.double(), prob, atol=0.02)


def test_beta_schedule_anneals_to_one_and_restarts_with_new_buffer(make_batch):
    cfg = BufferConfig(capacity=16, beta_init=0.4, beta_end=1.0, beta_anneal_updates=4)
    rb, sched = make_replay_buffer(cfg, batch_size=4)
    values = []
    for _ in range(6):
        sched.step()
        values.append(float(rb.sampler.beta))
    assert values == pytest.approx([0.55, 0.7, 0.85, 1.0, 1.0, 1.0])
    rb2, _ = make_replay_buffer(cfg, batch_size=4)  # next stage: fresh buffer, fresh beta
    assert float(rb2.sampler.beta) == pytest.approx(0.4)
    assert len(rb2) == 0


def test_buffer_config_validates():
    with pytest.raises(ValueError):
        BufferConfig(storage="disk")
    with pytest.raises(ValueError):
        BufferConfig(beta_init=0.9, beta_end=0.5)
