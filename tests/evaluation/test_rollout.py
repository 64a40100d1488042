"""Env-based policies: batched rollouts in PanamaEnv record checked paths (T+1, N, 2)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import torch

from panama import keys
from panama.env import EnvConfig
from panama.evaluation import rollout as rollout_mod
from panama.evaluation.config import EvalConfig
from panama.evaluation.instances import Instance
from panama.evaluation.jobs import job_digest, make_jobs
from panama.evaluation.policies import resolve_policy
from panama.evaluation.rollout import RandomPolicy, instance_env, rollout, run_env_policy
from panama.evaluation.runner import outcome_to_row, run_evaluation
from panama.evaluation.types import PolicySpec, Settings
from panama.models.policy import ACTION_VALUE

SETTINGS = Settings(max_steps=12, time_limit_s=1.0, seed=0, network=False)


class FollowPlan:
    """Scripted 'learned' policy: step to the first planned cell of the vector observation."""

    def __init__(self, side: int) -> None:
        self.side = side

    def __call__(self, td):
        off = torch.round(td.get(keys.VECTOR)[..., 3:5] * self.side).long()  # (*B, N, 2)
        act = torch.zeros(off.shape[:-1], dtype=torch.int64)
        act[off[..., 0] == -1], act[off[..., 0] == 1] = 1, 2
        act[off[..., 1] == -1], act[off[..., 1] == 1] = 3, 4
        td.set(keys.ACTION, act)
        return td


def _inst(name: str, starts, goals) -> Instance:
    return Instance("empty-8-8", "empty-8-8", 0, name, np.array(starts), np.array(goals))


A = _inst("a", [[0, 0], [7, 7]], [[0, 5], [7, 3]])  # shortest distances 5 and 4
B = _inst("b", [[1, 0], [6, 7]], [[1, 2], [6, 6]])  # 2 and 1
HOME = _inst("home", [[2, 2], [5, 5]], [[2, 2], [5, 5]])  # everyone starts on its goal


def test_batched_rollout_cuts_each_row_at_its_termination():
    env = instance_env(EnvConfig(), [A, B, HOME], SETTINGS)
    paths, wall = rollout(env, FollowPlan(8), [A, B, HOME], seed=0)
    assert [p.shape for p in paths] == [(6, 2, 2), (3, 2, 2), (1, 2, 2)]
    np.testing.assert_array_equal(paths[1][:, 0], [[1, 0], [1, 1], [1, 2]])
    for inst, p in zip((A, B, HOME), paths, strict=True):
        np.testing.assert_array_equal(p[0], inst.starts)
        np.testing.assert_array_equal(p[-1], inst.goals)
    assert wall > 0


def test_random_policy_paths_are_valid_and_seeded():
    outs = run_env_policy(resolve_policy("random"), [A, B], SETTINGS)
    again = run_env_policy(resolve_policy("random"), [A, B], SETTINGS)
    for out, rep, inst in zip(outs, again, (A, B), strict=True):
        assert not out.error
        np.testing.assert_array_equal(out.paths, rep.paths)
        row, _ = outcome_to_row(inst, resolve_policy("random"), SETTINGS, out, link_metrics=False)
        assert row.valid, row.error  # env transitions obey the checker's MAPF rules
        assert row.steps <= SETTINGS.max_steps
    td = RandomPolicy(0)(instance_env(EnvConfig(), [A], SETTINGS).set_state(A.starts, A.goals))
    assert td.get(keys.ACTION).shape == (1, 2)


def test_checkpoint_policy_through_the_runner(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    ckpt = tmp_path / "greedy.pt"
    ckpt.write_bytes(b"stand-in")
    calls: list[str] = []

    def fake_load(path: str, device: str = "cpu"):
        calls.append(path)
        return FollowPlan(16), EnvConfig(fov_radius=3)

    monkeypatch.setattr(rollout_mod, "load_policy_checkpoint", fake_load)
    cfg = EvalConfig(
        policies=[str(ckpt), "random"],
        instances={"family": "empty-16-16", "count": 3, "swap_fraction": 0.0},
        agents=[3],
        max_steps=64,
        rollout_batch=2,
        progress=False,
        plots=False,
        animations=1,
        animation_max_frames=4,
        link_metrics=False,
    )
    run = run_evaluation(cfg, tmp_path / "out")
    greedy = [r for r in run.rows if r.policy == "greedy"]
    # loaded once to check it before the first job, then once per batch (2 + 1 instances)
    assert len(greedy) == 3 and calls == [str(ckpt.resolve())] * 3
    assert all(r.valid for r in run.rows)
    assert all(r.makespan >= 1 for r in greedy if r.solved)
    assert any(r.solved for r in greedy)
    assert (tmp_path / "out" / "animations").is_dir()


def test_unknown_policy_lists_the_choices():
    with pytest.raises(ValueError, match="pibt"):
        resolve_policy("nonsense")
    with pytest.raises(ValueError, match="does not exist"):
        resolve_policy("/no/such/policy.pt")


def test_real_checkpoint_from_training_runs(tmp_path: Path):
    """An (untrained) checkpoint in the training format, loaded by panama.training.load_policy."""
    from panama.models import QNetConfig, build_qnet
    from panama.training.checkpoint import model_payload, observation_shape

    env_cfg = EnvConfig(map="empty-8-8", num_agents=2, fov_radius=3)
    qnet = build_qnet(QNetConfig(), observation_shape(env_cfg))
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    torch.save(
        {**model_payload(QNetConfig(), env_cfg), "model": qnet.state_dict()}, run_dir / "last.pt"
    )
    spec = resolve_policy(str(run_dir))  # a run dir means its last.pt
    assert (spec.kind, spec.name) == ("checkpoint", "run")
    outs = run_env_policy(spec, [A, B], SETTINGS)
    for out, inst in zip(outs, (A, B), strict=True):
        assert not out.error, out.error
        row, _ = outcome_to_row(inst, spec, SETTINGS, out, link_metrics=False)
        assert row.valid and row.steps <= SETTINGS.max_steps


def test_shield_settings_reach_the_shield(monkeypatch: pytest.MonkeyPatch):
    seen: list[tuple] = []

    class Spy(rollout_mod.CSPIBTShield):
        def __init__(self, policy, env, stall_steps, swap, prior, noise, seed, **kw):
            seen.append((stall_steps, swap, prior, noise, seed, kw["sinr_weight"],
                         kw["blackout_cost"]))
            super().__init__(policy, env, stall_steps, swap, prior, noise, seed, **kw)

    def q_values(td):  # FollowPlan's action on top
        td = FollowPlan(8)(td)
        td.set(ACTION_VALUE, torch.nn.functional.one_hot(td.get(keys.ACTION), 5))
        return td

    monkeypatch.setattr(rollout_mod, "CSPIBTShield", Spy)
    monkeypatch.setattr(rollout_mod, "load_policy_checkpoint",
                        lambda path, device="cpu": (q_values, EnvConfig()))
    spec = PolicySpec("stand_in_cs", "shielded", "stand-in.pt")
    for swap in (False, True):
        settings = Settings(max_steps=12, time_limit_s=1.0, seed=4, network=False,
                            shield_stall_steps=3, shield_swap=swap, shield_distance_prior=0.25,
                            shield_tie_noise=0.125, shield_sinr_weight=0.5 * swap,
                            shield_blackout_cost=2 * swap)
        outs = run_env_policy(spec, [A, B], settings)
        assert not outs[0].error, outs[0].error
        assert seen[-1] == (3, swap, 0.25, 0.125, 4, 0.5 * swap, 2 * swap)
    for field, values in (("shield_swap", (False, True)), ("shield_distance_prior", (0.0, 0.5)),
                          ("shield_tie_noise", (0.0, 0.5)), ("shield_sinr_weight", (0.0, 1.0)),
                          ("shield_blackout_cost", (0, 2))):
        jobs = [make_jobs(EvalConfig(**{field: value}, progress=False), [A],
                          [spec, resolve_policy("pibt")]) for value in values]
        assert job_digest(jobs[0][0]) != job_digest(jobs[1][0])  # a resume never mixes them
        assert job_digest(jobs[0][1]) == job_digest(jobs[1][1])  # a planner ignores the shield
    assert EvalConfig(shield_swap="true").shield_swap is True
    with pytest.raises(ValueError, match="shield_swap"):
        EvalConfig(shield_swap="maybe")
    with pytest.raises(ValueError, match="shield_blackout_cost must be an int >= 0"):
        EvalConfig(shield_blackout_cost=1.5)


def test_sampled_entries_draw_with_the_settings_temperature(monkeypatch: pytest.MonkeyPatch):
    seen: list[tuple[float, int]] = []

    class Spy(rollout_mod.SampledPolicy):
        def __init__(self, policy, temperature, seed):
            seen.append((temperature, seed))
            super().__init__(policy, temperature, seed=seed)

    def q_values(td):  # FollowPlan's action strongly on top
        td = FollowPlan(8)(td)
        td.set(ACTION_VALUE, 50.0 * torch.nn.functional.one_hot(td.get(keys.ACTION), 5))
        return td

    monkeypatch.setattr(rollout_mod, "SampledPolicy", Spy)
    monkeypatch.setattr(rollout_mod, "load_policy_checkpoint",
                        lambda path, device="cpu": (q_values, EnvConfig()))
    spec = PolicySpec("stand_in_sample", "sampled", "stand-in.pt")
    settings = Settings(max_steps=12, time_limit_s=1.0, seed=4, network=False,
                        sample_temperature=0.5)
    outs = run_env_policy(spec, [A, B], settings)
    assert seen[-1] == (0.5, 4)
    # Q gaps of 50 at T = 0.5: the draws are the plan's moves, so the makespans are the distances
    assert [len(o.paths) - 1 for o in outs] == [5, 2]
    jobs = [make_jobs(EvalConfig(sample_temperature=t, progress=False), [A],
                      [spec, resolve_policy("pibt")]) for t in (1.0, 2.0)]
    assert job_digest(jobs[0][0]) != job_digest(jobs[1][0])
    assert job_digest(jobs[0][1]) == job_digest(jobs[1][1])  # a planner ignores it
    with pytest.raises(ValueError, match="sample_temperature"):
        EvalConfig(sample_temperature=0.0)


def test_sample_suffix_names_a_sampled_checkpoint():
    spec = resolve_policy("panama_sample")
    assert (spec.name, spec.kind) == ("panama_sample", "sampled") and spec.learned
    assert resolve_policy("panama").target == spec.target
    with pytest.raises(ValueError, match="_sample"):
        resolve_policy("pibt_sample")  # a planner has no action distribution


def test_the_env_blackout_cost_is_the_policys_unless_the_run_sets_one():
    base = EnvConfig(network=True, blackout_cost=2)
    on = Settings(max_steps=12, time_limit_s=1.0, seed=0, network=True)
    assert instance_env(base, [A], on).cfg.blackout_cost == 2  # the card's
    assert instance_env(base, [A], dataclasses.replace(on, blackout_cost=0)).cfg.blackout_cost == 0
    assert instance_env(EnvConfig(), [A], dataclasses.replace(on, blackout_cost=3)).cfg.blackout_cost == 3
    assert instance_env(base, [A], SETTINGS).cfg.blackout_cost == 0  # network off: no map to read
    spec = PolicySpec("stand_in", "checkpoint", "stand-in.pt")
    jobs = [make_jobs(EvalConfig(blackout_cost=value, progress=False), [A],
                      [spec, resolve_policy("pibt")]) for value in (None, 1)]
    assert job_digest(jobs[0][0]) != job_digest(jobs[1][0])
    assert job_digest(jobs[0][1]) == job_digest(jobs[1][1])  # planners ignore it
    with pytest.raises(ValueError, match="blackout_cost must be an int >= 0"):
        EvalConfig(blackout_cost=-1)
