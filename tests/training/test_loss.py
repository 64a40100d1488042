"""Double-DQN target, importance-weighted Huber loss, soft update, clipping: direct checks."""

from __future__ import annotations

import copy

import pytest
import torch
import torch.nn.functional as F
from tensordict import TensorDict

from panama.models import ObservationShape, QNetConfig, build_qnet, make_qvalue_policy
from panama.training.buffer import per_agent_transitions
from panama.training.loss import (
    AlgoConfig,
    OptimConfig,
    learn_step,
    make_loss,
    make_optimizer,
    make_target_updater,
)

SPATIAL = ("agents", "observation", "spatial")
VECTOR = ("agents", "observation", "vector")


def _setup(double_dqn: bool = True, seed: int = 0):
    torch.manual_seed(seed)
    qnet = build_qnet(
        QNetConfig(conv_channels=[8], conv_strides=[2], vector_hidden=[16], head_hidden=[32]),
        ObservationShape(),
    )
    policy = make_qvalue_policy(qnet)
    loss = make_loss(policy, AlgoConfig(double_dqn=double_dqn))
    # a target network that differs from the online one, so a' and Q_target(a') disagree
    target = copy.deepcopy(qnet)
    with torch.no_grad():
        for p in target.parameters():
            p.add_(0.3 * torch.randn_like(p))
    loss.target_value_network_params.data.update_(
        TensorDict.from_module(make_qvalue_policy(target)).data
    )
    return qnet, target, loss


def _items(make_batch, n: int = 3):
    items = per_agent_transitions(make_batch(b=2, t=5, n=n, seed=1))
    items.set("priority_weight", torch.rand(items.shape[0]) + 0.1)
    m = items.shape[0]
    term = torch.zeros(m, 1, dtype=torch.bool)
    trunc = torch.zeros(m, 1, dtype=torch.bool)
    term[: m // 3] = True  # episode solved: no bootstrap
    trunc[m // 3 : 2 * m // 3] = True  # time limit: bootstraps
    items.set(("next", "agents", "terminated"), term)
    items.set(("next", "agents", "truncated"), trunc)
    items.set(("next", "agents", "done"), term | trunc)
    return items


@pytest.mark.parametrize("double_dqn", [True, False])
def test_td_target_and_weighted_huber_match_direct_computation(make_batch, double_dqn: bool):
    qnet, target, loss = _setup(double_dqn)
    items = _items(make_batch)
    gamma = 0.99
    with torch.no_grad():
        q = qnet(items.get(SPATIAL), items.get(VECTOR))  # (M, 5)
        q_next_online = qnet(items.get(("next", *SPATIAL)), items.get(("next", *VECTOR)))
        q_next_target = target(items.get(("next", *SPATIAL)), items.get(("next", *VECTOR)))
    a = items.get(("agents", "action"))
    pred = q.gather(1, a[:, None]).squeeze(1)
    if double_dqn:  # online net selects a', target net evaluates it
        a_next = q_next_online.argmax(1)
        v_next = q_next_target.gather(1, a_next[:, None]).squeeze(1)
    else:
        v_next = q_next_target.max(1).values
    r = items.get(("next", "agents", "reward")).squeeze(1)
    term = items.get(("next", "agents", "terminated")).squeeze(1).float()
    y = r + gamma * (1.0 - term) * v_next  # truncation (done, not terminated) bootstraps
    w = items.get("priority_weight")
    huber = F.smooth_l1_loss(pred, y, reduction="none", beta=1.0)
    expected = (w * huber).sum() / w.sum()

    out = loss(items)
    torch.testing.assert_close(out["loss"], expected, rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(
        items.get("td_error").squeeze(-1), (pred - y) ** 2, rtol=1e-5, atol=1e-6
    )
    assert items.get(("next", "agents", "truncated")).any()  # the batch exercises truncation
    assert items.get(("next", "agents", "terminated")).any()


def test_double_dqn_requires_different_target_values(make_batch):
    # sanity of the fixture: the perturbed target changes the loss compared to plain DQN
    _, _, ddqn = _setup(True)
    _, _, dqn = _setup(False)
    items = _items(make_batch)
    assert not torch.isclose(ddqn(items.clone())["loss"], dqn(items.clone())["loss"])


def test_learn_step_clips_and_soft_updates(make_batch):
    qnet, _, loss = _setup(True)
    tau = 0.005
    updater = make_target_updater(loss, AlgoConfig(tau=tau))
    opt = make_optimizer(loss.parameters(), OptimConfig(lr=1e-2))
    before_target = loss.target_value_network_params.clone()
    items = _items(make_batch)
    _, grad_norm = learn_step(items, loss, opt, updater, max_grad_norm=1e-3)
    grads = torch.cat([p.grad.flatten() for p in loss.parameters() if p.grad is not None])
    assert grad_norm > 1e-3 and grads.norm() <= 1e-3 * (1 + 1e-4)  # clipped before the step
    online = loss.value_network_params
    expected = before_target.apply(lambda t, o: (1 - tau) * t + tau * o, online)
    for key, value in expected.items(True, True):
        torch.testing.assert_close(loss.target_value_network_params.get(key), value)
    # the optimizer trains the online net only, which is the policy's own module
    assert sum(p.numel() for p in loss.parameters()) == sum(p.numel() for p in qnet.parameters())


def test_configs_validate():
    with pytest.raises(ValueError):
        AlgoConfig(eps_end=0.5, eps_init=0.1)
    with pytest.raises(ValueError):
        OptimConfig(name="sgd")
