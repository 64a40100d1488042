"""``python -m panama.train`` end to end: smoke run, checkpoint, resume, multirun, learning."""

from __future__ import annotations

import json
import multiprocessing
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_module
from omegaconf import OmegaConf
from procs import session_members

import panama.train  # noqa: F401  (registers the train_schema structured config)
from panama.env import make_env
from panama.training import Trainer, load_policy
from panama.training.checkpoint import load_checkpoint
from panama.training.curriculum import greedy_evaluation
from panama.training.run_summary import stage_rows


def run_train(tmp: Path, *overrides: str, timeout: int = 180) -> subprocess.CompletedProcess:
    env = {**os.environ, "WANDB_MODE": "offline", "HYDRA_FULL_ERROR": "1"}
    proc = subprocess.run(
        [sys.executable, "-m", "panama.train", *overrides],
        cwd=tmp,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert proc.returncode == 0, proc.stderr[-4000:]
    return proc


def compose_train(*overrides: str):
    with initialize_config_module(config_module="panama.conf", version_base="1.3"):
        return OmegaConf.to_object(compose(config_name="config", overrides=list(overrides)))


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("smoke")
    run_train(tmp, "experiment=smoke", f"hydra.run.dir={tmp / 'a'}")
    return tmp / "a"


def test_smoke_run_writes_outputs(smoke_run: Path):
    for name in (
        "last.pt",
        "config.yaml",
        "git_revision.txt",
        "events.jsonl",
        ".hydra/config.yaml",
        "csv/scalars/train/loss.csv",
        "csv/scalars/eval/success.csv",
        "csv/scalars/eval/heldout_success.csv",
        "csv/scalars/episode/success.csv",
        "csv/scalars/time/learn.csv",
    ):
        assert (smoke_run / name).is_file(), name
    assert not list(smoke_run.glob("*.tmp"))  # atomic writes leave no temp file
    state = load_checkpoint(smoke_run)["state"]
    assert state["agent_steps"] >= 1024 and state["updates"] > 0 and state["episodes"] > 0
    records = [json.loads(line) for line in (smoke_run / "events.jsonl").open()]
    events = [r["event"] for r in records]
    assert events[0] == "stage_start" and events[-1] == "run_end"
    assert "seed: 0" in (smoke_run / "config.yaml").read_text()
    # DQfD: 8 solved expert episodes stored first and protected, 16 pretraining steps, then 4
    # recovery episodes from the pretrained policy's states and 8 more steps
    demos = next(r for r in records if r["event"] == "demonstrations")
    assert demos["episodes"] == 8 and demos["unsolved"] == 0 and demos["protected"] > 0
    recovery = next(r for r in records if r["event"] == "recovery_demonstrations")
    assert recovery["episodes"] == 4 and recovery["protected"] > demos["protected"]
    assert state["demo_transitions"] == recovery["protected"]
    assert state["pretrain_updates"] == 16 + 8
    assert (smoke_run / "csv/scalars/pretrain/margin.csv").is_file()


def test_resume_restores_identical_counters_and_parameters(smoke_run: Path, tmp_path: Path):
    saved = load_checkpoint(smoke_run)
    cfg = compose_train("experiment=smoke", f"resume={smoke_run}")
    trainer = Trainer(cfg, tmp_path / "resumed")
    now = trainer.state_dict()
    for key in (
        "agent_steps",
        "env_steps",
        "updates",
        "batches",
        "episodes",
        "stage",
        "stage_agent_steps",
        "stage_updates",
        "collector_generation",
        "update_carry",
        "demo_transitions",
        "pretrain_updates",
    ):
        assert now["state"][key] == saved["state"][key], key
    for part in ("model", "target", "actor"):
        for name, value in saved[part].items():
            assert torch.equal(now[part][name], value), (part, name)
    assert now["optimizer"]["state"].keys() == saved["optimizer"]["state"].keys()
    for i, st in saved["optimizer"]["state"].items():
        assert torch.equal(now["optimizer"]["state"][i]["exp_avg"], st["exp_avg"])
    assert trainer._beta_state == saved["beta_scheduler"]
    assert torch.equal(now["rng"]["torch"], saved["rng"]["torch"])
    trainer.logger.close()


def test_resume_continues_the_run(smoke_run: Path, tmp_path: Path):
    saved = load_checkpoint(smoke_run)["state"]
    cfg = compose_train("experiment=smoke", f"resume={smoke_run}", "total_agent_steps=2048")
    Trainer(cfg, tmp_path / "b").run()
    state = load_checkpoint(tmp_path / "b")["state"]
    assert state["agent_steps"] >= 2048 > saved["agent_steps"]
    assert state["updates"] > saved["updates"]
    assert state["collector_generation"] == saved["collector_generation"] + 1
    events = [json.loads(line)["event"] for line in (tmp_path / "b" / "events.jsonl").open()]
    assert events[:2] == ["resumed", "stage_resume"]


def test_multirun_gives_each_job_its_own_outputs(tmp_path: Path):
    sweep = tmp_path / "sweep"
    run_train(
        tmp_path,
        "-m",
        "experiment=smoke",
        "seed=0,1",
        "collector=single",
        "total_agent_steps=256",
        f"hydra.sweep.dir={sweep}",
    )
    for job, seed in (("0", 0), ("1", 1)):
        assert (sweep / job / "last.pt").is_file()
        assert (sweep / job / "csv" / "scalars" / "train" / "agent_steps.csv").is_file()
        assert load_checkpoint(sweep / job)["config"]["seed"] == seed


def _random_policy(td):
    td.set(("agents", "action"), torch.randint(0, 5, td.get(("agents", "done")).shape[:-1]))
    return td


@pytest.mark.parametrize("seed", [int(os.environ.get("PANAMA_LEARN_SEED", 0))])
def test_learning_beats_random_on_a_tiny_map(tmp_path: Path, seed: int):
    """Empty 8x8, one agent, 24 steps: the greedy policy reaches the goal far more often."""
    torch.manual_seed(0)
    cfg = compose_train(
        "experiment=smoke",
        "total_agent_steps=16384",
        "optim.lr=1e-3",
        "algo.replay_ratio=2",
        "algo.batch_size=64",
        "algo.eps_anneal_agent_steps=4096",
        "buffer.beta_anneal_updates=500",
        "curriculum.eval_interval_agent_steps=2048",
        "curriculum.threshold=1.0",
        "curriculum.eval_episodes=32",
        f"seed={seed}",
    )
    state = Trainer(cfg, tmp_path / "run").run()
    policy, env_cfg = load_policy(tmp_path / "run")
    assert env_cfg.map == "empty-8-8" and env_cfg.num_agents == 1
    env = make_env(env_cfg, batch_size=[64], seed=12345)  # held-out: neither train nor eval
    trained = greedy_evaluation(policy, env, seed=12345)["success"]
    random = greedy_evaluation(_random_policy, env, seed=12345)["success"]
    print(f"greedy success {trained:.2f} vs random {random:.2f}; {state.graduations}")
    assert trained >= 0.8, (trained, state)
    assert random <= 0.5 and trained >= random + 0.4, (trained, random)


def test_cli_resume_then_ctrl_c_stops_workers_and_saves(smoke_run: Path, tmp_path: Path):
    """``resume=`` from the command line, then SIGINT to the whole process group (a terminal's
    Ctrl-C): the run continues the smoke run's counters, stops cleanly, rc 0, no orphans."""
    run_dir = tmp_path / "run"
    env = {**os.environ, "WANDB_MODE": "offline"}
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "panama.train",
            "experiment=smoke",
            f"resume={smoke_run}",
            "total_agent_steps=100000000",
            f"hydra.run.dir={run_dir}",
        ],
        cwd=tmp_path,
        env=env,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 120
        while not (run_dir / "csv" / "scalars" / "train" / "loss.csv").is_file():
            assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read()
            time.sleep(0.2)
        os.killpg(proc.pid, signal.SIGINT)
        rc = proc.wait(timeout=60)
        assert rc == 0, proc.stderr.read()[-3000:]
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    events = [json.loads(line)["event"] for line in (run_dir / "events.jsonl").open()]
    assert events[0] == "resumed" and events[-1] == "interrupted"
    before, after = load_checkpoint(smoke_run)["state"], load_checkpoint(run_dir)["state"]
    assert after["updates"] > before["updates"] and after["agent_steps"] > before["agent_steps"]
    deadline = time.monotonic() + 15  # workers and the resource tracker wind down
    while (left := session_members(proc.pid)) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not left, left


