"""The top-level training config: one typed dataclass whose fields are the config groups.

Every default of the design's parameter table lives in the dataclass beside the class it
builds (``QNetConfig`` next to the Q-network, ``BufferConfig`` next to the buffer, ...). YAML
under ``conf/`` only selects group options and overrides values; ``panama/train.py`` registers
``TrainConfig`` in Hydra's ConfigStore (the only place Hydra is touched) and converts the
composed config back into these dataclasses, so the trainer never sees a DictConfig.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from panama.env import EnvConfig
from panama.models import QNetConfig
from panama.training.buffer import BufferConfig
from panama.training.checkpoint import CheckpointConfig
from panama.training.collector import CollectorConfig
from panama.training.curriculum import CurriculumConfig
from panama.training.dqfd.demos import DemoConfig
from panama.training.loss import AlgoConfig, OptimConfig
from panama.training.run_logger import LoggerConfig
from panama.utils.ray_runtime import RayConfig
from panama.utils.validate import require_int


def training_env() -> EnvConfig:
    """The design's env with half of the training episodes MovingAI-style (uniform starts and
    goals) next to the planted head-on pairs, so training covers what evaluation uses."""
    return EnvConfig(uniform_fraction=0.5, seed=0)  # runs are seeded by `seed`


@dataclass
class TrainConfig:
    """Everything ``python -m panama.train`` reads.

    Attributes:
        seed: seeds torch/numpy/python and, through it, every worker's env seed.
        device: learner device: ``auto`` (cuda if available, else cpu), ``cpu``, ``cuda:0``...
            Collector workers always act on CPU.
        threads: torch threads of the learner process (0 = leave torch's choice; the
            multi-process collectors lower it to cores - workers).
        total_agent_steps: cap on agent-steps over the whole run (0 = none; stages end on
            graduation or on ``curriculum.max_stage_agent_steps``).
        resume: a run dir or ``.pt`` file to continue from ("" = fresh run). The composed
            config must match the checkpoint's (``panama.training.config_check``).
        resume_allow_changes: keys or groups of the config that may differ from the
            checkpoint's on resume (``[algo.eps_end,curriculum.max_stage_agent_steps]``,
            ``[curriculum]``); empty = none, so a resume never silently continues a run on
            another model, curriculum, env or algorithm.
        init_from: a fresh run's starting weights: a shipped policy name (``panama``) or a
            checkpoint file or run dir whose Q-network has this run's model config ("" =
            random initialisation). The online and target networks both start from it; the
            optimizer, replay and counters start fresh. Ignored on resume.
        name: experiment name (wandb run name, logs).
        env: base env config; each curriculum stage overrides map, num_agents and max_steps.
            Default: the design's env with ``uniform_fraction=0.5``.
        demos: demonstrations made by the project's planners (DQfD); see
            ``panama.training.dqfd.demos``.
        ray: the Ray cluster ``collector=ray`` runs its workers on (``ray.address=local``
            starts one in this process; ``auto`` joins ``ray start``'s); docs/scaling.md.
    """

    seed: int = 0
    device: str = "auto"
    threads: int = 0
    total_agent_steps: int = 0
    resume: str = ""
    resume_allow_changes: list[str] = field(default_factory=list)
    init_from: str = ""
    name: str = "panama"
    env: EnvConfig = field(default_factory=training_env)
    model: QNetConfig = field(default_factory=QNetConfig)
    algo: AlgoConfig = field(default_factory=AlgoConfig)
    optim: OptimConfig = field(default_factory=OptimConfig)
    buffer: BufferConfig = field(default_factory=BufferConfig)
    collector: CollectorConfig = field(default_factory=CollectorConfig)
    curriculum: CurriculumConfig = field(default_factory=CurriculumConfig)
    demos: DemoConfig = field(default_factory=DemoConfig)
    logger: LoggerConfig = field(default_factory=LoggerConfig)
    checkpoint: CheckpointConfig = field(default_factory=CheckpointConfig)
    ray: RayConfig = field(default_factory=RayConfig)

    def __post_init__(self) -> None:
        require_int("total_agent_steps", self.total_agent_steps, 0)
        require_int("threads", self.threads, 0)
        if self.env.reward.gamma != self.algo.gamma:
            raise ValueError(
                f"env.reward.gamma={self.env.reward.gamma} (PBRS) must equal "
                f"algo.gamma={self.algo.gamma}, or the shaping changes the optimal policy"
            )


# (group, dataclass) of every config group; panama/train.py registers TrainConfig, tests use
# this list to check each group's YAML options against its schema.
CONFIG_GROUPS: dict[str, type] = {
    "env": EnvConfig,
    "model": QNetConfig,
    "algo": AlgoConfig,
    "optim": OptimConfig,
    "buffer": BufferConfig,
    "collector": CollectorConfig,
    "curriculum": CurriculumConfig,
    "demos": DemoConfig,
    "logger": LoggerConfig,
}


def flat_hparams(cfg: TrainConfig) -> dict[str, Any]:
    """``{"optim.lr": 1e-4, ...}``: scalars as they are, anything else as a string."""
    out: dict[str, Any] = {}

    def walk(prefix: str, value: Any) -> None:
        if isinstance(value, dict):
            for k, v in value.items():
                walk(f"{prefix}.{k}" if prefix else str(k), v)
        elif isinstance(value, bool | int | float | str) or value is None:
            out[prefix] = value if value is not None else "None"
        else:
            out[prefix] = str(value)

    walk("", asdict(cfg))
    return out
