"""What each curriculum stage builds afresh: its replay buffer, evaluation envs and collector.

Built in this order at every stage start (TorchRL sota order: buffer, then collector); the
demonstrations and pretraining (``panama.training.dqfd.pretraining``) come between the evaluation
envs and the collector. Before any of it, :func:`check_stage_envs` builds every stage's env
config, map pool and one episode per pool map in the learner process, so a stage that cannot
work (a map too small for its agents, a bad scenario) fails there with the stage's name,
before a worker process starts.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from tensordict.nn import TensorDictModuleBase
from torchrl.collectors import BaseCollector

from panama.env import EnvConfig, PanamaEnv, make_env, make_generator
from panama.models import ObservationShape
from panama.training.buffer import make_replay_buffer
from panama.training.collector import make_collector, worker_seeds
from panama.training.config import TrainConfig, training_env
from panama.training.config_check import replaced_env_fields
from panama.training.curriculum import (
    evaluation_map_seeds,
    heldout_env_config,
    shares_map,
    stage_env_config,
)

log = logging.getLogger("panama.training")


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


def check_run(cfg: TrainConfig) -> list[EnvConfig]:
    """Before a run starts: warn about ``env`` fields that every stage replaces (they would be
    dropped silently) and check every stage's env (:func:`check_stage_envs`)."""
    for warning in replaced_env_fields(cfg.env, training_env()):
        log.warning(warning)
    return check_stage_envs(cfg)


def check_stage_envs(cfg: TrainConfig) -> list[EnvConfig]:
    """Every trained stage's env config, built and checked here (no worker involved).

    For stages ``0..curriculum.last_stage``: the config itself (``EnvConfig`` checks its
    fields), the map pool of the stage's evaluation seed and one episode on each pool map, as
    training draws them (the held-out evaluation has the same maps and agents). Raises
    ValueError naming the stage.
    """
    cur = cfg.curriculum
    out = []
    for k, stage in enumerate(cur.stages[: cur.last_stage + 1]):
        try:
            env_cfg = stage_env_config(cfg.env, stage)
            _sample_every_pool_map(env_cfg, cur.eval_seed + k)
        except (ValueError, OSError, KeyError) as exc:  # bad values, files, family names
            raise ValueError(
                f"curriculum.stages[{k}] ({stage.name}: map={stage.map}, "
                f"num_agents={stage.num_agents}) cannot run: {exc}"
            ) from exc
        out.append(env_cfg)
    return out


def _sample_every_pool_map(env_cfg: EnvConfig, seed: int) -> None:
    generator = make_generator(env_cfg)
    rng = np.random.default_rng(seed)
    for grid in generator.build_pool(seed):
        generator.sample(rng, [grid])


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


__all__ = [
    "StageEnvs",
    "check_run",
    "check_stage_envs",
    "make_stage_buffer",
    "make_stage_collector",
    "make_stage_envs",
]
