"""A run's checkpoints: when the next one is due, what it holds, and resuming from one.

``last.pt`` (and ``stage<k>.pt`` at each graduation) holds the model payload that
``load_policy`` reads, the learner's weights, optimizer and schedules, the beta schedule, the
run's counters, the RNG states and the config; the replay buffer is not saved (a resumed run
refills it, see ``panama.training.checkpoint``).
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

from panama.env import EnvConfig
from panama.training.checkpoint import (
    CheckpointConfig,
    CheckpointError,
    find_checkpoint,
    load_checkpoint,
    model_payload,
    rng_state,
    set_rng_state,
)
from panama.training.config import TrainConfig
from panama.training.config_check import check_resume_config
from panama.training.learner import Learner
from panama.training.run_state import TrainState

# what a run's checkpoint holds besides the policy (a shipped policy file has none of it)
RUN_KEYS = ("config", "state", "target", "optimizer", "actor", "rng", "beta_scheduler")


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


@dataclass
class ResumePoint:
    """A checkpoint read and checked against the composed config, not applied yet.

    Attributes:
        file: the checkpoint file.
        payload: its contents.
        notes: allowed config changes and options one side lacks, for the log.
    """

    file: Path
    payload: dict[str, Any]
    notes: list[str]


def read_resume(path: str | Path, cfg: TrainConfig) -> ResumePoint:
    """Read the checkpoint at ``path`` and check it against ``cfg`` (nothing is loaded yet).

    Raises a :class:`CheckpointError` (a ValueError naming the file) when it is no run
    checkpoint, and ValueError listing the keys when its config differs from ``cfg`` in a key
    ``cfg.resume_allow_changes`` does not allow (``panama.training.config_check``).
    """
    file = find_checkpoint(path)
    payload = load_checkpoint(file)
    missing = [k for k in RUN_KEYS if k not in payload]
    if missing:
        raise CheckpointError(
            f"{file}: a policy without the training state (no {missing}); resume needs a run's "
            f"last.pt or stage<k>.pt"
        )
    notes = check_resume_config(payload["config"], asdict(cfg), cfg.resume_allow_changes, str(file))
    stage = payload["state"].get("stage", 0)
    if stage >= len(cfg.curriculum.stages):
        raise ValueError(
            f"resume={file}: the run is in stage {stage}, the curriculum has only "
            f"{len(cfg.curriculum.stages)} stage(s)"
        )
    return ResumePoint(file, payload, notes)


def resume_run(
    point: ResumePoint, learner: Learner
) -> tuple[TrainState, dict[str, Any] | None]:
    """Load a checked checkpoint into ``learner`` (weights, optimizer, schedules) and the RNGs.

    Returns:
        The run's counters and stage, and the beta schedule to continue when the run stopped
        mid-stage (None at a stage boundary: the next stage's buffer starts its own).
    """
    payload = point.payload
    try:
        learner.load_state_dict(payload)
    except (RuntimeError, KeyError, ValueError) as exc:  # an allowed model change that does not fit
        first = str(exc).strip().splitlines()[0][:300]
        raise CheckpointError(
            f"{point.file}: its weights do not fit the configured model ({type(exc).__name__}: "
            f"{first})"
        ) from exc
    known = {f.name for f in fields(TrainState)}
    state = TrainState(**{k: v for k, v in payload["state"].items() if k in known})
    beta_state = payload["beta_scheduler"] if state.stage_agent_steps else None
    set_rng_state(payload["rng"])
    return state, beta_state


__all__ = ["CheckpointClock", "ResumePoint", "read_resume", "resume_run", "run_payload"]
