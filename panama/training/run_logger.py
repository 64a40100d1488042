"""Run outputs: metrics through TorchRL loggers (CSV always, wandb offline by default,
TensorBoard optional), an ``events.jsonl`` of curriculum events, the git revision, and the
progress bars (``panama.training.progress``: the run's bar names its stage and phase).

wandb is imported only when the ``wandb`` backend is selected; ``WANDB_MODE`` from the user's
environment wins over ``logger.wandb_mode`` (default ``offline``: nothing leaves the machine).
"""

from __future__ import annotations

import json
import logging
import os
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from torchrl.record.loggers import Logger, get_logger

from panama.training.progress import RunProgress
from panama.utils.validate import require_in, require_int

log = logging.getLogger("panama.training")


@dataclass
class LoggerConfig:
    """Metrics and progress (``logger`` config group).

    Attributes:
        backends: any of ``csv``, ``wandb``, ``tensorboard`` (csv is always added).
        project: wandb project.
        wandb_mode: ``offline`` (default), ``online`` or ``disabled``; $WANDB_MODE wins.
        log_interval_batches: collector batches between two metric rows.
        episode_window: recent episodes averaged in the progress bar / ``train/recent_*``.
        progress_bar: show tqdm bars: the run's (agent-steps/s, epsilon, recent success,
            stage; its description names the phase) and one per long phase
            (demonstrations, pretraining, evaluation rounds).
    """

    backends: list[str] = field(default_factory=lambda: ["csv", "wandb"])
    project: str = "panama"
    wandb_mode: str = "offline"
    log_interval_batches: int = 10
    episode_window: int = 100
    progress_bar: bool = True

    def __post_init__(self) -> None:
        unknown = set(self.backends) - set(BACKENDS)
        if unknown:
            raise ValueError(f"logger.backends: unknown {sorted(unknown)}; known {BACKENDS}")
        require_in("logger.wandb_mode", self.wandb_mode, ("offline", "online", "disabled"))
        require_int("logger.log_interval_batches", self.log_interval_batches, 1)
        require_int("logger.episode_window", self.episode_window, 1)


BACKENDS = ("csv", "wandb", "tensorboard")


def git_revision(cwd: Path | None = None) -> str:
    """``<sha>[-dirty]`` of the checkout holding the package, or ``unknown``."""
    cwd = cwd or Path(__file__).resolve().parent
    try:
        sha = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=cwd,
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=cwd,
            capture_output=True,
            text=True,
            timeout=10,
        ).stdout
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return sha + ("-dirty" if dirty.strip() else "")


class RunLogger:
    """Fan-out of scalars to the selected TorchRL loggers, plus events and the progress bars
    (:attr:`bars`, a :class:`~panama.training.progress.RunProgress`)."""

    def __init__(
        self,
        cfg: LoggerConfig,
        run_dir: Path,
        hparams: dict[str, Any],
        name: str = "panama",
        clock: Callable[[], float] | None = None,
    ) -> None:
        """``clock``: the run's wall seconds for events (default: seconds since this logger
        started); a resumed run passes one that continues from its checkpoint's total."""
        self.cfg, self.run_dir = cfg, run_dir
        run_dir.mkdir(parents=True, exist_ok=True)
        self.loggers: list[Logger] = []
        for backend in dict.fromkeys(["csv", *cfg.backends]):  # ordered, csv first, no dupes
            self.loggers.append(self._make(backend, name, hparams))
        for logger in self.loggers:
            logger.log_hparams(hparams)
        self._events = (run_dir / "events.jsonl").open("a")
        self.bars = RunProgress(cfg.progress_bar)
        t0 = time.monotonic()
        self.clock = clock or (lambda: time.monotonic() - t0)

    def _make(self, backend: str, name: str, hparams: dict[str, Any]) -> Logger:
        kwargs: dict[str, Any] = {}
        if backend == "wandb":
            if not os.environ.get("WANDB_MODE"):  # unset or empty: the config decides
                os.environ["WANDB_MODE"] = self.cfg.wandb_mode
            os.environ.setdefault("WANDB_SILENT", "true")
            kwargs["wandb_kwargs"] = {
                "project": self.cfg.project,
                "config": hparams,
                "offline": os.environ["WANDB_MODE"] == "offline",
            }
        logger = get_logger(
            backend, logger_name=str(self.run_dir), experiment_name=backend, **kwargs
        )
        assert logger is not None
        return logger

    def scalars(self, metrics: dict[str, float], step: int) -> None:
        for logger in self.loggers:
            logger.log_metrics(metrics, step=step)

    def event(self, kind: str, step: int, **fields: Any) -> None:
        """A curriculum/run event: one JSON line, one log line, and an ``event/<kind>`` scalar."""
        record = {
            "event": kind,
            "agent_steps": step,
            "wall_s": round(self.clock(), 3),
            **fields,
        }
        self._events.write(json.dumps(record) + "\n")
        self._events.flush()
        log.info("%s %s", kind, json.dumps(fields))

    def progress(self, total: int | None, initial: int) -> None:
        """Open the run's bar (agent-steps) at ``initial``."""
        self.bars.start(total, initial)

    def advance(self, agent_steps: int, **postfix: Any) -> None:
        self.bars.advance(agent_steps, **postfix)

    def close(self) -> None:
        self.bars.close()
        self._events.close()
        for logger in self.loggers:
            experiment = getattr(logger, "experiment", None)
            finish = getattr(experiment, "finish", None)  # wandb runs must be finished
            if callable(finish):
                finish()
