"""A run never hangs, never leaves orphans, never resumes into another config silently, and
never mistakes a foreign file for a checkpoint."""

from __future__ import annotations

import json
import logging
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
from procs import children, kill_all, sigkill_leaves_none

import panama.train  # noqa: F401  (registers the train_schema structured config)
import panama.training.collector as collector_module
from panama.env import EnvConfig
from panama.models import (
    ObservationShape,
    QNetConfig,
    build_qnet,
    make_exploration,
    make_qvalue_policy,
)
from panama.training import Trainer, load_policy
from panama.training.checkpoint import (
    FORMAT_MARKER_KEY,
    CheckpointError,
    initial_weights,
    load_checkpoint,
    save_atomic,
)
from panama.training.collector import CollectorConfig, make_collector
from panama.training.config import training_env
from panama.training.config_check import replaced_env_fields
from panama.training.loss import AlgoConfig
from panama.training.resume import read_resume
from panama.training.stage_setup import check_stage_envs

REPO = Path(__file__).resolve().parents[2]
FIXTURES = Path(__file__).parent / "fixtures"
BAD_STAGE = "curriculum.stages=[{name:x,map:empty-4-4,num_agents:20,max_steps:10}]"
SMOKE = ("experiment=smoke", "logger.backends=[csv]")


def compose_train(*overrides: str):
    with initialize_config_module(config_module="panama.conf", version_base="1.3"):
        return OmegaConf.to_object(compose(config_name="config", overrides=list(overrides)))


def _env() -> dict[str, str]:
    return {**os.environ, "WANDB_MODE": "offline", "OMP_NUM_THREADS": "1",
            "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}


# ----------------------------------------------------------------- 1: no hang on a bad stage
def test_every_stage_is_checked_before_any_worker(tmp_path: Path, caplog):
    cfg = compose_train(*SMOKE, BAD_STAGE, "env.num_agents=3")
    refusal = (r"curriculum.stages\[0\] \(x: map=empty-4-4, num_agents=20\) cannot run: .*20 "
               r"agents need 20 distinct")
    with caplog.at_level(logging.WARNING, "panama.training"), pytest.raises(ValueError, match=refusal):
        Trainer(cfg, tmp_path / "run")
    assert not (tmp_path / "run").exists()  # failed before the run dir was made
    # the env override every stage replaces is reported, not dropped without a word
    assert any("env.num_agents=3 has no effect" in r.message for r in caplog.records)
    assert replaced_env_fields(training_env(), training_env()) == []
    assert len(check_stage_envs(compose_train(*SMOKE))) == 1  # stop_stage 0: one stage


def test_issue_command_ends_with_the_workers_error_within_seconds(tmp_path: Path):
    """The issue's command with the learner-side check switched off, so a collector worker
    meets the bad stage first: the run must end with its message and exit code 1, not hang."""
    script = (
        "import sys, panama.training.trainer as t\n"
        "t.check_run = lambda cfg: []  # let the workers find the bad stage\n"
        "from panama.train import main\n"
        "sys.argv[0] = 'panama.train'\n"
        "main()\n"
    )
    t0 = time.monotonic()
    proc = subprocess.Popen(
        [sys.executable, "-c", script, *SMOKE, "demos=disabled", BAD_STAGE,
         f"hydra.run.dir={tmp_path / 'run'}"],
        cwd=tmp_path, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        start_new_session=True,
    )
    try:
        out, _ = proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 1, out[-3000:]
    assert "20 agents need 20 distinct free cells" in out and "Worker traceback" in out
    assert time.monotonic() - t0 < 75


def _actor():
    net = QNetConfig(conv_channels=[8], conv_strides=[2], vector_hidden=[16], head_hidden=[16])
    return make_exploration(make_qvalue_policy(build_qnet(net, ObservationShape())), 1.0, 0.0)[0]


def test_a_worker_failing_at_start_leaves_no_scheme_for_interpreter_exit(monkeypatch):
    """The exit hang came from a half-built collector whose weight-sync scheme shut down only
    at interpreter exit; the guard shuts it (and the workers) down while the error travels."""
    seen = []
    dismantle = collector_module.dismantle

    def record(col, *args, **kwargs):
        seen.append(col)
        dismantle(col, *args, **kwargs)

    monkeypatch.setattr(collector_module, "dismantle", record)
    cfg = CollectorConfig(kind="async", num_workers=2, envs_per_worker=2, frames_per_batch=4,
                          start_method="fork")
    bad = EnvConfig(map="empty-4-4", num_agents=20, max_steps=10, map_pool_size=1)
    with pytest.raises(ValueError, match="20 agents need"):
        make_collector(cfg, bad, _actor(), seeds=[1, 2])
    (col,) = seen
    schemes = col._weight_sync_schemes
    assert schemes and all(s._is_shutdown for s in schemes.values())
    assert not multiprocessing.active_children()


# ------------------------------------------------------------- 2: workers die with the learner
def test_sigkill_of_the_trainer_leaves_no_worker(tmp_path: Path):
    run_dir = tmp_path / "run"
    proc = subprocess.Popen(
        [sys.executable, "-m", "panama.train", *SMOKE, "demos=disabled",
         "total_agent_steps=100000000", "checkpoint.interval_agent_steps=0",
         f"hydra.run.dir={run_dir}"],
        cwd=tmp_path, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        start_new_session=True,
    )
    workers: list[int] = []
    try:
        deadline = time.monotonic() + 120
        while not (run_dir / "csv" / "scalars" / "train" / "agent_steps.csv").is_file():
            assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read()
            time.sleep(0.2)
        workers = children(proc.pid)
        assert len(workers) >= 2, workers  # two collector workers (and maybe a tracker)
        left = sigkill_leaves_none(proc, workers)
        assert not left, f"workers {left} outlived the trainer"
    finally:
        kill_all(proc, workers)


# ------------------------------------------------------- 3: resume checks config and file
@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory) -> Path:
    """A smoke run's checkpoint written at its start (no training needed for these checks)."""
    run = tmp_path_factory.mktemp("ckpt") / "run"
    trainer = Trainer(compose_train(*SMOKE), run)
    trainer.state.wall_s = 1000.0
    trainer.save()
    trainer.logger.close()
    return run / "last.pt"


