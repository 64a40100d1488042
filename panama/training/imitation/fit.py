"""The supervised learner: the Q-network's five outputs as logits of the expert's action.

Cross-entropy on the expert's action trains the whole ranking, not only its top: the softmax
gives every action the probability that the expert takes it in this observation, so the
action a planner would take second (step aside, wait) scores second. That order is what the
CS-PIBT shield walks down when the first choice is taken, and what the field's imitation
policies hand to it (MAPF-GPT's action probabilities). Optional: DQfD's large margin on top
(the expert's output at least ``margin`` above the others), label smoothing. Forward and
backward run under bf16 autocast where the CPU has it (``panama.training.precision``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from panama.training.imitation.dataset import LabelledStates
from panama.training.precision import autocast
from panama.utils.validate import require_in, require_int, require_number


@dataclass
class FitConfig:
    """The supervised learner (``imitation.fit``).

    Attributes:
        batch_size: labels per step (1024 keeps the CPU's small convolutions busy).
        lr: AdamW learning rate.
        weight_decay: AdamW's decoupled weight decay.
        grad_clip: global gradient-norm clip.
        label_smoothing: cross-entropy's smoothing (0: the expert's action only).
        margin: DQfD's large margin added to the loss with weight ``margin_weight``
            (0 weight: off).
        margin_weight: weight of the margin term.
        precision: ``auto`` (bf16 where native), ``bf16`` or ``fp32``.
    """

    batch_size: int = 1024
    lr: float = 1e-3
    weight_decay: float = 1e-4
    grad_clip: float = 5.0
    label_smoothing: float = 0.0
    margin: float = 0.8
    margin_weight: float = 0.0
    precision: str = "auto"

    def __post_init__(self) -> None:
        require_int("imitation.fit.batch_size", self.batch_size, 1)
        for name in ("lr", "grad_clip"):
            require_number(f"imitation.fit.{name}", getattr(self, name), positive=True)
        for name in ("weight_decay", "label_smoothing", "margin", "margin_weight"):
            require_number(f"imitation.fit.{name}", getattr(self, name), nonneg=True)
        require_in("imitation.fit.precision", self.precision, ("auto", "bf16", "fp32"))


def make_optimizer(qnet: nn.Module, cfg: FitConfig) -> torch.optim.Optimizer:
    return torch.optim.AdamW(qnet.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)


def imitation_loss(logits: torch.Tensor, action: torch.Tensor, cfg: FitConfig) -> torch.Tensor:
    """Cross-entropy on the expert's action, plus the weighted large margin."""
    loss = F.cross_entropy(logits, action, label_smoothing=cfg.label_smoothing)
    if cfg.margin_weight:
        gap = torch.full_like(logits, cfg.margin).scatter(-1, action[:, None], 0.0)
        expert = logits.gather(-1, action[:, None]).squeeze(-1)
        loss = loss + cfg.margin_weight * ((logits + gap).amax(-1) - expert).mean()
    return loss


def fit(
    qnet: nn.Module,
    optimizer: torch.optim.Optimizer,
    data: LabelledStates,
    train_index: np.ndarray,
    updates: int,
    cfg: FitConfig,
    rng: np.random.Generator,
    advance: Callable[[float], None] | None = None,
) -> dict[str, float]:
    """``updates`` steps on batches drawn uniformly (with replacement) from ``train_index``;
    mean loss and top-1 agreement with the expert over the steps."""
    device = next(qnet.parameters()).device
    qnet.train()
    loss_sum, hits, seen = 0.0, 0, 0
    for _ in range(updates):
        # with replacement: drawing without it permutes all of train_index at every step
        idx = train_index[rng.integers(0, len(train_index), size=cfg.batch_size)]
        spatial, vector, action = (x.to(device) for x in data.decode(idx))
        with autocast(device, cfg.precision):
            logits = qnet(spatial, vector).float()
        loss = imitation_loss(logits, action, cfg)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        nn.utils.clip_grad_norm_(qnet.parameters(), cfg.grad_clip)
        optimizer.step()
        loss_sum += float(loss.detach())
        hits += int((logits.detach().argmax(-1) == action).sum())
        seen += len(action)
        if advance is not None:
            advance(1)
    qnet.eval()
    return {"loss": loss_sum / max(updates, 1), "agreement": hits / max(seen, 1)}


@torch.no_grad()
def agreement(qnet: nn.Module, data: LabelledStates, index: np.ndarray,
              batch: int = 8192, precision: str = "auto") -> dict[str, float]:
    """Top-1 agreement with the expert on ``index``: overall and on the labels where the
    expert moves (the hard ones: staying on a reached goal is most of the rest)."""
    device = next(qnet.parameters()).device
    hits = moving_hits = moving = 0
    for first in range(0, len(index), batch):
        spatial, vector, action = (x.to(device) for x in data.decode(index[first:first + batch]))
        with autocast(device, precision):
            pred = qnet(spatial, vector).float().argmax(-1)
        ok = pred == action
        hits += int(ok.sum())
        moves = action != 0
        moving_hits += int(ok[moves].sum())
        moving += int(moves.sum())
    return {"agreement": hits / max(len(index), 1),
            "agreement_moving": moving_hits / max(moving, 1)}


__all__ = ["FitConfig", "agreement", "fit", "imitation_loss", "make_optimizer"]