def test_errors_in_the_loop_shut_workers_down(tmp_path: Path, monkeypatch):
    cfg = compose_train("experiment=smoke")
    trainer = Trainer(cfg, tmp_path / "run")
    calls = {"n": 0}
    original = trainer.train_iteration

    def failing(batch):
        calls["n"] += 1
        if calls["n"] == 3:
            raise RuntimeError("boom")
        return original(batch)

    monkeypatch.setattr(trainer, "train_iteration", failing)
    with pytest.raises(RuntimeError, match="boom"):
        trainer.run()
    assert not multiprocessing.active_children()
    assert (tmp_path / "run" / "last.pt").is_file()


def test_a_stage_out_of_budget_moves_on_and_says_so(tmp_path: Path):
    # no demonstrations and an evaluation interval past the budget: stage 0 cannot graduate
    cfg = compose_train("experiment=smoke", "demos.enabled=false", "total_agent_steps=0",
                        "curriculum.stop_stage=-1", "curriculum.max_stage_agent_steps=512",
                        "curriculum.advance_on_budget=true",
                        "curriculum.eval_interval_agent_steps=100000")
    state = Trainer(cfg, tmp_path / "run").run()
    records = [json.loads(line) for line in (tmp_path / "run" / "events.jsonl").open()]
    events = [r["event"] for r in records]
    assert events == ["stage_start", "budget_spent", "stage_start", "run_end"]
    spent = records[1]
    assert spent["stage"] == 0 and spent["stage_agent_steps"] >= 512
    assert records[2]["agent_steps"] == spent["agent_steps"]  # stage 1 starts where 0 ended
    assert records[3]["reason"] == "budget" and state.stage == 1 and not state.graduations
    rows = stage_rows(tmp_path / "run")
    assert [r["outcome"] for r in rows] == ["budget", "open"]  # the last stage: the run ended
    assert rows[0]["agent_steps"] == spent["agent_steps"] and rows[0]["updates"] == spent["updates"]
    assert rows[1]["agent_steps"] == records[3]["agent_steps"] - spent["agent_steps"]
