"""A dead collector worker is a failure, not a wait: every wait on a worker (batch, weight-push
acknowledgement, shutdown) checks the workers and has a timeout, and a training run whose
worker is SIGKILLed saves, ends with exit code 1 naming the worker, its signal and how to
resume, and then resumes."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from hydra import compose, initialize_config_module
from omegaconf import OmegaConf
from procs import alive, children, kill_all

import panama.train  # noqa: F401  (registers the train_schema structured config)
from panama.env import EnvConfig
from panama.models import (
    ObservationShape,
    QNetConfig,
    build_qnet,
    make_exploration,
    make_qvalue_policy,
)
from panama.training import Trainer, liveness
from panama.training.checkpoint import load_checkpoint
from panama.training.collector import (
    CollectorConfig,
    close_collector,
    make_collector,
    push_weights,
)

REPO = Path(__file__).resolve().parents[2]
ENV = EnvConfig(map="empty-8-8", num_agents=2, max_steps=10, map_pool_size=1)
KILLED = r"collector worker 1 \(pid \d+\) was killed by signal SIGKILL \(exit code -9\)"


def _actor():
    net = QNetConfig(conv_channels=[8], conv_strides=[2], vector_hidden=[16], head_hidden=[16])
    return make_exploration(make_qvalue_policy(build_qnet(net, ObservationShape())), 1.0, 0.0)[0]


@pytest.fixture
def collector():
    """A 2-worker async collector (fork) that has delivered one batch; torn down afterwards,
    its workers killed whatever the test did to them."""
    cfg = CollectorConfig(kind="async", num_workers=2, envs_per_worker=2, frames_per_batch=8,
                          start_method="fork", worker_timeout_s=3.0)
    actor = _actor()
    col = make_collector(cfg, ENV, actor, seeds=[1, 2])
    pids = [p.pid for p in col.procs]
    it = liveness.batches(col, cfg.worker_timeout_s)
    next(it)
    yield col, actor, it
    for pid in pids:
        if alive(pid):
            os.kill(pid, signal.SIGKILL)
    t0 = time.monotonic()
    close_collector(col)
    assert time.monotonic() - t0 < 12  # shutdown is bounded too


def _kill_later(pid: int, delay_s: float) -> threading.Timer:
    timer = threading.Timer(delay_s, os.kill, (pid, signal.SIGKILL))
    timer.start()
    return timer


def test_push_to_a_dead_worker_raises_at_once(collector):
    col, actor, _ = collector
    os.kill(col.procs[1].pid, signal.SIGKILL)
    col.procs[1].join(5)
    t0 = time.monotonic()
    with pytest.raises(liveness.WorkerDied, match=KILLED + " while the learner was waiting for "
                                                          "a weight push$"):
        push_weights(col, actor)
    assert time.monotonic() - t0 < 2


def test_a_worker_dying_while_the_push_waits_for_its_ack_is_noticed(collector):
    col, actor, _ = collector
    worker = col.procs[1]
    os.kill(worker.pid, signal.SIGSTOP)  # alive (the push goes out) but it will never ack
    _kill_later(worker.pid, 0.5)
    t0 = time.monotonic()
    with pytest.raises(liveness.WorkerDied, match=KILLED + " while the learner was waiting for "
                                                          "the acknowledgement of a weight push"):
        push_weights(col, actor)
    assert time.monotonic() - t0 < 3  # the 3 s timeout was not needed


def test_a_silent_live_worker_times_out(collector):
    col, actor, _ = collector
    os.kill(col.procs[1].pid, signal.SIGSTOP)
    t0 = time.monotonic()
    with pytest.raises(liveness.WorkerHung, match=r"collector worker\(s\) \[1\] sent no "
                                                  r"acknowledgement of a weight push within 3 s "
                                                  r"\(collector.worker_timeout_s\)"):
        push_weights(col, actor)
    assert 2.5 < time.monotonic() - t0 < 6


def test_a_dead_worker_is_named_before_the_next_batch(collector):
    col, _, it = collector
    os.kill(col.procs[1].pid, signal.SIGKILL)
    col.procs[1].join(5)
    with pytest.raises(liveness.WorkerDied, match=KILLED + " while the learner was waiting for "
                                                          "a batch$"):
        next(it)


class _Proc:
    def __init__(self, pid: int, exitcode: int | None) -> None:
        self.pid, self.exitcode, self._closed = pid, exitcode, False

    def is_alive(self) -> bool:
        return self.exitcode is None


class _DyingCollector:
    """What TorchRL's batch wait does when a worker dies during it and another does not stop
    within 0.1 s of its terminate: a raw ValueError that names nobody."""

    def __init__(self) -> None:
        self.procs = [_Proc(100, None), _Proc(101, None)]

    def __iter__(self):
        self.procs[1].exitcode = -9
        raise ValueError("Cannot close a process while it is still running. You should first "
                         "call join() or terminate().")


def test_whatever_torchrl_raises_once_a_worker_died_names_the_worker():
    with pytest.raises(liveness.WorkerDied, match=r"^collector worker 1 \(pid 101\) was killed by "
                                                  r"signal SIGKILL \(exit code -9\) while the "
                                                  r"learner was waiting for a batch$") as err:
        next(liveness.batches(_DyingCollector(), 5.0))
    assert isinstance(err.value.__cause__, ValueError)


class _SilentCollector:
    def __init__(self) -> None:
        self.procs = [_Proc(100, None)]

    def __iter__(self):
        raise RuntimeError("Failed to gather all collector output within 5.0 seconds. Increase "
                           "the MAX_IDLE_COUNT environment variable to bypass this error.")


def test_torchrl_batch_timeout_becomes_worker_hung():
    with pytest.raises(liveness.WorkerHung, match=r"collector worker\(s\) \[0\] sent no batch "
                                                  r"within 5 s \(collector.worker_timeout_s\)"):
        next(liveness.batches(_SilentCollector(), 5.0))


def test_watch_bounds_torchrl_batch_waits(collector):
    from torchrl.collectors import _multi_async, _multi_sync

    assert _multi_async._MAX_IDLE_COUNT == _multi_sync._MAX_IDLE_COUNT == 3  # 3 s in 1 s polls


def test_exit_descriptions():
    assert liveness.describe_exit(-9) == "was killed by signal SIGKILL (exit code -9)"
    assert liveness.describe_exit(-11) == "was killed by signal SIGSEGV (exit code -11)"
    assert liveness.describe_exit(1) == "exited with code 1"
    assert liveness.describe_exit(None) == "is still running"


# ------------------------------------------------------------------------- the whole run
def _env() -> dict[str, str]:
    return {**os.environ, "WANDB_MODE": "offline", "OMP_NUM_THREADS": "1",
            "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}


def test_sigkill_of_a_worker_ends_the_run_with_a_resumable_checkpoint(tmp_path: Path):
    run_dir = tmp_path / "run"
    overrides = ["experiment=smoke", "logger.backends=[csv]", "demos=disabled",
                 "checkpoint.interval_agent_steps=0"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "panama.train", *overrides, "total_agent_steps=100000000",
         f"hydra.run.dir={run_dir}"],
        cwd=tmp_path, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        start_new_session=True,
    )
    workers: list[int] = []
    try:
        deadline = time.monotonic() + 120
        while not (run_dir / "csv" / "scalars" / "train" / "agent_steps.csv").is_file():
            assert proc.poll() is None and time.monotonic() < deadline, proc.stdout.read()
            time.sleep(0.2)
        workers = children(proc.pid)
        victim = max(workers)  # the second collector worker (a resource tracker is older)
        os.kill(victim, signal.SIGKILL)
        t_kill = time.monotonic()
        out, _ = proc.communicate(timeout=60)
        assert time.monotonic() - t_kill < 60
    finally:
        kill_all(proc, workers)
    assert proc.returncode == 1, out[-3000:]
    assert "Traceback" not in out, out[-3000:]  # the message says it all
    assert (f"pid {victim}) was killed by signal SIGKILL (exit code -9) while the learner was "
            "waiting for") in out, out[-3000:]
    assert (f"The run saved its checkpoint to {run_dir / 'last.pt'}; continue it with: python "
            f"-m panama.train <the same overrides> resume={run_dir}") in out, out[-3000:]
    events = [json.loads(line) for line in (run_dir / "events.jsonl").open()]
    assert [e["event"] for e in events if e["event"] == "worker_failed"] == ["worker_failed"]
    saved = load_checkpoint(run_dir)["state"]
    assert saved["agent_steps"] > 0
    # resume= continues from there (in process, a few batches)
    with initialize_config_module(config_module="panama.conf", version_base="1.3"):
        cfg = OmegaConf.to_object(compose(config_name="config", overrides=[
            *overrides, f"resume={run_dir}", f"total_agent_steps={saved['agent_steps'] + 256}"]))
    state = Trainer(cfg, tmp_path / "resumed").run()
    assert state.agent_steps > saved["agent_steps"]


def test_the_worker_named_is_the_one_that_died_not_one_told_to_stop():
    """Worker 0 already shut down cleanly (TorchRL stops the others once one dies), worker 1
    was SIGKILLed: the message names worker 1 and its signal, whatever the order."""
    from types import SimpleNamespace

    def proc(pid: int, alive: bool, code: int | None) -> SimpleNamespace:
        return SimpleNamespace(pid=pid, exitcode=code, is_alive=lambda: alive)

    fake = SimpleNamespace(procs=[proc(10, False, 0), proc(11, False, -9), proc(12, True, None)])
    assert liveness.dead_worker(fake) == (1, 11, -9)
    clean = SimpleNamespace(procs=[proc(10, True, None), proc(11, False, 0)])
    assert liveness.dead_worker(clean) == (1, 11, 0)
    assert liveness.dead_worker(SimpleNamespace(procs=[proc(10, True, None)])) is None
