"""Per-agent transitions, priorities p = (|delta| + eps)^alpha, importance weights, beta."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from panama.training.buffer import (
    BufferConfig,
    make_replay_buffer,
    per_agent_transitions,
    update_priorities,
)


def test_per_agent_flatten_broadcasts_episode_termination(make_batch):
    batch = make_batch(b=3, t=4, n=2)
    items = per_agent_transitions(batch)
    assert items.shape == (3 * 4 * 2,)
    assert items.get(("agents", "observation", "spatial")).shape == (24, 4, 15, 15)
    term = batch.get(("next", "terminated"))  # (3, 4, 1)
    trunc = batch.get(("next", "truncated"))
    expect_term = term.unsqueeze(2).expand(3, 4, 2, 1).reshape(24, 1)
    expect_trunc = trunc.unsqueeze(2).expand(3, 4, 2, 1).reshape(24, 1)
    assert torch.equal(items.get(("next", "agents", "terminated")), expect_term)
    assert torch.equal(items.get(("next", "agents", "truncated")), expect_trunc)
    assert torch.equal(items.get(("next", "agents", "done")), expect_term | expect_trunc)
    # agent j of env-step (b, t) is item (b*T + t)*N + j, with its own action and reward
    assert (
        items.get(("agents", "action"))[(1 * 4 + 2) * 2 + 1]
        == batch.get(("agents", "action"))[1, 2, 1]
    )
    assert torch.equal(
        items.get(("next", "agents", "reward"))[5], batch.get(("next", "agents", "reward"))[0, 2, 1]
    )
    assert set(items.keys()) == {"agents", "next"}  # only what the loss needs


def _filled(n: int, alpha: float = 0.6, beta: float = 0.4, eps: float = 1e-6, make_batch=None):
    cfg = BufferConfig(capacity=n, alpha=alpha, beta_init=beta, priority_eps=eps)
    rb, sched = make_replay_buffer(cfg, batch_size=n)
    rb.extend(per_agent_transitions(make_batch(b=1, t=n // 2, n=2))[:n])
    return rb, sched


def test_update_priorities_takes_sqrt_of_squared_td_error(make_batch):
    alpha, eps = 0.6, 1e-6
    rb, _ = _filled(8, alpha=alpha, eps=eps, make_batch=make_batch)
    sample = rb.sample()
    delta = torch.linspace(0.1, 3.0, 8)
    index = sample.get("index")
    sample.set("td_error", (delta**2).unsqueeze(-1))  # what DQNLoss writes: squared
    update_priorities(rb, sample)
    tree = torch.as_tensor([rb.sampler._sum_tree[int(i)] for i in index])
    # the last write of each index wins (sampling is with replacement)
    last = {int(i): float(d) for i, d in zip(index, delta, strict=True)}
    expected = torch.tensor([(last[int(i)] + eps) ** alpha for i in index])
    torch.testing.assert_close(tree, expected, rtol=1e-5, atol=1e-6)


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