def test_resume_refuses_another_curriculum_or_model_with_the_keys(checkpoint: Path):
    other = "curriculum.stages=[{name:y,map:empty-8-8,num_agents:2,max_steps:24}]"
    cfg = compose_train(*SMOKE, f"resume={checkpoint}", other, "model.conv_channels=[4,4]",
                        "total_agent_steps=99", "collector.num_workers=1")  # free to change
    with pytest.raises(ValueError, match="differs from the checkpoint's in 4 setting") as err:
        read_resume(cfg.resume, cfg)
    text = str(err.value)
    for line in ("curriculum.stages.length: checkpoint 2, now 1",
                 "curriculum.stages[0].name: checkpoint 'Empty-8x8-1', now 'y'",
                 "curriculum.stages[0].num_agents: checkpoint 1, now 2",
                 "model.conv_channels: checkpoint [8, 16], now [4, 4]",
                 "resume_allow_changes=[curriculum.stages,model.conv_channels]"):
        assert line in text, text
    assert "total_agent_steps" not in text and "collector" not in text


def test_resume_allows_what_resume_allow_changes_names(checkpoint: Path, tmp_path: Path):
    cfg = compose_train(*SMOKE, f"resume={checkpoint}", "algo.eps_end=0.2",
                        "curriculum.max_stage_agent_steps=5000")
    with pytest.raises(ValueError, match=r"algo\.eps_end"):
        read_resume(cfg.resume, cfg)
    cfg = compose_train(*SMOKE, f"resume={checkpoint}", "algo.eps_end=0.2",
                        "curriculum.max_stage_agent_steps=5000",
                        "resume_allow_changes=[algo,curriculum.max_stage_agent_steps]")
    point = read_resume(cfg.resume, cfg)
    default_eps = AlgoConfig().eps_end  # what the checkpoint's run composed
    assert point.notes == [f"changed on purpose: algo.eps_end: {default_eps} -> 0.2",
                           "changed on purpose: curriculum.max_stage_agent_steps: 0 -> 5000"]
    # an allowed model change that does not fit the weights: one readable line, not a dump
    cfg = compose_train(*SMOKE, f"resume={checkpoint}", "model.head_hidden=[8]",
                        "resume_allow_changes=[model]")
    with pytest.raises(CheckpointError, match="its weights do not fit the configured model") as e:
        Trainer(cfg, tmp_path / "r")
    assert len(str(e.value)) < 600 and "TensorDict(" not in str(e.value)


