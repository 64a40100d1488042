"""The evaluation runner end to end: the Hydra command on a real MovingAI scenario slice, the
validation path for invalid solutions, spawned workers, config and instance handling."""

from __future__ import annotations

import csv
import logging
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from panama.evaluation.config import EvalConfig
from panama.evaluation.instances import generated_instances, scenario_instances
from panama.evaluation.reports import read_csv, summarize
from panama.evaluation.runner import outcome_to_row, report_invalid, run_evaluation
from panama.evaluation.types import Outcome, PolicySpec, ResultRow, Settings
from panama.mapf import PlanResult, load_paths, recheck, register_planner

REPO = Path(__file__).resolve().parents[2]
SCEN = "random-32-32-10-random-1.scen"


@pytest.fixture(scope="module")
def cli_run(movingai_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``python -m panama.evaluate`` as a user runs it (results land in Hydra's run dir)."""
    run_dir = tmp_path_factory.mktemp("eval") / "run"
    cmd = [
        sys.executable,
        "-m",
        "panama.evaluate",
        "policies=[pibt,independent]",
        f"scenarios={movingai_dir / 'scen' / SCEN}",
        "agents=[8]",
        "max_steps=300",
        "time_limit_s=2",
        "animation_max_frames=6",
        "progress=false",
        f"hydra.run.dir={run_dir}",
    ]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=240, env=env)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "| random-32-32-10 | 8 | pibt | off | 1 | 100% |" in proc.stdout
    return run_dir


def test_cli_writes_csv_with_the_documented_columns(cli_run: Path):
    with open(cli_run / "results.csv", newline="") as fh:
        records = list(csv.DictReader(fh))
    required = {
        "map",
        "scenario",
        "agents",
        "policy",
        "solved",
        "valid",
        "makespan",
        "sum_of_costs",
        "isr",
        "wall_s",
        "step_wall_s",
        "mean_sinr_db",
        "min_sinr_db",
        "blackout_steps",
    }
    assert required <= set(records[0])
    by_policy = {r["policy"]: r for r in records}
    assert set(by_policy) == {"pibt", "independent"}
    pibt = by_policy["pibt"]
    assert (pibt["map"], pibt["scenario"], pibt["agents"]) == (
        "random-32-32-10",
        "random-32-32-10-random-1",
        "8",
    )
    assert pibt["solved"] == "True" and pibt["valid"] == "True"
    assert float(pibt["sum_of_costs"]) >= float(pibt["soc_lower_bound"]) > 0
    assert float(pibt["min_sinr_db"]) <= float(pibt["mean_sinr_db"])
    # The independent lower bound reaches every goal but its paths may collide.
    assert by_policy["independent"]["reached"] == "True"
    assert float(by_policy["independent"]["sum_of_costs"]) == float(pibt["soc_lower_bound"])


def test_cli_summary_plots_and_animation(cli_run: Path):
    summary = (cli_run / "summary.md").read_text()
    assert "| map | N | policy |" in summary and "validation:" in summary
    for name in ("success_vs_n", "cost_vs_n", "sinr_vs_makespan"):
        png = cli_run / "plots" / f"{name}.png"
        assert Image.open(png).size[0] > 300
    gifs = sorted((cli_run / "animations").glob("*.gif"))
    assert {g.name.split("_")[0] for g in gifs} == {"pibt", "independent"}
    assert Image.open(gifs[0]).n_frames == 6
    assert (cli_run / ".hydra" / "config.yaml").is_file()


def test_cli_paths_reload_and_recheck(cli_run: Path):
    rows = read_csv(cli_run / "results.csv")
    sols = load_paths(cli_run / "paths.npz")
    assert len(sols) == len(rows)
    for row, sol in zip(rows, sols, strict=True):
        assert sol.meta["instance"] == row.instance and sol.meta["policy"] == row.policy
        assert sol.paths.shape == (row.steps + 1, 8, 2)
        assert recheck(sol).ok == (row.valid and row.reached)


def _instance(movingai_dir: Path, n: int = 4):
    return scenario_instances([movingai_dir / "scen" / SCEN], [n])[0]


def test_hand_made_invalid_solution_counts_as_failure(movingai_dir: Path, caplog):
    inst = _instance(movingai_dir)
    spec = PolicySpec("teleport", "planner", "teleport")
    settings = Settings(max_steps=100, time_limit_s=1.0, seed=0, network=False)
    paths = np.stack([inst.starts, inst.goals])  # (2, N, 2): everyone jumps to its goal
    row, sol = outcome_to_row(inst, spec, settings, Outcome(paths, 0.01), link_metrics=False)
    assert row.reached and not row.valid and not row.solved
    assert row.violations > 0 and "jumps" in row.error
    with caplog.at_level(logging.WARNING):
        line = report_invalid([row])
    assert "1 invalid solution(s) counted as failures" in line
    assert any("INVALID solution" in r.message and "teleport" in r.message for r in caplog.records)
    (summary,) = summarize([row])
    assert summary.success == 0.0 and summary.valid == 0.0
    assert not recheck(sol).ok


def _teleport(grid, starts, goals, **_: object) -> PlanResult:
    return PlanResult(np.stack([starts, goals]).astype(np.int64), True, 0.0, 0.0)


def test_runner_rejects_an_invalid_planner(movingai_dir: Path, tmp_path: Path):
    register_planner("teleport", _teleport, overwrite=True)
    cfg = EvalConfig(
        policies=["teleport", "pibt"],
        scenarios=[str(movingai_dir / "scen" / SCEN)],
        agents=[4],
        progress=False,
        plots=False,
        animations=0,
        link_metrics=False,
    )
    run = run_evaluation(cfg, tmp_path)
    rows = {r.policy: r for r in run.rows}
    assert not rows["teleport"].solved and not rows["teleport"].valid
    assert rows["pibt"].solved
    assert "1 invalid solution(s) counted as failures" in (tmp_path / "summary.md").read_text()


def test_spawned_workers_match_the_serial_run(tmp_path: Path):
    base = {
        "policies": ["pibt", "independent"],
        "instances": {"family": "random-16-16-10", "count": 2},
        "agents": [4, 6],
        "progress": False,
        "plots": False,
        "animations": 0,
        "link_metrics": False,
        "save_paths": True,
    }
    serial = run_evaluation(EvalConfig(**base), tmp_path / "serial")
    parallel = run_evaluation(EvalConfig(**base, workers=2), tmp_path / "parallel")
    assert len(serial.rows) == len(parallel.rows) == 8

    def key(r: ResultRow) -> tuple:
        return (r.instance, r.policy, r.solved, r.valid, r.makespan, r.sum_of_costs)

    assert [key(r) for r in serial.rows] == [key(r) for r in parallel.rows]
    for a, b in zip(serial.solutions, parallel.solutions, strict=True):
        np.testing.assert_array_equal(a.paths, b.paths)


def test_config_normalizes_and_checks():
    cfg = EvalConfig(policy="lacam", policies="pibt", agents=8, network="true", seeds=3)
    assert cfg.policies == ["lacam", "pibt"] and cfg.agents == [8]
    assert cfg.network == [True] and cfg.seeds == [3]
    assert cfg.family == "random-32-32-10"  # no scenarios: generated instances
    assert EvalConfig(network=[False, True]).network == [False, True]
    with pytest.raises(ValueError, match="not both"):
        EvalConfig(scenarios=["x.scen"], instances={"family": "room-32-32-4"})
    with pytest.raises(ValueError, match="agents"):
        EvalConfig(agents=[0])


def test_scenario_and_generated_instances(movingai_dir: Path, tmp_path: Path):
    scen = movingai_dir / "scen" / SCEN
    many = scenario_instances([scen], [8, 100000])  # no file has 100000 agents: skipped
    assert [i.key for i in many] == ["random-32-32-10-random-1/n8"]
    explicit = scenario_instances([scen], [8], map_path=str(movingai_dir / "maps"))
    np.testing.assert_array_equal(explicit[0].starts, many[0].starts)
    lonely = tmp_path / "lonely.scen"
    lonely.write_text(scen.read_text())
    with pytest.raises(FileNotFoundError, match="map="):
        scenario_instances([lonely], [8])
    a = generated_instances("room-32-32-4", [8], count=2, seed=5)
    b = generated_instances("room-32-32-4", [4, 8], count=2, seed=5)
    assert [i.scenario for i in a] == ["room-32-32-4-gen-5", "room-32-32-4-gen-6"]
    np.testing.assert_array_equal(a[1].goals, b[3].goals)  # adding N=4 changes nothing


@pytest.mark.parametrize(
    ("overrides", "expect"),
    [
        (
            [],
            {"policies": ["pibt"], "agents": [8], "network": [False], "family": "random-32-32-10"},
        ),
        (
            ["policy=lacam", "agents=16", "network=true", "seeds=[0,1]"],
            {"policies": ["lacam"], "agents": [16], "network": [True], "seeds": [0, 1]},
        ),
        (
            [
                "policies=[lacam,pibt,/tmp/ckpt.pt]",
                "scenarios=../shared/movingai/scen",
                "map=maps/x.map",
                "network=[false,true]",
                "workers=2",
                "time_limit_s=2.5",
            ],
            {
                "policies": ["lacam", "pibt", "/tmp/ckpt.pt"],
                "scenarios": ["../shared/movingai/scen"],
                "map": "maps/x.map",
                "network": [False, True],
                "workers": 2,
                "family": None,
            },
        ),
        (
            ["instances.family=room-32-32-4", "instances.count=3", "agents=[8,16,32]"],
            {"family": "room-32-32-4", "agents": [8, 16, 32]},
        ),
    ],
)
def test_hydra_overrides_compose_into_eval_config(overrides: list[str], expect: dict):
    from hydra import compose, initialize_config_module
    from omegaconf import OmegaConf

    import panama.evaluate  # noqa: F401  (registers the evaluate_schema structured config)

    with initialize_config_module(config_module="panama.conf", version_base="1.3"):
        cfg = OmegaConf.to_object(compose(config_name="evaluate", overrides=overrides))
    assert isinstance(cfg, EvalConfig)
    for name, value in expect.items():
        assert getattr(cfg, name) == value, name
