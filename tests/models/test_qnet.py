"""The shared dual-stream Q-network and its TensorDict wrappers."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest
import torch
from tensordict import TensorDict
from torch import nn
from torchrl.envs.utils import ExplorationType, set_exploration_type

from panama.models import (
    DualStreamQNet,
    ObservationShape,
    QNetConfig,
    build_qnet,
    make_exploration,
    make_qvalue_policy,
)


def _obs_td(b: int, n: int, seed: int = 0) -> TensorDict:
    g = torch.Generator().manual_seed(seed)
    obs = TensorDict(
        spatial=torch.rand(b, n, 4, 15, 15, generator=g),
        vector=torch.rand(b, n, 13, generator=g) * 2 - 1,
        batch_size=(b, n),
    )
    return TensorDict(agents=TensorDict(observation=obs, batch_size=(b, n)), batch_size=(b,))


def test_forward_flattens_any_leading_dims():
    net = build_qnet(QNetConfig(), ObservationShape())
    s, v = torch.rand(2, 3, 5, 4, 15, 15), torch.rand(2, 3, 5, 13)
    q = net(s, v)
    assert q.shape == (2, 3, 5, 5)
    # parameter sharing: agent (1, 2, 4) alone gives the same values
    torch.testing.assert_close(net(s[1, 2, 4], v[1, 2, 4]), q[1, 2, 4], rtol=1e-5, atol=1e-6)


def test_kaiming_uniform_weights_and_zero_biases():
    torch.manual_seed(0)
    net = DualStreamQNet(QNetConfig(), (4, 15, 15), 13)
    layers = [m for m in net.modules() if isinstance(m, nn.Conv2d | nn.Linear)]
    assert len(layers) == 3 + 2 + 2  # 3 conv, 2 vector MLP, 1 hidden head + output
    for layer in layers:
        assert torch.all(layer.bias == 0)
        fan_in = layer.weight[0].numel()
        bound = math.sqrt(2.0) * math.sqrt(3.0 / fan_in)  # kaiming_uniform_, relu gain
        assert layer.weight.abs().max() <= bound
        assert layer.weight.abs().max() > 0.8 * bound  # uniform over the whole range


@pytest.mark.parametrize("n", [1, 2, 8])
def test_policy_and_exploration_work_for_any_agent_count(n: int):
    net = build_qnet(QNetConfig(), ObservationShape())
    policy = make_qvalue_policy(net)
    actor, egreedy = make_exploration(policy, eps_init=1.0, eps_end=0.1)
    td = policy(_obs_td(4, n))
    assert td.get(("agents", "action")).shape == (4, n)
    assert td.get(("agents", "action_value")).shape == (4, n, 5)
    greedy = td.get(("agents", "action_value")).argmax(-1)
    assert torch.equal(td.get(("agents", "action")), greedy)
    # eps = 0: the actor is greedy; eps = 1: uniform random over the 5 actions
    egreedy.eps.fill_(0.0)
    assert torch.equal(actor(_obs_td(4, n)).get(("agents", "action")), greedy)
    egreedy.eps.fill_(1.0)
    torch.manual_seed(0)
    acts = torch.cat(
        [actor(_obs_td(1024 // n, n, seed=i)).get(("agents", "action")).flatten() for i in range(2)]
    )
    counts = torch.bincount(acts, minlength=5).float() / acts.numel()
    assert torch.all((counts - 0.2).abs() < 0.06)
    with set_exploration_type(ExplorationType.DETERMINISTIC):  # evaluation ignores eps
        assert torch.equal(actor(_obs_td(4, n)).get(("agents", "action")), greedy)


def test_config_validation():
    with pytest.raises(ValueError):
        QNetConfig(conv_channels=[8, 16], conv_strides=[1])
    with pytest.raises(ValueError):
        QNetConfig(activation="gelu")
    with pytest.raises(KeyError):
        build_qnet(QNetConfig(name="transformer"), ObservationShape())


def test_import_pulls_no_hydra_wandb_matplotlib():
    code = (
        "import sys, panama.models; bad = [m for m in ('hydra', 'wandb', 'matplotlib') "
        "if m in sys.modules]; print(bad); sys.exit(1 if bad else 0)"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
