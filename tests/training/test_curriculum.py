"""Curriculum: the held-out MovingAI-style evaluation, its seeds, and maps kept apart."""

from __future__ import annotations

import dataclasses
from functools import partial
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_module
from omegaconf import OmegaConf

import panama.train  # noqa: F401  (registers the train_schema structured config)
from panama.env import EnvConfig, make_env, pool_map_seeds
from panama.training import trainer as trainer_module
from panama.training.collector import make_train_env, worker_seeds
from panama.training.curriculum import (
    CurriculumConfig,
    StageConfig,
    evaluation_map_seeds,
    evaluation_seeds,
    heldout_env_config,
    shares_map,
    stage_env_config,
)

DEFAULT = CurriculumConfig()
SEEDED_STAGES = [k for k, s in enumerate(DEFAULT.stages) if not s.map.startswith("warehouse")]


def test_heldout_defaults_and_validation():
    assert DEFAULT.heldout_episodes == 100 and DEFAULT.heldout_seed == 2_000_003
    assert CurriculumConfig(heldout_episodes=0).heldout_episodes == 0  # 0 turns it off
    with pytest.raises(ValueError, match="heldout_episodes"):
        CurriculumConfig(heldout_episodes=-1)
    with pytest.raises(ValueError, match="heldout_seed"):
        CurriculumConfig(heldout_seed=-1)
    # stage k seeds eval_seed + k and heldout_seed + k: the ranges must not meet
    with pytest.raises(ValueError, match="heldout_seed"):
        CurriculumConfig(heldout_seed=DEFAULT.eval_seed + len(DEFAULT.stages) - 1)
    with pytest.raises(ValueError, match="heldout_seed"):
        CurriculumConfig(heldout_seed=DEFAULT.eval_seed - len(DEFAULT.stages) + 1)
    assert CurriculumConfig(heldout_seed=DEFAULT.eval_seed + len(DEFAULT.stages))


def test_heldout_env_config_is_the_stage_env_with_uniform_episodes():
    base = EnvConfig(swap_fraction=0.5, uniform_fraction=0.25, map_pool_size=3, seed=4)
    stage_env = stage_env_config(base, StageConfig("S", "room-32-32-4", 6, 300))
    held = heldout_env_config(stage_env)
    assert held.uniform_fraction == 1.0 and stage_env.uniform_fraction == 0.25  # not mutated
    assert held == dataclasses.replace(stage_env, uniform_fraction=1.0)
    assert (held.map, held.num_agents, held.max_steps) == ("room-32-32-4", 6, 300)


def test_evaluation_seeds_cover_both_evaluations_of_every_stage():
    n = len(DEFAULT.stages)
    assert evaluation_seeds(DEFAULT) == [1_000_003 + k for k in range(n)] + [
        2_000_003 + k for k in range(n)
    ]
    off = CurriculumConfig(heldout_episodes=0)
    assert evaluation_seeds(off) == [1_000_003 + k for k in range(n)]
    reserved = evaluation_map_seeds(DEFAULT, 8)
    assert reserved == {m for s in evaluation_seeds(DEFAULT) for m in pool_map_seeds(s, 8)}
    assert len(reserved) == 2 * n * 8  # no two evaluation maps share a generator seed


def _pool_hashes(cfg: EnvConfig, seed: int) -> set[str]:
    return {g.content_hash for g in make_env(cfg, batch_size=[1], seed=seed).pool}


@pytest.mark.parametrize("k", SEEDED_STAGES)
def test_heldout_maps_differ_from_the_stage_evaluation_maps(k: int):
    stage_env = stage_env_config(EnvConfig(), DEFAULT.stages[k])
    own = _pool_hashes(stage_env, DEFAULT.eval_seed + k)
    held = _pool_hashes(heldout_env_config(stage_env), DEFAULT.heldout_seed + k)
    assert len(own) == len(held) == stage_env.map_pool_size  # 8 distinct layouts each
    assert own.isdisjoint(held)


def test_worker_seeds_skip_seeds_whose_pool_holds_an_evaluation_map():
    free = worker_seeds(0, 1, 2, 4)
    assert worker_seeds(0, 1, 2, 3) == free[:3]  # nothing skipped: the seeds of before
    reserved = frozenset(pool_map_seeds(free[0], 8)[5:6])  # one map of the first worker's pool
    skip = partial(shares_map, reserved, 8)
    assert skip(free[0]) and not any(skip(s) for s in free[1:])
    assert worker_seeds(0, 1, 2, 3, skip) == free[1:4]  # the stream's next seed takes its place
    with pytest.raises(ValueError, match="acceptable"):
        worker_seeds(0, 1, 2, 2, lambda s: True)


def test_default_run_trains_on_no_evaluation_map():
    reserved = evaluation_map_seeds(DEFAULT, 8)
    skip = partial(shares_map, reserved, 8)
    for k in range(len(DEFAULT.stages)):
        for generation in (1, 2, 3):
            for s in worker_seeds(0, k, generation, 2, skip):
                assert reserved.isdisjoint(pool_map_seeds(s, 8))
                assert s not in evaluation_seeds(DEFAULT)


def _smoke_trainer(tmp_path: Path, *overrides: str) -> trainer_module.Trainer:
    with initialize_config_module(config_module="panama.conf", version_base="1.3"):
        cfg = OmegaConf.to_object(
            compose(config_name="config", overrides=["experiment=smoke", *overrides])
        )
    return trainer_module.Trainer(cfg, tmp_path / "run")


