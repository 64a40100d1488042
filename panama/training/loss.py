"""The learner's objective: Double-DQN with n-step targets, DQfD's large margin, soft targets.

``QLoss`` keeps the online Q-network and a target copy. For per-agent items (see
``panama.training.transitions``) with k-step return G, bootstrap discount gamma^k and the
window's termination flag, the target is
    y = G + gamma^k (1 - terminated) Q_target(s_{t+k}, argmax_a Q_online(s_{t+k}, a))
(plain DQN: max_a Q_target), and the TD part is the Huber (smooth L1, delta 1) error averaged
with the replay buffer's importance weights, sum(w huber) / sum(w) — the reduction TorchRL's
``DQNLoss`` uses; ``tests/training/test_loss.py`` checks the two agree at n = 1.

Demonstrations (DQfD, Hester et al. 2018) add, on the items flagged ``expert``, the large-margin
loss J_E = max_a [Q(s, a) + l(a_E, a)] - Q(s, a_E) with l = margin for a != a_E and 0 for the
expert's action: it holds the expert's action at least ``margin`` above every other one, which
is the action gap that TD learning alone leaves far too small with the design's rewards.
Weight decay (AdamW) plays the role of DQfD's L2 term.

Speed on CPU (``benchmarks/bench_train.py``): the forward passes run under bf16 autocast where
the CPU has native bf16 (``panama.training.precision``); the target and the online network's
pass over s' run without autograd.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Iterable
from contextlib import AbstractContextManager
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from tensordict import TensorDictBase
from tensordict.nn import TensorDictSequential
from torch import nn
from torchrl.objectives import DQNLoss, ValueEstimators

from panama import keys as K
from panama.models.policy import ACTION_VALUE, CHOSEN_ACTION_VALUE
from panama.training.precision import autocast
from panama.training.transitions import DISCOUNT, EXPERT
from panama.utils.validate import require_in, require_int, require_number, require_range

_NEXT_SPATIAL = (K.NEXT, *K.SPATIAL)
_NEXT_VECTOR = (K.NEXT, *K.VECTOR)
_REWARD = (K.NEXT, *K.REWARD)
_TERMINATED = (K.NEXT, *K.AGENT_TERMINATED)


@dataclass
class AlgoConfig:
    """Double DQN with n-step targets and epsilon-greedy exploration (``algo`` config group).

    The defaults are the configuration that graduates every curriculum stage on a 2-core CPU;
    ``experiment=paper`` restores the design's (TD(0), batch 64, fp32, epsilon over 5M
    agent-steps). The runs behind each value are in docs/experiments.

    Attributes:
        gamma: discount of the target (and of PBRS, which must use the same value).
        double_dqn: online net selects a', target net evaluates it (False: plain DQN max).
        loss_function: ``smooth_l1`` (Huber, delta 1), ``l2`` or ``l1``.
        tau: soft target update rate after every learning step (theta' += tau (theta - theta')).
        n_step: steps of the return before bootstrapping. 3 carries the goal reward back three
            times faster than TD(0) through a 100-step episode; the design uses 1.
        batch_size: transitions per learning step. 256 uses the CPU's vector units far better
            than 64 (``benchmarks/bench_train.py``); the learning rate follows
            ``optim.lr_scaling``.
        precision: ``auto`` (bf16 autocast where the device computes bf16 natively, else
            fp32), ``bf16`` or ``fp32``.
        replay_ratio: transitions sampled for learning per agent transition collected; the
            number of learning steps per collector batch follows from it (fractions carry over).
        warmup_transitions: no learning until the stage's buffer holds this many transitions.
        eps_init: epsilon of the behaviour policy at agent-step 0. 0.3, not the design's 1.0:
            collection starts from a policy pretrained on demonstrations, and uniform random
            actions would only fill the buffer with states that policy never visits.
        eps_end: epsilon after ``eps_anneal_agent_steps`` (design: 0.1). 0.01: with 8 agents a
            per-agent 0.05 still makes a random move in a third of all env steps, which breaks
            the greedy policy's loops (two agents oscillating, an agent resting on its goal in
            a doorway) before the learner sees them: a few percent of random actions make a
            policy that is stuck in such loops look solved, so with more the learner never
            pays for them.
        eps_anneal_agent_steps: agent-steps (env steps x agents) of the linear annealing,
            counted over the whole run (it does not restart at graduation).
        advantage_alpha: advantage learning (Bellemare et al., AAAI 2016, "Increasing the
            Action Gap"): the target subtracts ``alpha * (max_b Q'(s, b) - Q'(s, a))`` with the
            target network Q', which widens every suboptimal action's gap by up to a factor
            1 / (1 - alpha) and keeps the optimal policy. 0 = plain (Double) DQN, the design
            and the default; that paper uses 0.9. Meant for small action gaps (with the
            design's rewards, waiting, stepping aside and pressing on differ by less than the
            network's error, and the greedy policy falls into loops an epsilon of noise
            breaks). Off by default because it can make things worse: the gap is taken from the
            current argmax, so it also entrenches the wrong greedy choices.
    """

    gamma: float = 0.99
    double_dqn: bool = True
    loss_function: str = "smooth_l1"
    tau: float = 0.005
    n_step: int = 3
    batch_size: int = 256
    precision: str = "auto"
    replay_ratio: float = 1.0
    warmup_transitions: int = 10_000
    eps_init: float = 0.3
    eps_end: float = 0.01
    eps_anneal_agent_steps: int = 2_000_000
    advantage_alpha: float = 0.0

    def __post_init__(self) -> None:
        require_range("algo.advantage_alpha", self.advantage_alpha, 0.0, 1.0, "[)")
        require_range("algo.gamma", self.gamma, 0.0, 1.0, "(]")
        require_range("algo.tau", self.tau, 0.0, 1.0, "(]")
        require_in("algo.loss_function", self.loss_function, sorted(_LOSSES))
        require_in("algo.precision", self.precision, ("auto", "bf16", "fp32"))
        require_int("algo.n_step", self.n_step, 1)
        if not 0.0 <= self.eps_end <= self.eps_init <= 1.0:
            raise ValueError("need 0 <= algo.eps_end <= algo.eps_init <= 1")
        require_int("algo.batch_size", self.batch_size, 1)
        require_number("algo.replay_ratio", self.replay_ratio, positive=True)
        require_int("algo.eps_anneal_agent_steps", self.eps_anneal_agent_steps, 1)


@dataclass
class OptimConfig:
    """Optimizer (``optim`` config group).

    Attributes:
        name: a key of ``OPTIMIZERS`` (``adamw``, ``adam``).
        lr: learning rate at ``reference_batch``; the rate used is scaled to ``algo.batch_size``
            by ``lr_scaling``.
        lr_scaling: ``sqrt`` (lr x sqrt(batch / reference_batch), the rule for adaptive
            optimizers: the gradient noise shrinks with the square root of the batch),
            ``linear`` or ``none``.
        reference_batch: the batch ``lr`` is stated for (the design's 64).
        weight_decay: decoupled weight decay for AdamW (L2 for Adam); torch's AdamW default.
        max_grad_norm: global gradient-norm clip before each step.
    """

    name: str = "adamw"
    lr: float = 1e-4
    lr_scaling: str = "sqrt"
    reference_batch: int = 64
    weight_decay: float = 0.01
    max_grad_norm: float = 1.0

    def __post_init__(self) -> None:
        require_in("optim.name", self.name, sorted(OPTIMIZERS))
        require_in("optim.lr_scaling", self.lr_scaling, sorted(_LR_RULES))
        require_number("optim.lr", self.lr, positive=True)
        require_number("optim.max_grad_norm", self.max_grad_norm, positive=True)
        require_number("optim.weight_decay", self.weight_decay, nonneg=True)
        require_int("optim.reference_batch", self.reference_batch, 1)

    def scaled_lr(self, batch_size: int) -> float:
        """The learning rate for ``batch_size`` under ``lr_scaling``."""
        return self.lr * _LR_RULES[self.lr_scaling](batch_size / self.reference_batch)


_LR_RULES: dict[str, Callable[[float], float]] = {
    "sqrt": math.sqrt,
    "linear": lambda ratio: ratio,
    "none": lambda ratio: 1.0,
}
_LOSSES: dict[str, Callable[..., torch.Tensor]] = {
    "smooth_l1": lambda x, y: F.smooth_l1_loss(x, y, reduction="none", beta=1.0),
    "l2": lambda x, y: F.mse_loss(x, y, reduction="none"),
    "l1": lambda x, y: F.l1_loss(x, y, reduction="none"),
}
OPTIMIZERS: dict[str, Callable[..., torch.optim.Optimizer]] = {
    "adamw": torch.optim.AdamW,
    "adam": torch.optim.Adam,
}


def _weighted_mean(values: torch.Tensor, weights: torch.Tensor) -> torch.Tensor:
    return (values * weights).sum() / weights.sum().clamp_min(1e-12)


def large_margin_loss(q: torch.Tensor, expert_action: torch.Tensor, margin: float) -> torch.Tensor:
    """DQfD's J_E per item: max_a [Q(s,a) + margin * (a != a_E)] - Q(s, a_E).

    Args:
        q: (M, A) float32 action values; expert_action: (M,) int64.

    Returns:
        (M,) float32, >= 0, zero exactly when a_E leads every other action by >= margin.
    """
    bonus = torch.full_like(q, margin)
    bonus.scatter_(1, expert_action[:, None], 0.0)
    return (q + bonus).max(dim=1).values - q.gather(1, expert_action[:, None]).squeeze(1)


class QLoss(nn.Module):
    """n-step Double-DQN (+ DQfD margin) on per-agent items, with a soft-updated target copy.

    Args:
        qnet: the online Q-network ``(spatial, vector) -> (M, A)`` (trained in place).
        cfg: ``algo`` config (double DQN, Huber, tau, precision).
        margin: l(a_E, a) of the large-margin loss.
        margin_weight: lambda of the large-margin loss (0 turns it off).
        device: where the network lives (decides what ``precision="auto"`` means).
    """

    def __init__(
        self,
        qnet: nn.Module,
        cfg: AlgoConfig,
        margin: float = 0.8,
        margin_weight: float = 0.0,
        device: torch.device | str = "cpu",
    ) -> None:
        super().__init__()
        self.qnet = qnet
        self.target = copy.deepcopy(qnet).requires_grad_(False)
        self.double_dqn, self.tau = cfg.double_dqn, cfg.tau
        self.advantage_alpha = cfg.advantage_alpha
        self.elementwise = _LOSSES[cfg.loss_function]
        self.margin, self.margin_weight = margin, margin_weight
        self.precision, self.device = cfg.precision, torch.device(device)

    def _autocast(self) -> AbstractContextManager[object]:
        return autocast(self.device, self.precision)

    def forward(self, sample: TensorDictBase) -> tuple[torch.Tensor, torch.Tensor, dict[str, float]]:
        """Loss of one sampled batch ``[M]``.

        Returns:
            the scalar loss to minimise, |delta| (M,) float32 for the priorities, and the
            parts (``td``, ``margin``, ``q``, ``expert_share``) as floats for logging.
        """
        action = sample.get(K.ACTION).reshape(-1)  # (M,) int64
        with self._autocast():
            q = self.qnet(sample.get(K.SPATIAL), sample.get(K.VECTOR)).float()  # (M, A)
            with torch.no_grad():
                spatial, vector = sample.get(_NEXT_SPATIAL), sample.get(_NEXT_VECTOR)
                next_target = self.target(spatial, vector).float()
                select = self.qnet(spatial, vector).float() if self.double_dqn else next_target
                here = None
                if self.advantage_alpha > 0:
                    here = self.target(sample.get(K.SPATIAL), sample.get(K.VECTOR)).float()
        with torch.no_grad():
            next_value = next_target.gather(1, select.argmax(1, keepdim=True)).squeeze(1)
            reward = sample.get(_REWARD).reshape(-1)
            discount = sample.get(DISCOUNT).reshape(-1)
            alive = 1.0 - sample.get(_TERMINATED).reshape(-1).float()
            y = reward + discount * alive * next_value  # (M,)
            if here is not None:  # advantage learning: widen the action gap
                gap = here.max(1).values - here.gather(1, action[:, None]).squeeze(1)
                y = y - self.advantage_alpha * gap
        chosen = q.gather(1, action[:, None]).squeeze(1)  # (M,)
        weights = sample.get(K.PRIORITY_WEIGHT, None)
        weights = torch.ones_like(chosen) if weights is None else weights.reshape(-1).float()
        td_loss = _weighted_mean(self.elementwise(chosen, y), weights)
        total, margin_value, share = td_loss, 0.0, 0.0
        expert = sample.get(EXPERT, None)
        if expert is not None:
            share = float(expert.float().mean())
        if self.margin_weight > 0 and expert is not None and bool(expert.any()):
            w_e = weights * expert.reshape(-1).float()
            j_e = _weighted_mean(large_margin_loss(q, action, self.margin), w_e)
            total = total + self.margin_weight * j_e
            margin_value = float(j_e.detach())
        parts = {
            "td": float(td_loss.detach()),
            "margin": margin_value,
            "q": float(chosen.detach().mean()),
            "expert_share": share,  # demonstrations in this batch
        }
        return total, (chosen.detach() - y).abs(), parts

    @torch.no_grad()
    def soft_update(self) -> None:
        """theta' <- theta' + tau (theta - theta') for every parameter and float buffer."""
        online = dict(self.qnet.named_parameters()) | dict(self.qnet.named_buffers())
        for name, value in list(self.target.named_parameters()) + list(
            self.target.named_buffers()
        ):
            if value.is_floating_point():
                value.lerp_(online[name], self.tau)


def torchrl_dqn_loss(policy: TensorDictSequential, cfg: AlgoConfig) -> DQNLoss:
    """TorchRL's ``DQNLoss`` (TD(0)) on the per-agent keys: the reference ``QLoss`` equals at
    n = 1 (tests) and the previous learner that ``benchmarks/bench_train.py`` compares with."""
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


def make_optimizer(
    params: Iterable[torch.nn.Parameter], cfg: OptimConfig, batch_size: int
) -> torch.optim.Optimizer:
    """The optimizer with the learning rate scaled to ``batch_size``.

    Adam/AdamW use torch's fused kernel (one pass over all 170k parameters instead of a loop
    of small ops: +14% learned transitions/s on this CPU); the same arithmetic otherwise.
    """
    params = list(params)
    kwargs = {"lr": cfg.scaled_lr(batch_size), "weight_decay": cfg.weight_decay}
    try:
        return OPTIMIZERS[cfg.name](params, fused=True, **kwargs)
    except (RuntimeError, TypeError):  # a device or dtype without a fused kernel
        return OPTIMIZERS[cfg.name](params, **kwargs)


def learn_step(
    sample: TensorDictBase, loss: QLoss, optimizer: torch.optim.Optimizer, max_grad_norm: float
) -> tuple[torch.Tensor, dict[str, float]]:
    """One gradient step on ``sample`` + the soft target update.

    Returns |delta| (M,) for the priority update and the logged parts (loss, grad norm, ...).
    """
    value, abs_td, parts = loss(sample)
    optimizer.zero_grad(set_to_none=True)
    value.backward()
    grad_norm = torch.nn.utils.clip_grad_norm_(loss.qnet.parameters(), max_grad_norm)
    optimizer.step()
    loss.soft_update()
    return abs_td, parts | {"loss": float(value.detach()), "grad_norm": float(grad_norm)}
