"""``collector=ray``: workers are Ray actors that get weights and epsilon only when pushed, give
their CPUs back when shut down, report a failing env with its message; and the command line
trains, stops on Ctrl-C and resumes with them."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
import torch
from procs import processes

from panama.env import EnvConfig
from panama.models import (
    ObservationShape,
    QNetConfig,
    build_qnet,
    make_exploration,
    make_qvalue_policy,
)
from panama.training.checkpoint import load_checkpoint
from panama.training.collector import (
    CollectorConfig,
    close_collector,
    make_collector,
    push_weights,
)

pytest.importorskip("ray")

TINY = EnvConfig(map="empty-8-8", num_agents=2, max_steps=6, map_pool_size=1)
SMALL_NET = QNetConfig(conv_channels=[8], conv_strides=[2], vector_hidden=[16], head_hidden=[16])
RAY_CFG = CollectorConfig(kind="ray", num_workers=2, envs_per_worker=4, frames_per_batch=24)
REPO = Path(__file__).resolve().parents[2]


def _free_cpus(ray, want: float, timeout_s: float = 20.0) -> float:
    deadline = time.monotonic() + timeout_s
    while (free := ray.available_resources().get("CPU", 0.0)) != want:
        if time.monotonic() > deadline:
            break
        time.sleep(0.2)
    return free


def test_ray_workers_act_on_pushed_weights_only_and_release_their_cpus(ray_cluster):
    policy = make_qvalue_policy(build_qnet(SMALL_NET, ObservationShape()))
    actor, egreedy = make_exploration(policy, eps_init=0.0, eps_end=0.0)
    egreedy.eps.fill_(0.0)
    head = policy[0].module.q_out
    with torch.no_grad():  # greedy and action 1 always best in the workers' copy
        head.weight.zero_()
        head.bias.copy_(torch.tensor([0.0, 9.0, 0.0, 0.0, 0.0]))
    col = make_collector(RAY_CFG, TINY, actor, seeds=[1, 2])
    try:
        assert _free_cpus(ray_cluster, 0.0) == 0.0  # one CPU per actor
        it = iter(col)
        first = next(it)
        assert first.batch_size == torch.Size([4, 6])  # (B, frames / B) of one worker
        assert (first.get(("agents", "action")) == 1).all()
        with torch.no_grad():  # the learner changes its mind: action 3, not pushed yet
            head.bias.copy_(torch.tensor([0.0, 0.0, 0.0, 9.0, 0.0]))
        unpushed = [next(it).get(("agents", "action")) for _ in range(3)]
        assert all((a == 1).all() for a in unpushed)
        push_weights(col, actor)
        after = [next(it).get(("agents", "action")) for _ in range(4)]
        assert (after[-1] == 3).all()  # each actor picks it up with its next batch
        egreedy.eps.fill_(1.0)  # epsilon travels the same way: only with a push
        assert all((next(it).get(("agents", "action")) == 3).all() for _ in range(3))
        push_weights(col, actor)
        explored = [next(it).get(("agents", "action")) for _ in range(4)]
        assert (explored[-1] == 3).float().mean() < 0.6  # uniform: about 1 in 5
    finally:
        close_collector(col)
    assert _free_cpus(ray_cluster, 2.0) == 2.0


def test_a_failing_ray_worker_env_ends_with_its_message(ray_cluster):
    actor = make_exploration(make_qvalue_policy(build_qnet(SMALL_NET, ObservationShape())))[0]
    bad = EnvConfig(map="empty-4-4", num_agents=20, max_steps=10, map_pool_size=1)
    with pytest.raises(Exception, match="20 agents need"):
        make_collector(RAY_CFG, bad, actor, seeds=[1, 2])
    assert _free_cpus(ray_cluster, 2.0) == 2.0


def _train(run_dir: Path, ray_tmp: str, *overrides: str) -> subprocess.Popen:
    env = {**os.environ, "WANDB_MODE": "offline", "OMP_NUM_THREADS": "1", "RAY_TMPDIR": ray_tmp,
           "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    env.pop("RAY_ADDRESS", None)
    cmd = [sys.executable, "-m", "panama.train", "experiment=smoke", "collector=ray",
           "ray.num_cpus=2", f"hydra.run.dir={run_dir}", *overrides]
    return subprocess.Popen(cmd, cwd=run_dir.parent, env=env, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def _finish(proc: subprocess.Popen, timeout_s: float) -> str:
    try:
        _, err = proc.communicate(timeout=timeout_s)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return err


def _left_behind(sid: int, ray_tmp: str, timeout_s: float = 20.0) -> list[str]:
    """Processes of the run's session or of its Ray temp dir still alive after it ended."""
    deadline = time.monotonic() + timeout_s
    while True:
        left = [cmd for s, cmd in processes() if s == sid or ray_tmp in cmd]
        if not left or time.monotonic() > deadline:
            return left
        time.sleep(0.3)


def test_cli_trains_on_ray_stops_on_ctrl_c_and_resumes(tmp_path: Path):
    ray_tmp = tempfile.mkdtemp(prefix="r", dir="/tmp")  # Ray's socket paths must stay short
    run, resumed = tmp_path / "run", tmp_path / "resumed"
    proc = _train(run, ray_tmp, "total_agent_steps=100000000")
    deadline = time.monotonic() + 150
    while not (run / "csv" / "scalars" / "train" / "loss.csv").is_file():
        assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read()[-3000:]
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGINT)  # a terminal's Ctrl-C reaches the whole group
    err = _finish(proc, 90)
    assert proc.returncode == 0, err[-3000:]
    events = [json.loads(line)["event"] for line in (run / "events.jsonl").open()]
    assert events[-1] == "interrupted"
    assert not _left_behind(proc.pid, ray_tmp)
    stopped = load_checkpoint(run)["state"]["agent_steps"]

    again = _train(resumed, ray_tmp, f"resume={run}", f"total_agent_steps={stopped + 512}")
    err = _finish(again, 150)
    assert again.returncode == 0, err[-3000:]
    ends = [json.loads(line) for line in (resumed / "events.jsonl").open()]
    assert ends[0]["event"] == "resumed" and ends[-1]["event"] == "run_end"
    assert ends[-1]["reason"] == "total" and ends[-1]["agent_steps"] >= stopped + 512
    assert not _left_behind(again.pid, ray_tmp)



def test_the_weight_sync_wait_is_extended_never_shortened():
    from datetime import timedelta

    from torchrl.weight_update import _ray as sync

    from panama.utils.compat import extend_ray_connect_timeout

    before = sync._DIST_TIMEOUT
    try:
        sync._DIST_TIMEOUT = timedelta(seconds=60)
        assert extend_ray_connect_timeout(600)
        assert timedelta(seconds=600) == sync._DIST_TIMEOUT
        extend_ray_connect_timeout(30)  # a shorter wait is not applied
        assert timedelta(seconds=600) == sync._DIST_TIMEOUT
    finally:
        sync._DIST_TIMEOUT = before