@pytest.mark.parametrize("heldout", [True, False])
def test_after_iteration_reports_heldout_next_to_the_stage_evaluation(
    tmp_path: Path, monkeypatch, heldout: bool
):
    tr = _smoke_trainer(tmp_path)
    cur = tr.cfg.curriculum
    calls, scalars = [], []

    def fake_eval(policy, env, seed, device, progress=None):  # own graduates, held-out not
        calls.append((env, seed))
        return {"success": 1.0, "length": 5.0} if env == "own" else {"success": 0.25, "length": 9.0}

    monkeypatch.setattr(trainer_module, "greedy_evaluation", fake_eval)
    monkeypatch.setattr(tr.logger, "scalars", lambda values, step: scalars.append(values))
    batch = make_train_env(tr.env_cfg, 2, seed=1).rollout(4)
    tr.state.stage_agent_steps = cur.eval_interval_agent_steps
    outcome = tr._after_iteration(batch, {}, "own", 0, "held" if heldout else None)
    try:
        assert outcome == "graduated"
        expected = [("own", cur.eval_seed)] + ([("held", cur.heldout_seed)] if heldout else [])
        assert calls == expected
        evals = [v for v in scalars if "eval/stage" in v]
        extra = {"eval/heldout_success": 0.25, "eval/heldout_length": 9.0} if heldout else {}
        stage = {"eval/stage": 0.0, "eval/updates": 0.0}
        assert evals == [{"eval/success": 1.0, "eval/length": 5.0} | extra | stage]
        record = tr.state.graduations[-1]
        assert record["success"] == 1.0
        assert record["heldout_success"] == (0.25 if heldout else None)
    finally:
        tr.logger.close()


def test_episode_means_graduate_exactly_at_the_threshold():
    """90 of 100 successes is 0.9, not float32's 0.8999999762 (which failed success >= 0.9)."""
    from tensordict import TensorDict

    from panama.training.curriculum import episode_means

    success = torch.zeros(100, 1, dtype=torch.float32)
    success[:90] = 1.0
    length = torch.full((100, 1), 7.0)
    means = episode_means(TensorDict(success=success, length=length, batch_size=[100]))
    assert means["success"] >= 0.9 and means["success"] == pytest.approx(0.9, abs=1e-15)
    assert means["length"] == 7.0


def test_with_eval_shield_the_stage_graduates_on_the_shielded_success(
    tmp_path: Path, monkeypatch
):
    """Raw 0.5, shielded 1.0: logged side by side, and the shielded one graduates."""
    tr = _smoke_trainer(tmp_path, "curriculum.eval_shield=true", "curriculum.heldout_episodes=0")
    scalars = []
    monkeypatch.setattr(trainer_module, "greedy_evaluation",
                        lambda policy, env, seed, device, progress=None: {"success": 0.5})
    monkeypatch.setattr(trainer_module, "shielded_evaluation",
                        lambda policy, env, seed, device, stall, progress=None: {"success": 1.0})
    monkeypatch.setattr(tr.logger, "scalars", lambda values, step: scalars.append(values))
    batch = make_train_env(tr.env_cfg, 2, seed=1).rollout(4)
    tr.state.stage_agent_steps = tr.cfg.curriculum.eval_interval_agent_steps
    try:
        assert tr._after_iteration(batch, {}, "own", 0, None) == "graduated"
        evals = [v for v in scalars if "eval/stage" in v]
        assert evals[0]["eval/success"] == 0.5 and evals[0]["eval/shield_success"] == 1.0
        assert tr.state.graduations[-1]["success"] == 1.0
    finally:
        tr.logger.close()


def test_shielded_evaluation_runs_the_same_episodes_through_cs_pibt():
    """Two agents swap the ends of the middle row of an open 3x3 room: a greedy policy that
    walks straight at its goal deadlocks head-on (the env stops both); CS-PIBT over the same
    preferences pushes one aside (its sideways moves rank above the backward one) and both
    arrive."""
    from tensordict.nn import TensorDictModule

    from panama import keys
    from panama.env import FixedInstances, PanamaEnv
    from panama.maps import parse_ascii
    from panama.models.policy import ACTION_VALUE
    from panama.training.curriculum import greedy_evaluation, shielded_evaluation

    grid = parse_ascii("...\n...\n...")
    starts, goals = torch.tensor([[1, 0], [1, 2]]).numpy(), torch.tensor([[1, 2], [1, 0]]).numpy()
    env = PanamaEnv(EnvConfig(map="empty-3-3", num_agents=2, max_steps=12), batch_size=[1],
                    generator=FixedInstances(grid, starts, goals))

    def toward_goal(vector: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        drow, dcol = vector[..., 0], vector[..., 1]  # goal offset
        q = torch.zeros(*vector.shape[:-1], 5)
        q[..., 3], q[..., 4] = -dcol, dcol  # left / right by the sign of the column offset
        q[..., 1], q[..., 2] = -drow, drow
        return q, q.argmax(-1)

    policy = TensorDictModule(toward_goal, in_keys=[keys.VECTOR],
                              out_keys=[ACTION_VALUE, keys.ACTION])
    raw = greedy_evaluation(policy, env, seed=0)
    shielded = shielded_evaluation(policy, env, seed=0, stall_steps=0)
    assert raw["success"] == 0.0
    assert shielded["success"] == 1.0
