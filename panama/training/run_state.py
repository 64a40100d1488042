"""Small pieces of a run's state: counters, episode statistics, stop signals, the device."""

from __future__ import annotations

import logging
import signal
import threading
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch
from tensordict import TensorDictBase

from panama import keys
from panama.utils.validate import require_device

log = logging.getLogger("panama.training")


@dataclass
class TrainState:
    """Counters of a run (all saved in checkpoints). Agent-steps = env-steps x agents."""

    agent_steps: int = 0
    env_steps: int = 0
    updates: int = 0
    batches: int = 0
    episodes: int = 0
    stage: int = 0
    stage_agent_steps: int = 0
    stage_updates: int = 0
    demo_transitions: int = 0
    pretrain_updates: int = 0
    last_eval_stage_agent_steps: int = 0
    collector_generation: int = 0
    update_carry: float = 0.0
    wall_s: float = 0.0
    graduations: list[dict[str, Any]] = field(default_factory=list)

    def enter_next_stage(self) -> None:
        self.stage += 1
        self.stage_agent_steps = self.stage_updates = self.last_eval_stage_agent_steps = 0
        self.update_carry = 0.0


def resolve_device(name: str) -> torch.device:
    """``auto`` -> cuda if available, else cpu; anything else as torch spells it (checked:
    a ValueError naming the ``device`` setting for a bogus name or a missing GPU)."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return require_device("device", name)


class EpisodeStats:
    """Finished training episodes: a recent-success window and means between two log rows."""

    def __init__(self, window: int) -> None:
        self._recent: deque[float] = deque(maxlen=window)
        self._sums: dict[str, float] = {}
        self._count = 0

    def add(self, episodes: TensorDictBase) -> None:
        """``episodes``: (E,) leaves from ``collector.finished_episodes``."""
        self._recent.extend(episodes.get(keys.leaf(keys.EP_SUCCESS)).tolist())
        for key, value in episodes.items():
            self._sums[key] = self._sums.get(key, 0.0) + float(value.sum())
        self._count += episodes.shape[0]

    @property
    def recent_success(self) -> float:
        return float(np.mean(self._recent)) if self._recent else 0.0

    def flush(self) -> dict[str, float]:
        """``episode/<metric>`` means since the last flush (empty when no episode ended)."""
        out = (
            {f"episode/{k}": v / self._count for k, v in self._sums.items()} if self._count else {}
        )
        self._sums, self._count = {}, 0
        return out

    def new_stage(self) -> None:
        self._recent.clear()
        self._sums, self._count = {}, 0


class StopSignals:
    """Context manager: the first SIGINT/SIGTERM sets ``requested``; a second one raises
    KeyboardInterrupt. Lets the loop finish an iteration instead of dying inside library code
    (a KeyboardInterrupt raised inside TensorDict context managers surfaces as RuntimeError)."""

    def __init__(self) -> None:
        self.requested = False
        self._previous: dict[int, Any] = {}

    def __enter__(self) -> StopSignals:
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous = {}

    def _handle(self, signum: int, frame: Any) -> None:
        if self.requested:
            raise KeyboardInterrupt  # second signal: stop now
        self.requested = True
        log.info("signal %d: stopping after this iteration (again to stop now)", signum)
