"""``executor=ray``: every job a Ray task; rows identical to the serial run's for the same seeds
(planners and a learned policy), a job that raises or whose worker dies costs only its own rows,
and the command line runs on a private local cluster."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

import panama.evaluation.runner as runner
from panama.evaluation.config import EvalConfig
from panama.evaluation.policies import resolve_policies
from panama.evaluation.runner import make_jobs, run_evaluation, run_job, run_jobs

pytest.importorskip("ray")

REPO = Path(__file__).resolve().parents[2]
TIMING = {"wall_s", "step_wall_s", "first_solution_s"}
SMALL = {
    "instances": {"family": "empty-8-8", "count": 2},
    "agents": [2, 3],
    "max_steps": 40,
    "seeds": [0, 1],
    "progress": False,
    "plots": False,
    "animations": 0,
}


def _rows(run) -> list[dict]:
    """Rows without timings; NaN (an unsolved run's makespan) as a string, so equal rows compare
    equal."""
    def same(v):
        return "nan" if isinstance(v, float) and math.isnan(v) else v
    return [{k: same(v) for k, v in r.as_dict().items() if k not in TIMING} for r in run.rows]


def test_ray_rows_equal_the_serial_rows(ray_cluster, tmp_path: Path):
    cfg = dict(SMALL, policies=["pibt", "lacam", "panama"], network=[False, True])
    serial = run_evaluation(EvalConfig(**cfg), tmp_path / "serial")
    on_ray = run_evaluation(EvalConfig(**cfg, executor="ray"), tmp_path / "ray")
    assert len(serial.rows) == 2 * 2 * 3 * 2 * 2  # instances x N x policies x seeds x network
    assert _rows(on_ray) == _rows(serial)
    assert all(r.valid for r in on_ray.rows if r.solved)
    assert (tmp_path / "ray" / "results.csv").is_file()


def _fail_some(job):
    if job.index == 1:
        os.kill(os.getpid(), signal.SIGKILL)  # this worker dies, and so does the rerun
    if job.index == 2:
        raise ValueError("bad instance")
    return run_job(job)


def test_a_failing_job_or_a_dead_worker_costs_only_its_own_rows(ray_cluster):
    from ray import cloudpickle  # ship _fail_some itself: workers cannot import test modules

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    cfg = EvalConfig(**dict(SMALL, policies=["pibt"], seeds=[0]))
    jobs = make_jobs(cfg, runner.build_instances(cfg), resolve_policies(["pibt"]))[:4]
    seen = []
    results = run_jobs(jobs, workers=2, progress=False, job_fn=_fail_some, executor="ray",
                       on_result=seen.append)
    assert [r.index for r in results] == [0, 1, 2, 3] and len(seen) == 4
    assert all("worker died:" in row.error and "(also when rerun)" in row.error
               for row in results[1].rows), results[1].rows
    assert all(row.error == "job failed: ValueError: bad instance" for row in results[2].rows)
    for r in (results[0], results[3]):
        assert all(row.solved and not row.error for row in r.rows)
    assert ray_cluster.is_initialized()  # the cluster survives its workers


def test_cli_evaluates_planners_on_a_private_cluster(tmp_path: Path):
    env = {**os.environ, "OMP_NUM_THREADS": "1",
           "RAY_TMPDIR": tempfile.mkdtemp(prefix="r", dir="/tmp"),
           "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    env.pop("RAY_ADDRESS", None)
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "panama.evaluate", "policies=[pibt,lacam]", "executor=ray",
         "ray.num_cpus=2", "instances.family=empty-8-8", "instances.count=2", "agents=[3]",
         "time_limit_s=1", "animations=0", "plots=false", "progress=false", f"out_dir={out}"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=240,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "validation: 4/4 solutions valid" in proc.stdout
    summary = (out / "summary.md").read_text()
    assert "| empty-8-8 | 3 | lacam | off | 2 | 100% |" in summary
    assert "| empty-8-8 | 3 | pibt | off | 2 | 100% |" in summary
