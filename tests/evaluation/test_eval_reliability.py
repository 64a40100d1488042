"""An evaluation loses nothing: every policy is checked before the first job, results are
journaled as jobs finish, a dead worker costs only its own job, ``resume=<dir>`` continues an
interrupted run, and workers die with the evaluation."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from procs import kill_all, sigkill_leaves_none

import panama.evaluation.runner as runner
from panama.evaluation.config import EvalConfig
from panama.evaluation.instances import generated_instances, scenario_instances
from panama.evaluation.jobs import job_digest
from panama.evaluation.journal import Journal
from panama.evaluation.policies import resolve_policies
from panama.evaluation.reports import read_csv
from panama.evaluation.runner import make_jobs, run_evaluation, run_job, run_jobs
from panama.maps import MapFormatError, empty_map, save_map

REPO = Path(__file__).resolve().parents[2]
TINY = {
    "policies": ["pibt", "independent"],
    "instances": {"family": "empty-8-8", "count": 2},
    "agents": [2, 3],
    "max_steps": 40,
    "progress": False,
    "plots": False,
    "animations": 0,
    "link_metrics": False,
}


def _key(row) -> tuple:
    return (row.policy, row.instance, row.seed, row.solved, row.valid, row.sum_of_costs,
            row.error)


def test_a_bad_checkpoint_stops_the_run_before_the_first_job(tmp_path: Path):
    bad = tmp_path / "broken.pt"
    bad.write_bytes(b"PK\x03\x04 half a zip")
    cfg = EvalConfig(**{**TINY, "policies": ["pibt", str(bad)]})
    with pytest.raises(ValueError, match=r"policy 'broken' \(.*broken\.pt\) cannot be loaded: "
                       r".*broken\.pt: not a readable checkpoint"):
        run_evaluation(cfg, tmp_path / "out")
    assert not (tmp_path / "out").exists()  # nothing ran


def test_duplicate_starts_in_a_scenario_are_refused_not_blamed_on_the_planner(tmp_path: Path):
    save_map(empty_map(8, 8), tmp_path / "m.map")
    (tmp_path / "dup.scen").write_text(
        "version 1\n0\tm.map\t8\t8\t1\t1\t5\t5\t1\n0\tm.map\t8\t8\t1\t1\t6\t6\t1\n"
    )
    with pytest.raises(MapFormatError, match=r"dup\.scen:3: agent 1 start"):
        scenario_instances([tmp_path / "dup.scen"], [2])


def _die_on_job_1(job):
    if job.index == 1:
        os.kill(os.getpid(), signal.SIGKILL)
    return run_job(job)


def test_a_dead_worker_costs_only_its_own_job():
    cfg = EvalConfig(**TINY)
    jobs = make_jobs(cfg, runner.build_instances(cfg), resolve_policies(["pibt"]))[:4]
    run_job(jobs[0])  # compile the planner here: forked workers inherit it
    seen = []
    results = run_jobs(jobs, workers=2, progress=False, job_fn=_die_on_job_1,
                       start_method="fork", on_result=seen.append)
    assert [r.index for r in results] == [0, 1, 2, 3] and len(seen) == 4
    dead = results[1]
    assert dead.retry and all(not r.solved for r in dead.rows)
    assert all("worker died: worker killed by SIGKILL" in r.error for r in dead.rows), dead.rows
    for r in (results[0], results[2], results[3]):
        assert not r.retry and all(row.solved for row in r.rows)


class _Interrupt:
    """run_job that stops the run (as Ctrl-C would) when it reaches job ``at``."""

    def __init__(self, at: int) -> None:
        self.at, self.ran = at, []

    def __call__(self, job):
        if job.index == self.at:
            raise KeyboardInterrupt
        self.ran.append(job.index)
        return run_job(job)


def test_resume_continues_an_interrupted_evaluation(tmp_path: Path, monkeypatch):
    full = run_evaluation(EvalConfig(**TINY), tmp_path / "full")
    assert len(full.rows) == 8  # 2 policies x 2 N x 2 instances
    first = _Interrupt(at=5)
    monkeypatch.setattr(runner, "run_job", first)
    with pytest.raises(KeyboardInterrupt):
        run_evaluation(EvalConfig(**TINY), tmp_path / "cut")
    assert not (tmp_path / "cut" / "results.csv").exists()
    kept = Journal(tmp_path / "cut").finished()
    assert len(kept) == 5 and sum(len(rows) for rows, _ in kept.values()) == 5
    # a new run in another dir reads the cut one's journal and runs only what is left
    second = _Interrupt(at=-1)
    monkeypatch.setattr(runner, "run_job", second)
    resumed = run_evaluation(EvalConfig(**TINY, resume=str(tmp_path / "cut")), tmp_path / "next")
    assert second.ran == [5, 6, 7]
    assert [_key(r) for r in resumed.rows] == [_key(r) for r in full.rows]
    assert [_key(r) for r in read_csv(tmp_path / "next" / "results.csv")] == [
        _key(r) for r in full.rows
    ]
    assert len(resumed.solutions) == 8 and (tmp_path / "next" / "paths.npz").is_file()
    # ... and continuing in the cut dir itself works too (its journal grows in place)
    third = _Interrupt(at=-1)
    monkeypatch.setattr(runner, "run_job", third)
    cfg = EvalConfig(**TINY, resume=str(tmp_path / "cut"))
    assert [_key(r) for r in run_evaluation(cfg, tmp_path / "cut").rows] == [
        _key(r) for r in full.rows
    ]
    assert third.ran == [5, 6, 7] and len(Journal(tmp_path / "cut").finished()) == 8
    with pytest.raises(FileNotFoundError, match=r"no partial/results\.csv"):
        run_evaluation(EvalConfig(**TINY, resume=str(tmp_path)), tmp_path / "x")


def test_the_row_a_kill_cut_short_is_dropped(tmp_path: Path):
    cfg = EvalConfig(**TINY)
    jobs = make_jobs(cfg, runner.build_instances(cfg), resolve_policies(["independent"]))[:2]
    journal = Journal(tmp_path)
    journal.start()
    for job in jobs:
        result = run_job(job)
        journal.record(runner.job_digest(job), result.rows, result.solutions)
    with open(journal.csv, "a") as fh:
        fh.write("empty-8-8,empty-8-8-gen-0,2,pib")  # a kill in the middle of a row
    assert len(Journal(tmp_path).finished()) == 2
    journal.start(keep=True)
    assert journal.csv.read_bytes().endswith(b"\n")


POOL_SCRIPT = """
import sys, time
from panama.evaluation.pool import make_pool
pool = make_pool(2, "fork")
futures = [pool.submit(time.sleep, 60) for _ in range(2)]
time.sleep(1.0)
print(" ".join(str(p) for p in pool._processes), flush=True)
time.sleep(60)
"""


def test_evaluation_workers_die_with_the_evaluation(tmp_path: Path):
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen([sys.executable, "-c", POOL_SCRIPT], stdout=subprocess.PIPE,
                            text=True, env=env, cwd=tmp_path)
    workers: list[int] = []
    try:
        workers = [int(p) for p in proc.stdout.readline().split()]
        assert len(workers) == 2
        left = sigkill_leaves_none(proc, workers)
        assert not left, f"evaluation workers {left} outlived their parent"
    finally:
        kill_all(proc, workers)


def test_generated_instances_are_what_the_digest_names():
    a = generated_instances("empty-8-8", [2], count=1, seed=0)
    b = generated_instances("empty-8-8", [2], count=1, seed=1)
    cfg = EvalConfig(**TINY)
    ja, jb = (make_jobs(cfg, x, resolve_policies(["pibt"]))[0] for x in (a, b))
    assert runner.job_digest(ja) != runner.job_digest(jb)
    assert runner.job_digest(ja) == runner.job_digest(make_jobs(cfg, a, resolve_policies(["pibt"]))[0])


def test_resume_composes_from_the_command_line():
    from hydra import compose, initialize_config_module
    from omegaconf import OmegaConf

    import panama.evaluate  # noqa: F401  (registers the evaluate_schema structured config)

    with initialize_config_module(config_module="panama.conf", version_base="1.3"):
        cfg = OmegaConf.to_object(compose(config_name="evaluate", overrides=["resume=runs/x"]))
    assert cfg.resume == "runs/x"


def _policy_file(path: Path, seed: int) -> None:
    from panama.env import EnvConfig
    from panama.models import QNetConfig, build_qnet
    from panama.training.checkpoint import model_payload

    torch.manual_seed(seed)
    env = EnvConfig(map="empty-8-8", num_agents=2, fov_radius=2)
    qnet = build_qnet(QNetConfig(conv_channels=[4], conv_strides=[2]), env.observation_shape)
    torch.save(model_payload(QNetConfig(conv_channels=[4], conv_strides=[2]), env)
               | {"model": qnet.state_dict()}, path)


def test_a_resume_never_reuses_the_results_of_other_weights_at_the_same_path(tmp_path: Path):
    """A policy shipped again under its name, or a checkpoint a later run overwrote, is not
    the policy the journal ran: its jobs get other names (planners keep theirs)."""
    file = tmp_path / "policy.pt"
    _policy_file(file, seed=0)
    cfg = EvalConfig(**TINY)
    instances = runner.build_instances(cfg)

    def digests() -> list[str]:
        policies = resolve_policies([str(file), f"{file}_cs", "pibt"])
        return [job_digest(j) for j in make_jobs(cfg, instances, policies)[::2]]

    before = digests()
    assert digests() == before  # the same file: the same names
    _policy_file(file, seed=1)
    after = digests()
    assert after[0] != before[0] and after[1] != before[1]  # learned, raw and shielded
    assert after[2] == before[2]  # the planner's job is the same job
