"""n-step Double-DQN target, weighted Huber, DQfD margin, soft update, clipping: direct checks."""

from __future__ import annotations

import copy

import pytest
import torch
import torch.nn.functional as F
from tensordict import TensorDict

from panama.models import ObservationShape, QNetConfig, build_qnet, make_qvalue_policy
from panama.training.loss import (
    AlgoConfig,
    OptimConfig,
    QLoss,
    large_margin_loss,
    learn_step,
    make_optimizer,
    torchrl_dqn_loss,
)
from panama.training.transitions import per_agent_transitions

SPATIAL = ("agents", "observation", "spatial")
VECTOR = ("agents", "observation", "vector")
SMALL = QNetConfig(conv_channels=[8], conv_strides=[2], vector_hidden=[16], head_hidden=[32])


def _setup(double_dqn: bool = True, seed: int = 0, **kw) -> tuple[torch.nn.Module, QLoss]:
    """Plain (Double) DQN targets: advantage learning off, checked on its own below."""
    torch.manual_seed(seed)
    qnet = build_qnet(SMALL, ObservationShape())
    loss = QLoss(qnet, AlgoConfig(double_dqn=double_dqn, precision="fp32", advantage_alpha=0.0), **kw)
    # a target network that differs from the online one, so a' and Q_target(a') disagree
    with torch.no_grad():
        for p in loss.target.parameters():
            p.add_(0.3 * torch.randn_like(p))
    return qnet, loss


def _items(make_batch, n: int = 3, n_step: int = 1, expert: bool = False):
    items = per_agent_transitions(make_batch(b=2, t=5, n=n, seed=1), n_step, 0.99, expert)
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


def _direct(qnet, target, items, double_dqn: bool):
    """The target and weighted Huber loss written out by hand."""
    with torch.no_grad():
        q = qnet(items.get(SPATIAL), items.get(VECTOR))  # (M, 5)
        q_next_online = qnet(items.get(("next", *SPATIAL)), items.get(("next", *VECTOR)))
        q_next_target = target(items.get(("next", *SPATIAL)), items.get(("next", *VECTOR)))
    a = items.get(("agents", "action"))
    pred = q.gather(1, a[:, None]).squeeze(1)
    if double_dqn:  # online net selects a', target net evaluates it
        v_next = q_next_target.gather(1, q_next_online.argmax(1)[:, None]).squeeze(1)
    else:
        v_next = q_next_target.max(1).values
    r = items.get(("next", "agents", "reward")).squeeze(1)
    disc = items.get(("next", "agents", "discount")).squeeze(1)
    term = items.get(("next", "agents", "terminated")).squeeze(1).float()
    y = r + disc * (1.0 - term) * v_next  # truncation (done, not terminated) bootstraps
    w = items.get("priority_weight")
    huber = F.smooth_l1_loss(pred, y, reduction="none", beta=1.0)
    return q, pred, y, (w * huber).sum() / w.sum()


