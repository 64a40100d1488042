"""Shipped policies: the registry, shipping a run dir, and every shipped file solving an instance."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from panama import pretrained
from panama.env import EnvConfig
from panama.models import QNetConfig, build_qnet
from panama.training import load_policy
from panama.training.checkpoint import find_checkpoint, model_payload, observation_shape
from panama.training.ship import POLICY_KEYS, final_checkpoint, ship

ENV = EnvConfig(map="empty-8-8", num_agents=2, fov_radius=3)


def _checkpoint(path: Path, seed: int) -> None:
    torch.manual_seed(seed)
    qnet = build_qnet(QNetConfig(), observation_shape(ENV))
    payload = {**model_payload(QNetConfig(), ENV), "model": qnet.state_dict(),
               "optimizer": {"lr": torch.tensor(1e-4)}, "state": {"agent_steps": 7}}
    torch.save(payload, path)


def _write_run(run: Path, stages: tuple[int, ...], config: str, revision: str,
               events: list[dict]) -> Path:
    """A run dir with one checkpoint per stage in ``stages``, its config, revision and events."""
    run.mkdir()
    for k in stages:
        _checkpoint(run / f"stage{k}.pt", seed=k)
    (run / "config.yaml").write_text(config)
    (run / "git_revision.txt").write_text(revision + "\n")
    (run / "events.jsonl").write_text("".join(json.dumps(e) + "\n" for e in events))
    return run


def _run_dir(tmp_path: Path) -> Path:
    events = [
        {"event": "stage_start", "agent_steps": 0, "wall_s": 0.0, "stage": 0, "name": "S0"},
        {"event": "graduated", "agent_steps": 400, "wall_s": 120.0, "stage": 0, "name": "S0",
         "success": 0.93, "heldout_success": 0.9, "updates": 50},
        {"event": "stage_start", "agent_steps": 400, "wall_s": 121.0, "stage": 1, "name": "S1"},
    ]
    # stage10 sorts after stage1 by number, not by text
    return _write_run(tmp_path / "run", (0, 1, 10), "seed: 0\n", "abc123", events)


def test_empty_registry_names_what_is_shipped(tmp_path: Path):
    assert pretrained.available(tmp_path) == []
    with pytest.raises(KeyError, match="shipped: none"):
        pretrained.weights_path("panama", tmp_path)
    (tmp_path / "lonely.pt").write_bytes(b"")  # weights without a card do not count
    assert pretrained.available(tmp_path) == []


def test_ship_writes_a_policy_file_and_its_card(tmp_path: Path):
    run = _run_dir(tmp_path)
    assert final_checkpoint(run).name == "stage10.pt"
    weights, _card_path = ship(run, "mine", dest=tmp_path)
    assert pretrained.available(tmp_path) == ["mine"]
    payload = torch.load(weights, weights_only=True)
    assert sorted(payload) == sorted(POLICY_KEYS)  # no optimizer, no training state
    reference = torch.load(run / "stage10.pt", weights_only=True)["model"]
    for key, value in reference.items():
        assert torch.equal(payload["model"][key], value)
    card = pretrained.card("mine", tmp_path)
    assert card["git_revision"] == "abc123" and card["config"] == "seed: 0\n"
    assert card["source_checkpoint"] == "stage10.pt"
    s0, s1 = card["stages"]
    assert (s0["graduated"], s0["agent_steps"], s0["minutes"], s0["updates"]) == (True, 400, 2.0, 50)
    assert (s1["graduated"], s1["name"]) == (False, "S1")
    _policy, env_cfg = load_policy(weights)
    assert env_cfg == ENV
    with pytest.raises(ValueError, match="identifier"):
        ship(run, "no-dashes", dest=tmp_path)


def test_unknown_checkpoint_lists_the_shipped_policies():
    with pytest.raises(FileNotFoundError, match="shipped policy"):
        find_checkpoint("/no/such/run")


@pytest.mark.parametrize("name", pretrained.available())
def test_each_shipped_policy_solves_a_small_instance(name: str):
    from panama.evaluation.instances import Instance
    from panama.evaluation.policies import Settings, resolve_policy
    from panama.evaluation.rollout import run_env_policy

    card = pretrained.card(name)
    assert card["git_revision"] and card["stages"], "a shipped policy records how it was made"
    assert (pretrained.PRETRAINED_DIR / f"{name}.pt").stat().st_size <= 5 * 2**20
    # two agents crossing an open 8x8 room: any working policy solves it near-optimally
    inst = Instance("empty-8-8", "empty-8-8", 0, "cross", np.array([[0, 0], [7, 7]]),
                    np.array([[7, 7], [0, 0]]))
    _policy, trained_on = load_policy(name)  # panama_net runs with the network on, as trained
    settings = Settings(max_steps=64, time_limit_s=1.0, seed=0, network=trained_on.network)
    for entry in (name, f"{name}_cs"):
        (out,) = run_env_policy(resolve_policy(entry), [inst], settings)
        assert not out.error, out.error
        np.testing.assert_array_equal(out.paths[-1], inst.goals)
        assert len(out.paths) - 1 <= 14 + 6  # 14 = the shortest path; a few steps of detour


@pytest.mark.parametrize("name", pretrained.available())
def test_a_shipped_name_wins_over_a_folder_of_that_name(name: str, tmp_path: Path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / name).mkdir()  # e.g. running from a checkout, where ./panama is the package
    assert find_checkpoint(name) == pretrained.weights_path(name)


def test_a_policy_continued_from_an_earlier_run_lists_both_runs_stages(tmp_path: Path):
    earlier = _run_dir(tmp_path)  # stage 0 graduated, stage 1 started
    events = [
        {"event": "stage_start", "agent_steps": 0, "wall_s": 0.0, "stage": 1, "name": "S1"},
        {"event": "graduated", "agent_steps": 300, "wall_s": 60.0, "stage": 1, "name": "S1",
         "success": 0.91, "heldout_success": 0.9, "updates": 30},
    ]
    later = _write_run(tmp_path / "later", (1,), "init_from: x\n", "def456", events)
    ship(later, "both", dest=tmp_path, earlier=earlier)
    card = pretrained.card("both", tmp_path)
    assert [(s["stage"], s["run"], s["graduated"]) for s in card["stages"]] == [
        (0, "run", True), (1, "later", True)]  # the earlier run's unfinished stage 1 is left out
    assert card["git_revision"] == "def456" and card["earlier"]["git_revision"] == "abc123"
    assert card["earlier"]["config"] == "seed: 0\n" and card["config"] == "init_from: x\n"


def _round(r: int, success: dict[str, float], cost: dict[str, float]) -> dict:
    return {"round": r, "labels": 100 * (r + 1), "updates": 10, "fit_s": 1.0,
            "eval": {k: {"shield_success": success[k], "shield_sum_of_costs": cost[k],
                         "raw_success": 0.0} for k in success}}


def test_an_imitation_run_ships_its_best_held_out_round_with_its_source_policys_stages(
        tmp_path: Path):
    run = tmp_path / "im"
    run.mkdir()
    rounds = [_round(0, {"a": 0.5, "b": 1.0}, {"a": 100.0, "b": 10.0}),
              _round(1, {"a": 1.0, "b": 0.75}, {"a": 80.0, "b": 12.0}),  # mean 0.875
              _round(2, {"a": 1.0, "b": 0.75}, {"a": 90.0, "b": 10.0})]  # same, cheaper
    (run / "rounds.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rounds))
    for r in range(3):
        _checkpoint(run / f"round{r}.pt", seed=r)
    (run / "config.yaml").write_text("init_from: panama\nrounds: 3\n")
    (run / "git_revision.txt").write_text("fed789\n")
    # round 1 costs 0.8 + 1.2 = 2.0 of round 0's, round 2 0.9 + 1.0 = 1.9: round 2 wins the tie
    assert final_checkpoint(run) == run / "round2.pt"
    source = pretrained.card("panama")
    ship(run, "mine", dest=tmp_path)
    card = pretrained.card("mine", tmp_path)
    assert card["recipe"] == "imitation" and card["source_checkpoint"] == "round2.pt"
    assert [r["round"] for r in card["rounds"]] == [0, 1, 2] and card["git_revision"] == "fed789"
    assert [s["stage"] for s in card["stages"]] == [s["stage"] for s in source["stages"]]
    assert card["earlier"] == {"policy": "panama", "git_revision": source["git_revision"],
                               "config": source["config"]}
    _, env_cfg = load_policy(tmp_path / "mine.pt")
    assert env_cfg == ENV
