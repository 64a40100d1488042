"""Double-DQN loss, soft target updates, the optimizer and one learning step (all TorchRL).

The value network is the greedy Q-value policy (``panama.models.make_qvalue_policy``).
``DQNLoss(delay_value=True, double_dqn=True)`` keeps a target copy; the online net picks
a' = argmax Q(s', .), the target net evaluates it, and TD(0) forms
y = r + gamma * (1 - terminated) * Q_target(s', a'). The Huber (smooth L1, delta = 1) error is
averaged with the replay buffer's importance weights (``priority_weight``, read by DQNLoss).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictSequential
from torchrl.objectives import DQNLoss, SoftUpdate, ValueEstimators

from panama.env import keys as K
from panama.models.policy import ACTION_VALUE, CHOSEN_ACTION_VALUE


@dataclass
class AlgoConfig:
    """Double DQN with epsilon-greedy exploration (``algo`` config group).

    Attributes:
        gamma: discount of the TD(0) target.
        double_dqn: online net selects a', target net evaluates it (False: plain DQN max).
        loss_function: ``smooth_l1`` (Huber, delta 1), ``l2`` or ``l1``.
        tau: soft target update rate after every learning step (theta' += tau (theta - theta')).
        batch_size: transitions per learning step.
        replay_ratio: transitions sampled for learning per agent transition collected; the
            number of learning steps per collector batch follows from it (fractions carry over).
        warmup_transitions: no learning until the stage's buffer holds this many transitions.
        eps_init: epsilon of the behaviour policy at agent-step 0.
        eps_end: epsilon after ``eps_anneal_agent_steps``.
        eps_anneal_agent_steps: agent-steps (env steps x agents) of the linear annealing,
            counted over the whole run (it does not restart at graduation).
    """

    gamma: float = 0.99
    double_dqn: bool = True
    loss_function: str = "smooth_l1"
    tau: float = 0.005
    batch_size: int = 64
    replay_ratio: float = 1.0
    warmup_transitions: int = 10_000
    eps_init: float = 1.0
    eps_end: float = 0.1
    eps_anneal_agent_steps: int = 5_000_000

    def __post_init__(self) -> None:
        if not 0.0 < self.gamma <= 1.0:
            raise ValueError("algo.gamma must be in (0, 1]")
        if not 0.0 < self.tau <= 1.0:
            raise ValueError("algo.tau must be in (0, 1]")
        if self.loss_function not in ("smooth_l1", "l2", "l1"):
            raise ValueError("algo.loss_function must be smooth_l1, l2 or l1")
        if not 0.0 <= self.eps_end <= self.eps_init <= 1.0:
            raise ValueError("need 0 <= algo.eps_end <= algo.eps_init <= 1")
        if self.batch_size < 1 or self.replay_ratio <= 0 or self.eps_anneal_agent_steps < 1:
            raise ValueError("algo.batch_size, replay_ratio, eps_anneal_agent_steps must be > 0")


@dataclass
class OptimConfig:
    """Optimizer (``optim`` config group).

    Attributes:
        name: a key of ``OPTIMIZERS`` (``adamw``, ``adam``).
        lr: learning rate.
        weight_decay: decoupled weight decay for AdamW (L2 for Adam); torch's AdamW default.
        max_grad_norm: global gradient-norm clip before each step.
    """

    name: str = "adamw"
    lr: float = 1e-4
    weight_decay: float = 0.01
    max_grad_norm: float = 1.0

    def __post_init__(self) -> None:
        if self.name not in OPTIMIZERS:
            raise ValueError(f"optim.name must be one of {sorted(OPTIMIZERS)}")
        if self.lr <= 0 or self.max_grad_norm <= 0 or self.weight_decay < 0:
            raise ValueError("optim.lr and max_grad_norm must be > 0, weight_decay >= 0")


OPTIMIZERS: dict[str, Callable[..., torch.optim.Optimizer]] = {
    "adamw": torch.optim.AdamW,
    "adam": torch.optim.Adam,
}


def make_loss(policy: TensorDictSequential, cfg: AlgoConfig) -> DQNLoss:
    """DQNLoss on the per-agent keys, with a delayed (target) copy and a TD(0) estimator."""
    loss = DQNLoss(
        policy,
        loss_function=cfg.loss_function,
        delay_value=True,
        double_dqn=cfg.double_dqn,
        action_space="categorical",
    )
    loss.set_keys(
        action_value=ACTION_VALUE,
        action=K.ACTION,
        value=CHOSEN_ACTION_VALUE,
        reward=K.REWARD,
        done=K.AGENT_DONE,
        terminated=K.AGENT_TERMINATED,
    )
    loss.make_value_estimator(ValueEstimators.TD0, gamma=cfg.gamma)
    return loss


def make_target_updater(loss: DQNLoss, cfg: AlgoConfig) -> SoftUpdate:
    return SoftUpdate(loss, tau=cfg.tau)


def make_optimizer(params: Iterable[torch.nn.Parameter], cfg: OptimConfig) -> torch.optim.Optimizer:
    return OPTIMIZERS[cfg.name](params, lr=cfg.lr, weight_decay=cfg.weight_decay)


def learn_step(
    sample: TensorDictBase,
    loss: DQNLoss,
    optimizer: torch.optim.Optimizer,
    target_updater: SoftUpdate,
    max_grad_norm: float,
) -> tuple[float, float]:
    """One gradient step on ``sample``; returns (loss, pre-clip grad norm).

    Leaves the squared TD error in ``sample["td_error"]`` for the priority update.
    """
    value = loss(sample)["loss"]
    optimizer.zero_grad(set_to_none=True)
    value.backward()
    grad_norm = torch.nn.utils.clip_grad_norm_(loss.parameters(), max_grad_norm)
    optimizer.step()
    target_updater.step()
    return float(value.detach()), float(grad_norm)
