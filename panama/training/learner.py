"""The learning side of the run: network, policies, loss, target updater, optimizer, epsilon.

Built in TorchRL sota order: model (shared Q-network -> greedy ``QValueModule`` policy ->
``EGreedyModule`` actor), loss (``DQNLoss``, TD(0)), target updater (``SoftUpdate``), optimizer.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from torchrl.data import TensorDictPrioritizedReplayBuffer
from torchrl.data.replay_buffers.scheduler import LinearScheduler

from panama.models import ObservationShape, build_qnet, make_exploration, make_qvalue_policy
from panama.training.buffer import update_priorities
from panama.training.config import TrainConfig
from panama.training.loss import learn_step, make_loss, make_optimizer, make_target_updater
from panama.training.schedules import LinearSchedule


class Learner:
    """Everything that is trained or scheduled by the learner process."""

    def __init__(self, cfg: TrainConfig, obs: ObservationShape, device: torch.device) -> None:
        a, self.device, self.max_grad_norm = cfg.algo, device, cfg.optim.max_grad_norm
        self.qnet = build_qnet(cfg.model, obs).to(device)
        self.policy = make_qvalue_policy(self.qnet, cfg.model.num_actions)
        self.actor, self.egreedy = make_exploration(
            self.policy, a.eps_init, a.eps_end, a.eps_anneal_agent_steps, cfg.model.num_actions
        )
        self.eps_schedule = LinearSchedule(a.eps_init, a.eps_end, a.eps_anneal_agent_steps)
        self.loss = make_loss(self.policy, a)
        self.target_updater = make_target_updater(self.loss, a)
        self.optimizer = make_optimizer(self.loss.parameters(), cfg.optim)

    @property
    def epsilon(self) -> float:
        return float(self.egreedy.eps)

    def set_epsilon(self, agent_steps: int) -> None:
        """epsilon from the run's counter (``EGreedyModule.step`` would loop once per frame)."""
        self.egreedy.eps.fill_(self.eps_schedule(agent_steps))

    def learn(
        self, rb: TensorDictPrioritizedReplayBuffer, beta: LinearScheduler, steps: int
    ) -> dict[str, float]:
        """``steps`` learning steps from ``rb``; mean loss and pre-clip grad norm."""
        losses, grads = [], []
        for _ in range(steps):
            sample = rb.sample().to(self.device)
            loss, grad = learn_step(
                sample, self.loss, self.optimizer, self.target_updater, self.max_grad_norm
            )
            update_priorities(rb, sample)  # p = (|delta| + eps) ** alpha
            beta.step()
            losses.append(loss)
            grads.append(grad)
        if not losses:
            return {}
        return {"train/loss": float(np.mean(losses)), "train/grad_norm": float(np.mean(grads))}

    def state_dict(self) -> dict[str, Any]:
        return {
            "model": self.qnet.state_dict(),
            "loss": self.loss.state_dict(),  # online + target network, gamma
            "optimizer": self.optimizer.state_dict(),
            "actor": self.actor.state_dict(),  # eps (and eps_init / eps_end) buffers
        }

    def load_state_dict(self, payload: dict[str, Any]) -> None:
        self.loss.load_state_dict(payload["loss"])
        self.qnet.load_state_dict(payload["model"])
        self.optimizer.load_state_dict(payload["optimizer"])
        self.actor.load_state_dict(payload["actor"])
