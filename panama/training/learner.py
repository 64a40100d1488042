"""The learning side of the run: network, policies, loss, optimizer, epsilon.

Built in TorchRL sota order: model (shared Q-network -> greedy ``QValueModule`` policy ->
``EGreedyModule`` actor), loss (``QLoss``: n-step Double DQN + DQfD's large margin, with its
soft-updated target copy), optimizer (learning rate scaled to the batch).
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
from panama.training.loss import QLoss, learn_step, make_optimizer
from panama.training.schedules import LinearSchedule
from panama.utils.compat import require_replay_extension


class Learner:
    """Everything that is trained or scheduled by the learner process."""

    def __init__(self, cfg: TrainConfig, obs: ObservationShape, device: torch.device) -> None:
        # The learner samples a prioritized buffer every stage: refuse now, before any worker or
        # demonstration exists, if TorchRL's extension for it does not load with this torch.
        require_replay_extension()
        a, self.device, self.max_grad_norm = cfg.algo, device, cfg.optim.max_grad_norm
        self.qnet = build_qnet(cfg.model, obs).to(device)
        self.policy = make_qvalue_policy(self.qnet, cfg.model.num_actions)
        self.actor, self.egreedy = make_exploration(
            self.policy, a.eps_init, a.eps_end, a.eps_anneal_agent_steps, cfg.model.num_actions
        )
        self.eps_schedule = LinearSchedule(a.eps_init, a.eps_end, a.eps_anneal_agent_steps)
        demos = cfg.demos
        self.loss = QLoss(
            self.qnet,
            a,
            margin=demos.margin,
            margin_weight=demos.margin_weight if demos.enabled else 0.0,
            device=device,
        )
        self.expert_bonus = demos.priority_bonus if demos.enabled else 0.0
        self.optimizer = make_optimizer(self.qnet.parameters(), cfg.optim, a.batch_size)

    def start_from(self, weights: dict[str, torch.Tensor]) -> None:
        """Load ``weights`` (a Q-network state dict) into the online and the target network."""
        self.qnet.load_state_dict(weights)
        self.loss.target.load_state_dict(weights)

    @property
    def epsilon(self) -> float:
        return float(self.egreedy.eps)

    def set_epsilon(self, agent_steps: int) -> None:
        """epsilon from the run's counter (``EGreedyModule.step`` would loop once per frame)."""
        self.egreedy.eps.fill_(self.eps_schedule(agent_steps))

    def learn(
        self, rb: TensorDictPrioritizedReplayBuffer, beta: LinearScheduler, steps: int
    ) -> dict[str, float]:
        """``steps`` learning steps from ``rb``; means of the logged parts (loss, grad norm...)."""
        logs: dict[str, list[float]] = {}
        for _ in range(steps):
            sample = rb.sample().to(self.device)
            abs_td, parts = learn_step(sample, self.loss, self.optimizer, self.max_grad_norm)
            update_priorities(rb, sample, abs_td, self.expert_bonus)
            beta.step()
            for name, value in parts.items():
                logs.setdefault(name, []).append(value)
        return {f"train/{name}": float(np.mean(v)) for name, v in logs.items()}

    def state_dict(self) -> dict[str, Any]:
        return {
            "model": self.qnet.state_dict(),
            "target": self.loss.target.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "actor": self.actor.state_dict(),  # eps (and eps_init / eps_end) buffers
        }

    def load_state_dict(self, payload: dict[str, Any]) -> None:
        self.qnet.load_state_dict(payload["model"])
        self.loss.target.load_state_dict(payload["target"])
        self.optimizer.load_state_dict(payload["optimizer"])
        self.actor.load_state_dict(payload["actor"])