@pytest.mark.parametrize("double_dqn", [True, False])
@pytest.mark.parametrize("n_step", [1, 3])
def test_td_target_and_weighted_huber_match_direct_computation(make_batch, double_dqn, n_step):
    qnet, loss = _setup(double_dqn)
    items = _items(make_batch, n_step=n_step)
    _, pred, y, expected = _direct(qnet, loss.target, items, double_dqn)
    value, abs_td, parts = loss(items)
    torch.testing.assert_close(value, expected, rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(abs_td, (pred - y).abs(), rtol=1e-5, atol=1e-6)
    assert parts["margin"] == 0.0
    assert items.get(("next", "agents", "truncated")).any()  # the batch exercises truncation
    assert items.get(("next", "agents", "terminated")).any()


def test_advantage_learning_target_matches_direct_computation(make_batch):
    torch.manual_seed(0)
    qnet = build_qnet(SMALL, ObservationShape())
    loss = QLoss(qnet, AlgoConfig(precision="fp32", advantage_alpha=0.9))
    with torch.no_grad():
        for p in loss.target.parameters():
            p.add_(0.3 * torch.randn_like(p))
    items = _items(make_batch, n_step=3)
    _, pred, y, _ = _direct(qnet, loss.target, items, double_dqn=True)
    with torch.no_grad():
        q_here = loss.target(items.get(SPATIAL), items.get(VECTOR))  # target net at s
    a = items.get(("agents", "action"))
    gap = q_here.max(1).values - q_here.gather(1, a[:, None]).squeeze(1)
    assert (gap >= 0).all() and (gap > 0).any()
    _, abs_td, _ = loss(items)
    torch.testing.assert_close(abs_td, (pred - (y - 0.9 * gap)).abs(), rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("double_dqn", [True, False])
def test_one_step_equals_torchrl_dqn_loss(make_batch, double_dqn: bool):
    """At n = 1 without demonstrations QLoss is TorchRL's DQNLoss (TD(0), weighted Huber)."""
    qnet, loss = _setup(double_dqn)
    items = _items(make_batch, n_step=1)
    reference = torchrl_dqn_loss(
        make_qvalue_policy(copy.deepcopy(qnet)), AlgoConfig(double_dqn=double_dqn)
    )
    target_policy = make_qvalue_policy(loss.target)
    reference.target_value_network_params.data.update_(
        TensorDict.from_module(target_policy).data
    )
    expected = reference(items.clone())["loss"]
    value, _, _ = loss(items)
    torch.testing.assert_close(value, expected, rtol=1e-5, atol=1e-6)


def test_large_margin_loss_matches_definition():
    q = torch.tensor([[1.0, 0.5, 0.0, 0.2, 0.1], [0.0, 2.0, 0.0, 0.0, 0.0], [0.3, 0.3, 0.3, 0.3, 0.3]])
    a_e = torch.tensor([0, 1, 2])
    out = large_margin_loss(q, a_e, margin=0.8)
    # row 0: max(1.0, 0.5+0.8, 0.8, 1.0, 0.9) - 1.0 = 0.3; row 1: gap 2 >= 0.8 -> 0;
    # row 2: all equal -> the margin itself
    torch.testing.assert_close(out, torch.tensor([0.3, 0.0, 0.8]))


def test_margin_term_acts_on_expert_items_only(make_batch):
    qnet, loss = _setup(True, margin=0.8, margin_weight=0.5)
    items = _items(make_batch, n_step=1, expert=True)
    expert = torch.zeros(items.shape[0], 1, dtype=torch.bool)
    expert[::2] = True
    items.set(("agents", "expert"), expert)
    q, _, _, td_expected = _direct(qnet, loss.target, items, True)
    w = items.get("priority_weight") * expert.squeeze(1).float()
    j_e = large_margin_loss(q, items.get(("agents", "action")), 0.8)
    margin_expected = (w * j_e).sum() / w.sum()
    value, _, parts = loss(items)
    torch.testing.assert_close(value, td_expected + 0.5 * margin_expected, rtol=1e-5, atol=1e-6)
    assert parts["margin"] == pytest.approx(float(margin_expected), rel=1e-5)
    items.set(("agents", "expert"), torch.zeros_like(expert))  # no expert item: TD only
    value, _, parts = loss(items)
    torch.testing.assert_close(value, td_expected, rtol=1e-5, atol=1e-6)


def test_bf16_autocast_stays_close_to_fp32(make_batch):
    _qnet, loss = _setup(True)
    items = _items(make_batch, n_step=3)
    fp32, _, _ = loss(items)
    loss.precision = "bf16"
    bf16, _, _ = loss(items)
    assert bf16.dtype == torch.float32  # the loss itself stays fp32
    assert not torch.equal(bf16, fp32)  # autocast really ran the network in bf16
    torch.testing.assert_close(bf16, fp32, rtol=0.05, atol=0.02)


def test_learn_step_clips_and_soft_updates(make_batch):
    qnet, loss = _setup(True)
    tau = loss.tau
    opt = make_optimizer(qnet.parameters(), OptimConfig(lr=1e-2, lr_scaling="none"), 64)
    before = {n: p.detach().clone() for n, p in loss.target.named_parameters()}
    items = _items(make_batch)
    _, parts = learn_step(items, loss, opt, max_grad_norm=1e-3)
    grads = torch.cat([p.grad.flatten() for p in qnet.parameters() if p.grad is not None])
    assert parts["grad_norm"] > 1e-3 and grads.norm() <= 1e-3 * (1 + 1e-4)  # clipped first
    online = dict(qnet.named_parameters())
    for name, value in loss.target.named_parameters():
        torch.testing.assert_close(value, (1 - tau) * before[name] + tau * online[name])
        assert not value.requires_grad
    # the optimizer trains the online net only
    trained = {id(p) for group in opt.param_groups for p in group["params"]}
    assert trained == {id(p) for p in qnet.parameters()}


def test_learning_rate_scales_with_the_batch():
    cfg = OptimConfig(lr=1e-4, lr_scaling="sqrt", reference_batch=64)
    assert cfg.scaled_lr(256) == pytest.approx(2e-4)
    assert OptimConfig(lr=1e-4, lr_scaling="linear").scaled_lr(256) == pytest.approx(4e-4)
    assert OptimConfig(lr=1e-4, lr_scaling="none").scaled_lr(256) == pytest.approx(1e-4)
    opt = make_optimizer(torch.nn.Linear(2, 2).parameters(), cfg, 256)
    assert opt.param_groups[0]["lr"] == pytest.approx(2e-4)


def test_configs_validate():
    with pytest.raises(ValueError, match="advantage_alpha"):
        AlgoConfig(advantage_alpha=1.0)
    with pytest.raises(ValueError, match="eps_end"):
        AlgoConfig(eps_end=0.5, eps_init=0.1)
    with pytest.raises(ValueError, match="n_step"):
        AlgoConfig(n_step=0)
    with pytest.raises(ValueError, match="precision"):
        AlgoConfig(precision="fp8")
    with pytest.raises(ValueError, match=r"optim\.name"):
        OptimConfig(name="sgd")
    with pytest.raises(ValueError, match="lr_scaling"):
        OptimConfig(lr_scaling="cubic")
