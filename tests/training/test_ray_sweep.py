"""Sweeps on Ray: ``-m hydra/launcher=ray_local`` runs each job as a Ray task on a private
local cluster, each job in its own run dir with its own overrides."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
import yaml

from panama.utils.ray_runtime import SINGLE_NODE_ENV

pytest.importorskip("hydra_plugins.hydra_ray_launcher")

REPO = Path(__file__).resolve().parents[2]


def test_a_two_seed_sweep_runs_each_job_in_its_own_dir(tmp_path: Path):
    env = {**os.environ, "WANDB_MODE": "offline", "OMP_NUM_THREADS": "1",
           "RAY_TMPDIR": tempfile.mkdtemp(prefix="r", dir="/tmp"),
           SINGLE_NODE_ENV: "0",  # the launcher's own ray.init: node address 127.0.0.1 too
           "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    env.pop("RAY_ADDRESS", None)
    sweep = tmp_path / "sweep"
    proc = subprocess.run(
        [sys.executable, "-m", "panama.train", "-m", "hydra/launcher=ray_local",
         "hydra.launcher.ray.init.num_cpus=2", "experiment=smoke", "collector=single",
         "seed=0,1", "total_agent_steps=256", f"hydra.sweep.dir={sweep}"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900,  # a hang guard
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "Ray Launcher is launching 2 jobs" in proc.stdout + proc.stderr
    for job in (0, 1):
        run = sweep / str(job)
        assert yaml.safe_load((run / "config.yaml").read_text())["seed"] == job
        last = json.loads((run / "events.jsonl").read_text().splitlines()[-1])
        assert last["event"] == "run_end" and last["agent_steps"] == 256
