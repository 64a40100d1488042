"""Every option of every config group composes through Hydra and builds its object."""

from __future__ import annotations

import dataclasses
from importlib.resources import files
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_module
from omegaconf import OmegaConf

import panama.train  # noqa: F401  (registers the train_schema structured config)
from panama.env import EnvConfig, make_env
from panama.models import build_qnet, make_exploration, make_qvalue_policy
from panama.training import CONFIG_GROUPS, TrainConfig
from panama.training.buffer import make_replay_buffer
from panama.training.checkpoint import observation_shape
from panama.training.collector import close_collector, make_collector
from panama.training.curriculum import stage_env_config
from panama.training.loss import QLoss, make_optimizer
from panama.training.run_logger import RunLogger
from panama.training.transitions import per_agent_transitions
from panama.utils.ray_runtime import ray_runtime_if

CONF = files("panama.conf")
GROUPS = [*CONFIG_GROUPS, "experiment"]
OPTIONS = [
    (g, Path(str(p)).stem)
    for g in GROUPS
    for p in sorted(CONF.joinpath(g).iterdir())
    if str(p).endswith(".yaml")
]
TINY_ENV = EnvConfig(map="empty-8-8", num_agents=2, max_steps=8, map_pool_size=1)


def compose_train(*overrides: str) -> TrainConfig:
    with initialize_config_module(config_module="panama.conf", version_base="1.3"):
        cfg = compose(config_name="config", overrides=list(overrides))
    obj = OmegaConf.to_object(cfg)
    assert isinstance(obj, TrainConfig)
    return obj


def test_every_group_has_options():
    found = {g for g, _ in OPTIONS}
    assert found == set(GROUPS)
    assert ("experiment", "smoke") in OPTIONS
    assert ("curriculum", "default") in OPTIONS


def test_default_composition_equals_dataclass_defaults():
    """YAML only selects: composing the defaults gives exactly ``TrainConfig()``."""
    assert compose_train() == TrainConfig()


def test_overrides_reach_the_dataclasses():
    cfg = compose_train("optim.lr=3e-4", "seed=3", "curriculum.stop_stage=1", "algo.gamma=0.95")
    assert cfg.optim.lr == 3e-4 and cfg.seed == 3 and cfg.curriculum.last_stage == 1
    assert cfg.env.reward.gamma == 0.95  # PBRS follows the learner's discount
    with pytest.raises(Exception, match="lr"):
        compose_train("optim.lr=fast")


def _build(group: str, cfg: TrainConfig, tmp_path: Path) -> None:
    obs = observation_shape(cfg.env)
    policy = make_qvalue_policy(build_qnet(cfg.model, obs))
    if group == "env":
        env = make_env(
            dataclasses.replace(cfg.env, map="empty-8-8", map_pool_size=1, num_agents=2),
            batch_size=[2],
        )
        td = env.reset()
        assert td.get(("agents", "observation", "spatial")).shape == (2, 2, *obs.spatial)
    elif group == "model":
        out = policy(_reset_td())
        assert out.get(("agents", "action")).shape == (2, 2)
    elif group in ("algo", "optim"):
        loss = QLoss(policy.module[0].module, cfg.algo)
        make_optimizer(loss.qnet.parameters(), cfg.optim, cfg.algo.batch_size)
        loss.soft_update()
    elif group == "buffer":
        small = dataclasses.replace(cfg.buffer, capacity=64, scratch_dir=str(tmp_path / "rb"))
        rb, beta = make_replay_buffer(small, cfg.algo.batch_size, obs)
        rollout = make_env(TINY_ENV, batch_size=[2]).rollout(4)
        rb.extend(per_agent_transitions(rollout, cfg.algo.n_step, cfg.algo.gamma))
        assert rb.sample().get(("agents", "observation", "spatial")).dtype == torch.float32
        beta.step()
    elif group == "collector":
        small = dataclasses.replace(
            cfg.collector, envs_per_worker=2, frames_per_batch=8, start_method="fork"
        )
        actor, _ = make_exploration(policy)
        with ray_runtime_if(small.kind == "ray", dataclasses.replace(cfg.ray, num_cpus=2)):  # collector=ray: a private local cluster, as train() would connect
            col = make_collector(small, TINY_ENV, actor, seeds=[1, 2])
            try:
                batch = next(iter(col))
                assert batch.get(("agents", "action")).shape[-1] == 2
            finally:
                close_collector(col)
    elif group == "curriculum":
        for stage in cfg.curriculum.stages:
            env_cfg = dataclasses.replace(stage_env_config(cfg.env, stage), map_pool_size=1)
            env = make_env(env_cfg, batch_size=[1])
            assert env.num_agents == stage.num_agents and env.max_steps == stage.max_steps
    elif group == "logger":
        logger = RunLogger(cfg.logger, tmp_path / "run", {"seed": cfg.seed})
        logger.scalars({"train/x": 1.0}, step=1)
        logger.event("test", 1)
        logger.close()
        assert (tmp_path / "run" / "csv" / "scalars" / "train" / "x.csv").is_file()
    elif group == "experiment":
        assert cfg.curriculum.last_stage < len(cfg.curriculum.stages)


def _reset_td():
    return make_env(TINY_ENV, batch_size=[2]).reset()


@pytest.mark.parametrize(("group", "option"), OPTIONS, ids=[f"{g}={o}" for g, o in OPTIONS])
def test_option_composes_and_builds(group: str, option: str, tmp_path: Path, monkeypatch):
    if (group, option) == ("logger", "tensorboard"):
        pytest.importorskip("tensorboard")  # optional extra: pip install panama[tensorboard]
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("WANDB_DIR", str(tmp_path))
    cfg = compose_train(f"{group}={option}")
    _build(group, cfg, tmp_path)
