"""A run's checkpoints: when the next one is due, what it holds, and resuming from one.

``last.pt`` (and ``stage<k>.pt`` at each graduation) holds the model payload that
``load_policy`` reads, the learner's weights, optimizer and schedules, the beta schedule, the
run's counters, the RNG states and the config; the replay buffer is not saved (a resumed run
refills it, see ``panama.training.checkpoint``).
"""

from __future__ import annotations

import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

from panama.env import EnvConfig
from panama.training.checkpoint import (
    CheckpointConfig,
    load_checkpoint,
    model_payload,
    rng_state,
    set_rng_state,
)
from panama.training.config import TrainConfig
from panama.training.learner import Learner
from panama.training.run_state import TrainState


class CheckpointClock:
    """Says when ``last.pt`` is due: ``checkpoint.interval_agent_steps`` agent-steps or
    ``checkpoint.interval_minutes`` minutes since the last one, whichever comes first."""

    def __init__(self, cfg: CheckpointConfig) -> None:
        self.cfg = cfg
        self.mark(0)

    def mark(self, agent_steps: int) -> None:
        """A checkpoint was written (or the run resumed) at ``agent_steps``, now."""
        self.last = (agent_steps, time.monotonic())

    def due(self, agent_steps: int) -> bool:
        c = self.cfg
        steps, t = self.last
        by_steps = c.interval_agent_steps and agent_steps - steps >= c.interval_agent_steps
        by_time = c.interval_minutes and time.monotonic() - t >= 60.0 * c.interval_minutes
        return bool(by_steps or by_time)


def run_payload(
    cfg: TrainConfig,
    env_cfg: EnvConfig,
    learner: Learner,
    beta: Any,
    state: TrainState,
    wall_s: float,
) -> dict[str, Any]:
    """Everything a checkpoint of the run holds (``wall_s``: the run's wall time so far)."""
    counters = asdict(state) | {"wall_s": wall_s}
    return (
        model_payload(cfg.model, env_cfg)
        | learner.state_dict()
        | {
            "beta_scheduler": None if beta is None else beta.state_dict(),
            "state": counters,
            "rng": rng_state(),
            "config": asdict(cfg),
        }
    )


def resume_run(path: str | Path, learner: Learner) -> tuple[TrainState, dict[str, Any] | None]:
    """Load a checkpoint into ``learner`` (weights, optimizer, schedules) and the RNGs.

    Returns:
        The run's counters and stage, and the beta schedule to continue when the run stopped
        mid-stage (None at a stage boundary: the next stage's buffer starts its own).
    """
    payload = load_checkpoint(path)
    learner.load_state_dict(payload)
    state = TrainState(**payload["state"])
    beta_state = payload["beta_scheduler"] if state.stage_agent_steps else None
    set_rng_state(payload["rng"])
    return state, beta_state


__all__ = ["CheckpointClock", "resume_run", "run_payload"]