def test_resumed_events_continue_the_wall_clock(checkpoint: Path, tmp_path: Path):
    trainer = Trainer(compose_train(*SMOKE, f"resume={checkpoint}"), tmp_path / "r")
    trainer.logger.close()
    (resumed,) = [json.loads(line) for line in (tmp_path / "r" / "events.jsonl").open()]
    assert resumed["event"] == "resumed" and 1000.0 <= resumed["wall_s"] < 1100.0


def test_foreign_truncated_and_newer_files_name_the_path(checkpoint: Path, tmp_path: Path):
    data = checkpoint.read_bytes()
    cases = {
        "truncated.pt": (data[: len(data) // 2], "not a readable checkpoint"),
        "text.pt": (b"hello\n", "not a readable checkpoint"),
    }
    for name, (content, needle) in cases.items():
        (tmp_path / name).write_bytes(content)
        with pytest.raises(CheckpointError, match=needle) as err:
            load_checkpoint(tmp_path / name)
        assert str(tmp_path / name) in str(err.value)
    torch.save({"weights": torch.zeros(2), "101": 1}, tmp_path / "foreign.pt")
    with pytest.raises(CheckpointError, match=r"foreign\.pt: not a panama checkpoint"):
        load_checkpoint(tmp_path / "foreign.pt")
    payload = load_checkpoint(checkpoint)
    save_atomic(payload | {"format": 2}, tmp_path / "newer.pt")
    with pytest.raises(CheckpointError, match=r"newer\.pt: checkpoint format 2 is newer"):
        load_checkpoint(tmp_path / "newer.pt")
    with pytest.raises(CheckpointError, match=r"foreign\.pt: not a panama checkpoint"):
        load_policy(tmp_path / "foreign.pt")  # evaluation's path reads the same check


def test_checkpoints_from_before_the_marker_still_load(checkpoint: Path, tmp_path: Path):
    payload = load_checkpoint(checkpoint)
    assert payload[FORMAT_MARKER_KEY] == "panama-checkpoint" and payload["format"] == 1
    legacy = {k: v for k, v in payload.items() if k != FORMAT_MARKER_KEY}
    save_atomic(legacy, tmp_path / "legacy" / "last.pt")
    cfg = compose_train(*SMOKE, f"resume={tmp_path / 'legacy'}")
    assert read_resume(cfg.resume, cfg).notes == []
    # a policy written by the code of its day (format 1, no marker; tests/training/fixtures)
    policy, env_cfg = load_policy(FIXTURES / "format1-policy-no-marker.pt")
    assert env_cfg.num_agents >= 1 and policy is not None


def test_a_policy_file_is_no_run_to_resume(checkpoint: Path, tmp_path: Path):
    payload = load_checkpoint(checkpoint)
    keep = ("format", FORMAT_MARKER_KEY, "model_config", "env_config", "model")
    save_atomic({k: payload[k] for k in keep}, tmp_path / "policy.pt")
    cfg = compose_train(*SMOKE, f"resume={tmp_path / 'policy.pt'}")
    with pytest.raises(CheckpointError, match="a policy without the training state"):
        read_resume(cfg.resume, cfg)


# ------------------------------------------------------------ init_from: a fresh run's start
def test_init_from_starts_online_and_target_from_the_checkpoint(checkpoint: Path, tmp_path: Path):
    source = load_checkpoint(checkpoint)["model"]
    with torch.no_grad():  # make the source weights unmistakable
        source = {k: torch.full_like(v, 0.25) if v.is_floating_point() else v
                  for k, v in source.items()}
    payload = load_checkpoint(checkpoint)
    payload["model"] = source
    torch.save(payload, tmp_path / "source.pt")
    trainer = Trainer(compose_train(*SMOKE, f"init_from={tmp_path / 'source.pt'}"), tmp_path / "r")
    for net in (trainer.learner.qnet, trainer.learner.loss.target):
        assert all(torch.equal(v, source[k]) for k, v in net.state_dict().items())
    assert trainer.state.agent_steps == 0 and not trainer.learner.optimizer.state
    trainer.logger.close()
    plain = Trainer(compose_train(*SMOKE), tmp_path / "plain")
    assert not torch.equal(plain.learner.qnet.state_dict()["q_out.bias"], source["q_out.bias"])
    plain.logger.close()


def test_init_from_refuses_another_model_naming_the_keys(checkpoint: Path, tmp_path: Path):
    cfg = compose_train(*SMOKE, f"init_from={checkpoint}", "model.head_hidden=[8]")
    with pytest.raises(CheckpointError, match=r"another model: model\.head_hidden: \[64\] there, "
                       r"\[8\] here"):
        Trainer(cfg, tmp_path / "r")


def test_the_shipped_policy_fits_the_default_model_and_a_network_run_zeroes_its_sinr_input():
    obs = training_env().observation_shape
    off = initial_weights("panama", QNetConfig(), obs)
    on = initial_weights("panama", QNetConfig(), obs, network=True)
    assert set(off) == set(build_qnet(QNetConfig(), ObservationShape()).state_dict())
    first = off["spatial.0.weight"]  # (16, 4, 3, 3): channel 3 is the SINR map
    assert first[:, 3].abs().sum() > 0 and torch.equal(on["spatial.0.weight"][:, 3],
                                                        torch.zeros_like(first[:, 3]))
    assert torch.equal(on["spatial.0.weight"][:, :3], first[:, :3])
    assert all(torch.equal(on[k], v) for k, v in off.items() if k != "spatial.0.weight")


def test_rehearsal_keeps_demonstrations_of_every_earlier_stage(tmp_path: Path):
    two = ("curriculum.stages=[{name:a,map:empty-8-8,num_agents:1,max_steps:24},"
           "{name:b,map:empty-8-8,num_agents:2,max_steps:24}]")
    cfg = compose_train(*SMOKE, two, "curriculum.start_stage=1", "curriculum.stop_stage=1",
                        "demos.rehearsal_episodes=4", "total_agent_steps=64",
                        "collector=single")
    Trainer(cfg, tmp_path / "run").run()
    events = [json.loads(line) for line in (tmp_path / "run" / "events.jsonl").open()]
    own = next(e for e in events if e["event"] == "demonstrations")
    (rehearsed,) = [e for e in events if e["event"] == "rehearsal_demonstrations"]
    assert own["stage"] == 1 and rehearsed["stage"] == 1 and rehearsed["of_stage"] == 0
    assert rehearsed["episodes"] == 4.0 and rehearsed["transitions"] > 0
    # everything so far is protected: the stage's own demonstrations and the rehearsed ones
    assert rehearsed["protected"] == own["protected"] + rehearsed["transitions"]


# --------------------------------------------------------------- settings that name themselves
def test_a_bad_device_names_the_setting_before_the_run_dir_exists(tmp_path: Path):
    cfg = compose_train(*SMOKE, "device=bogus")
    with pytest.raises(ValueError) as err:
        Trainer(cfg, tmp_path / "run")
    assert str(err.value) == ("device must be a torch device: cpu, cuda, cuda:<index> or mps; "
                              "got 'bogus'")
    if not torch.cuda.is_available():
        with pytest.raises(ValueError, match=r"^device='cuda': no CUDA GPU is available on this "
                                             r"machine \(torch.cuda.is_available\(\) is False\); "
                                             r"use device=cpu$"):
            Trainer(compose_train(*SMOKE, "device=cuda"), tmp_path / "run")
    assert not (tmp_path / "run").exists()
