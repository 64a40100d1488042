"""What each curriculum stage builds afresh: its replay buffer, evaluation envs and collector.

Built in this order at every stage start (TorchRL sota order: buffer, then collector); the
demonstrations and pretraining (``panama.training.pretraining``) come between the evaluation
envs and the collector.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

from tensordict.nn import TensorDictModuleBase
from torchrl.collectors import BaseCollector

from panama.env import EnvConfig, PanamaEnv, make_env
from panama.models import ObservationShape
from panama.training.buffer import make_replay_buffer
from panama.training.collector import make_collector, worker_seeds
from panama.training.config import TrainConfig
from panama.training.curriculum import evaluation_map_seeds, heldout_env_config, shares_map


@dataclass
class StageEnvs:
    """The greedy-evaluation envs of one stage.

    Attributes:
        own: the stage's own instances (graduation is decided on these).
        heldout: MovingAI-style instances on maps no other env uses (reported only), or None
            when ``curriculum.heldout_episodes`` is 0.
    """

    own: PanamaEnv
    heldout: PanamaEnv | None


def make_stage_buffer(
    cfg: TrainConfig,
    obs: ObservationShape,
    run_dir: Path,
    beta_state: dict[str, Any] | None = None,
) -> tuple[Any, Any]:
    """A new, empty replay buffer and its beta schedule (both restart with each stage).

    ``beta_state``: a resumed mid-stage run's schedule, so beta continues where it was.
    """
    rb, beta = make_replay_buffer(cfg.buffer, cfg.algo.batch_size, obs, run_dir / "replay")
    if beta_state is not None:
        beta.load_state_dict(beta_state)
        rb.sampler.beta = float(beta._step())
    return rb, beta


def make_stage_envs(cfg: TrainConfig, env_cfg: EnvConfig, k: int) -> StageEnvs:
    """Stage ``k``'s evaluation env (seed ``eval_seed + k``) and held-out env (``heldout_seed
    + k``, MovingAI-style instances on maps nobody else uses)."""
    cur = cfg.curriculum
    own = make_env(env_cfg, batch_size=[cur.eval_episodes], seed=cur.eval_seed + k)
    heldout = None
    if cur.heldout_episodes:
        heldout = make_env(
            heldout_env_config(env_cfg),
            batch_size=[cur.heldout_episodes],
            seed=cur.heldout_seed + k,
        )
    return StageEnvs(own, heldout)


def make_stage_collector(
    cfg: TrainConfig,
    env_cfg: EnvConfig,
    actor: TensorDictModuleBase,
    k: int,
    generation: int,
) -> BaseCollector:
    """The stage's collector: workers get a copy of ``actor``, and env seeds of their own per
    (stage, ``generation``), none whose map pool would hold an evaluation map."""
    pool = env_cfg.map_pool_size
    on_eval_map = partial(shares_map, evaluation_map_seeds(cfg.curriculum, pool), pool)
    seeds = worker_seeds(cfg.seed, k, generation, cfg.collector.num_workers, on_eval_map)
    return make_collector(cfg.collector, env_cfg, actor, seeds)


__all__ = ["StageEnvs", "make_stage_buffer", "make_stage_collector", "make_stage_envs"]
