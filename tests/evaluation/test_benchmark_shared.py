"""The benchmark runner on the team's copy of the POGEMA benchmark (skipped without it): the
horizons are the suites' published ones, the real files run, and the project's LaCAM* finds
the published LaCAM's sums of costs instance by instance.

LaCAM* runs on a work budget (a fixed number of refiner steps), not a clock, so the result is
the same on a busy CI machine and an idle one.
"""

from __future__ import annotations

import re
from pathlib import Path

from panama.evaluation.benchmark import BenchmarkConfig
from panama.evaluation.benchmark.published import REFERENCE, read_published
from panama.evaluation.benchmark.run import run_benchmark
from panama.evaluation.benchmark.suites import POGEMA_SUITES
from panama.evaluation.config import EvalConfig
from panama.mapf.checker import agent_costs, validate_solution
from panama.mapf.lacam import plan_lacam
from panama.maps import cached_map, load_scenario

# Per suite: the N and the number of instances (first in name order) the identity test plans.
IDENTITY = {"random": (32, 4), "mazes": (32, 4), "warehouse": (32, 4), "movingai": (64, 2)}
REFINE_STEPS = 2000


def test_horizons_match_the_suites_configs(pogema_dir: Path) -> None:
    for suite, horizon in POGEMA_SUITES.items():
        (config,) = (pogema_dir / "sources").glob(f"*-{suite}.yaml")
        steps = re.search(r"max_episode_steps:\s*(\d+)", config.read_text())
        assert steps is not None and int(steps.group(1)) == horizon, suite


def test_lacam_matches_the_published_lacam(pogema_dir: Path) -> None:
    published = {
        r.scenario: r
        for r in read_published(pogema_dir / "published.csv")
        if r.algorithm == REFERENCE
    }
    ratios = []
    for suite, (n, count) in IDENTITY.items():
        files = sorted((pogema_dir / suite / "scen" / f"n{n}").glob("*.scen"))[:count]
        for file in files:
            scen = load_scenario(file)
            grid = cached_map(str(pogema_dir / suite / "maps" / scen.map_name))
            res = plan_lacam(
                grid,
                scen.starts,
                scen.goals,
                time_limit_s=60.0,
                refine_steps=REFINE_STEPS,
                max_steps=POGEMA_SUITES[suite],
            )
            assert res.solved, file.name
            assert validate_solution(grid, scen.starts, scen.goals, res.paths).ok, file.name
            ref = published[file.stem]
            assert ref.solved, file.name
            soc = int(agent_costs(res.paths, scen.goals).sum())
            ratios.append(soc / ref.soc)
            assert soc <= 1.05 * ref.soc, f"{file.name}: SoC {soc} vs published {ref.soc}"
    assert sum(ratios) / len(ratios) <= 1.02


def test_the_shared_files_run_in_every_suite(pogema_dir: Path, tmp_path: Path) -> None:
    cfg = EvalConfig(
        benchmark=BenchmarkConfig(agents=[8, 64], limit=1, root=str(pogema_dir)),
        policies=["pibt_swap"],
        link_metrics=False,
        progress=False,
        plots=False,
        save_paths=False,
    )
    run = run_benchmark(cfg, tmp_path)
    ours = {(r.suite, r.agents): r for r in run.comparison if r.source == "panama"}
    assert sorted(ours) == [
        ("mazes", 8),
        ("mazes", 64),
        ("movingai", 64),
        ("random", 8),
        ("random", 64),
        ("warehouse", 64),
    ]
    published = [r for r in run.comparison if r.source == "published"]
    assert {r.solver for r in published} >= {"LaCAM", "MAPF-GPT-DDG-2M", "SCRIMP", "DCC"}
    assert all(r.instances == 1 for r in published)  # joined by scenario, one instance each
    assert run.notes[1].startswith("0 invalid solution(s)")
    assert "skipped: warehouse: no N=8" in "\n".join(run.notes)
