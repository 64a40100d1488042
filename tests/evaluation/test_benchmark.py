"""The POGEMA benchmark runner: suite layout, published results, the comparison's numbers on
hand-built episodes, and ``python -m panama.evaluate benchmark=pogema`` end to end on a tiny
benchmark folder written here (the shared benchmark files are used only in
``test_benchmark_shared.py``)."""

from __future__ import annotations

import csv
import math
import subprocess
import sys
from pathlib import Path

import pytest

from panama.evaluation.benchmark import BenchmarkConfig
from panama.evaluation.benchmark.compare import Episode, compare, paired, read_comparison
from panama.evaluation.benchmark.published import read_published
from panama.evaluation.benchmark.run import run_benchmark
from panama.evaluation.benchmark.suites import (
    POGEMA_SUITES,
    BenchmarkNotFound,
    plan_slices,
    resolve_root,
)
from panama.evaluation.benchmark.tables import magnitude
from panama.evaluation.config import EvalConfig
from panama.mapf import registry

REPO = Path(__file__).resolve().parents[2]
HEADER = "suite,map,seed,agents,algorithm,scenario,CSR,ISR,SoC,makespan,runtime_s"


def _write_map(path: Path, rows: list[str]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    text = f"type octile\nheight {len(rows)}\nwidth {len(rows[0])}\nmap\n" + "\n".join(rows)
    path.write_text(text + "\n")


def _write_scen(
    path: Path,
    map_name: str,
    size: tuple[int, int],
    agents: list[tuple[tuple[int, int], tuple[int, int]]],
) -> None:
    """MovingAI rows (x = column, y = row) from (row, col) starts and goals."""
    path.parent.mkdir(parents=True, exist_ok=True)
    h, w = size
    lines = ["version 1"] + [
        f"0\t{map_name}\t{w}\t{h}\t{s[1]}\t{s[0]}\t{g[1]}\t{g[0]}\t0" for s, g in agents
    ]
    path.write_text("\n".join(lines) + "\n")


@pytest.fixture()
def bench_root(tmp_path: Path) -> Path:
    """Two suites: ``random`` (two open maps, N = 2 and 3) and ``warehouse`` (a corridor of
    140 cells, longer than the 128-step horizon, N = 1)."""
    root = tmp_path / "bench"
    _write_map(root / "random/maps/open-a.map", ["....."] * 4)
    _write_map(root / "random/maps/open-b.map", ["...."] * 3)
    # open-a, N=2: two agents on separate rows, 3 and 4 steps: SoC 7, makespan 4 for anyone
    _write_scen(
        root / "random/scen/n2/01-random__open-a__s0__n2.scen",
        "open-a.map",
        (4, 5),
        [((0, 0), (0, 3)), ((3, 0), (3, 4))],
    )
    # open-b, N=2: a head-on swap in a 3x4 room (one agent must step aside)
    _write_scen(
        root / "random/scen/n2/01-random__open-b__s0__n2.scen",
        "open-b.map",
        (3, 4),
        [((1, 0), (1, 3)), ((1, 3), (1, 0))],
    )
    _write_scen(
        root / "random/scen/n3/01-random__open-a__s0__n3.scen",
        "open-a.map",
        (4, 5),
        [((0, 0), (0, 1)), ((1, 0), (1, 1)), ((2, 0), (2, 1))],
    )
    _write_map(root / "warehouse/maps/corridor.map", ["." * 140])
    _write_scen(
        root / "warehouse/scen/n1/03-warehouse__corridor__s0__n1.scen",
        "corridor.map",
        (1, 140),
        [((0, 0), (0, 139))],
    )
    rows = [
        "random,open-a,0,2,LaCAM,01-random__open-a__s0__n2,1.0,1.0,7,4,0.5",
        "random,open-a,0,2,GPT,01-random__open-a__s0__n2,1.0,1.0,14,8,0.02",
        "random,open-b,0,2,LaCAM,01-random__open-b__s0__n2,1.0,1.0,8,5,0.5",
        "random,open-b,0,2,GPT,01-random__open-b__s0__n2,0.0,0.5,130,128,0.02",
        "random,open-a,0,3,LaCAM,01-random__open-a__s0__n3,1.0,1.0,3,1,0.5",
        "random,open-a,0,3,GPT,01-random__open-a__s0__n3,1.0,1.0,3,1,0.02",
        "warehouse,corridor,0,1,LaCAM,03-warehouse__corridor__s0__n1,0.0,0.0,128,128,2.0",
    ]
    (root / "published.csv").write_text("\n".join([HEADER, *rows]) + "\n")
    return root


# --- layout -----------------------------------------------------------------------------------


def test_slices_follow_the_folders_limit_and_skips(bench_root: Path) -> None:
    cfg = BenchmarkConfig(suites=["random", "warehouse"], agents=[2, 1], limit=1)
    slices, skipped = plan_slices(cfg, bench_root)
    assert [(s.suite, s.agents, s.horizon, len(s.scenarios)) for s in slices] == [
        ("random", 2, 128, 1),
        ("warehouse", 1, 128, 1),
    ]
    assert slices[0].scenarios[0].name == "01-random__open-a__s0__n2.scen"  # name order
    assert skipped == ["random: no N=1 (it has N=[2, 3])", "warehouse: no N=2 (it has N=[1])"]
    every, none_skipped = plan_slices(BenchmarkConfig(suites=["random"]), bench_root)
    assert [(s.agents, len(s.scenarios)) for s in every] == [(2, 2), (3, 1)]
    assert none_skipped == []


def test_bad_suites_agents_and_roots_are_named(bench_root: Path, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"benchmark.suites: unknown suite\(s\) \['city'\]"):
        plan_slices(BenchmarkConfig(suites=["city"]), bench_root)
    with pytest.raises(ValueError, match=r"no suite of \['random'\] has N=\[7\]"):
        plan_slices(BenchmarkConfig(suites=["random"], agents=[7]), bench_root)
    with pytest.raises(BenchmarkNotFound, match="mazes: no scen/n<N>/ folders"):
        plan_slices(BenchmarkConfig(suites=["mazes"]), bench_root)
    with pytest.raises(BenchmarkNotFound, match=r"benchmark.root=.*nowhere: no such folder"):
        resolve_root(tmp_path / "nowhere")
    with pytest.raises(ValueError, match=r"benchmark\.agents must list agent counts"):
        BenchmarkConfig(agents=["abc"])
    with pytest.raises(ValueError, match=r"benchmark.limit must be an int >= 1, got 0"):
        BenchmarkConfig(limit=0)
    with pytest.raises(ValueError, match=r"drop scenarios= and instances\.family="):
        EvalConfig(benchmark=BenchmarkConfig(), scenarios=["x.scen"])


def test_published_rows_are_read_and_bad_cells_named(bench_root: Path, tmp_path: Path) -> None:
    rows = read_published(bench_root / "published.csv")
    assert len(rows) == 7
    gpt_b = next(r for r in rows if r.algorithm == "GPT" and "open-b" in r.scenario)
    assert (gpt_b.solved, gpt_b.isr, gpt_b.soc, gpt_b.agents) == (False, 0.5, 130.0, 2)
    bad = tmp_path / "bad.csv"
    bad.write_text(HEADER + "\nrandom,m,0,2,LaCAM,s,1.0,1.0,seven,4,0.5\n")
    with pytest.raises(ValueError, match=r"bad.csv:2: column 'SoC' must be a number, got 'seven'"):
        read_published(bad)
    bad.write_text(HEADER + "\nrandom,m,0,2,LaCAM,s,0.5,1.0,7,4,0.5\n")
    with pytest.raises(ValueError, match=r"bad.csv:2: column 'CSR' must be 0 or 1"):
        read_published(bad)
    bad.write_text("suite,map\nrandom,m\n")
    with pytest.raises(ValueError, match=r"bad.csv:1: header lacks column\(s\) \['seed'"):
        read_published(bad)


def test_horizons_are_the_published_suites() -> None:
    assert POGEMA_SUITES == {"random": 128, "mazes": 128, "warehouse": 128, "movingai": 256}


# --- the comparison's numbers -------------------------------------------------------------------


def _ep(
    solver: str,
    scen: str,
    solved: bool,
    soc: float,
    *,
    source: str = "panama",
    isr: float = 1.0,
    makespan: float = 10.0,
    wall: float = 1.0,
) -> Episode:
    return Episode(
        "random",
        8,
        scen,
        solver,
        source,
        solved,
        isr,
        soc if solved else math.nan,
        makespan if solved else math.nan,
        wall,
    )


def test_comparison_metrics_on_hand_built_episodes() -> None:
    episodes = [
        _ep("ours", "a", True, 110, makespan=20, wall=0.5),
        _ep("ours", "b", True, 90, makespan=30, wall=1.5),
        _ep("ours", "c", False, 0, isr=0.25, wall=3.0),
        _ep("LaCAM", "a", True, 100, source="published"),
        _ep("LaCAM", "b", False, 0, source="published", isr=0.5),  # b: no reference SoC
        _ep("LaCAM", "c", True, 50, source="published"),
        _ep("GPT", "a", False, 0, source="published"),
        _ep("GPT", "b", True, 95, source="published"),
        _ep("GPT", "c", True, 75, source="published"),
    ]
    rows = {r.solver: r for r in compare(episodes)}
    ours = rows["ours"]
    assert (ours.instances, ours.source, ours.soc_pairs) == (3, "panama", 1)
    assert pytest.approx(2 / 3) == ours.CSR
    assert pytest.approx(2.25 / 3) == ours.ISR
    assert ours.soc_ratio == pytest.approx(1.1)  # only a: both solved and LaCAM's SoC known
    assert (ours.makespan, ours.wall_s) == (25.0, pytest.approx(5.0 / 3))
    assert rows["GPT"].soc_ratio == pytest.approx(1.5)  # c only: 75 / 50
    assert rows["LaCAM"].soc_ratio == 1.0 and rows["LaCAM"].soc_pairs == 2
    assert [r.source for r in compare(episodes)] == ["panama", "published", "published"]
    pairs = {(p.solver, p.published): p for p in paired(episodes)}
    gpt = pairs[("ours", "GPT")]
    assert (gpt.pairs, gpt.both, gpt.only_solver, gpt.only_published, gpt.neither) == (
        3,
        1,
        1,
        1,
        0,
    )
    lacam = pairs[("ours", "LaCAM")]
    assert (lacam.both, lacam.only_solver, lacam.only_published) == (1, 1, 1)


def test_magnitudes_round_to_a_power_of_ten() -> None:
    assert [magnitude(x) for x in (0.02, 0.5, 3.0, 40.0)] == ["~0.01", "~1", "~1", "~100"]
    assert magnitude(math.nan) == "–"


# --- end to end -------------------------------------------------------------------------------


def _cfg(root: Path, **kw: object) -> EvalConfig:
    return EvalConfig(
        benchmark=BenchmarkConfig(suites=["random", "warehouse"], root=str(root)),
        policies=["pibt_swap", "lacam"],
        time_limit_s=0.3,
        link_metrics=False,
        progress=False,
        **kw,
    )


def test_run_scores_checks_and_joins_by_scenario(bench_root: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    run = run_benchmark(_cfg(bench_root), out)
    rows = {(r.suite, r.agents, r.solver): r for r in read_comparison(out / "comparison.csv")}
    for solver in ("pibt_swap", "lacam"):
        two = rows[("random", 2, solver)]
        assert (two.instances, two.CSR, two.source) == (2, 1.0, "panama")
        corridor = rows[("warehouse", 1, solver)]  # 139 steps > the 128-step horizon
        assert (corridor.CSR, corridor.ISR) == (0.0, 0.0)
        assert math.isnan(corridor.soc_ratio) and math.isnan(corridor.makespan)
    # open-a: the only plan is the two shortest paths (SoC 7 = LaCAM's 7, makespan 4)
    with open(out / "episodes.csv", newline="") as fh:
        episodes = list(csv.DictReader(fh))
    open_a = [
        e
        for e in episodes
        if e["scenario"] == "01-random__open-a__s0__n2" and e["source"] == "panama"
    ]
    assert sorted((e["solver"], float(e["soc"]), float(e["makespan"])) for e in open_a) == [
        ("lacam", 7.0, 4.0),
        ("pibt_swap", 7.0, 4.0),
    ]
    gpt = rows[("random", 2, "GPT")]
    assert (gpt.source, gpt.instances, gpt.CSR, gpt.ISR) == ("published", 2, 0.5, 0.75)
    assert gpt.soc_ratio == 2.0  # 14 / 7 on open-a, the one both solved
    pairs = {(p.suite, p.agents, p.solver, p.published): p for p in run.pairs}
    vs_gpt = pairs[("random", 2, "lacam", "GPT")]
    assert (vs_gpt.only_solver, vs_gpt.only_published, vs_gpt.both) == (1, 0, 1)
    assert "0 invalid solution(s)" in run.notes[1]
    for name in (
        "comparison.md",
        "paired.csv",
        "plots/csr_vs_n.png",
        "plots/soc_ratio_vs_n.png",
        "runs/random/n2/results.csv",
        "runs/warehouse/n1/partial",
    ):
        assert (out / name).exists(), name
    text = (out / "comparison.md").read_text()
    assert "| random | 2 | 2 | 1.00 | 1.00 | 1.00 | 0.50 |" in text  # CSR: ours, LaCAM, GPT


def test_resume_keeps_finished_slices(
    bench_root: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "out"
    first = run_benchmark(_cfg(bench_root), out)

    def broken(*args: object, **kwargs: object) -> None:
        raise RuntimeError("a resumed job ran again")

    # resuming must not re-run a finished job: planners that now fail would show it
    monkeypatch.setitem(registry._REGISTRY, "pibt_swap", broken)
    monkeypatch.setitem(registry._REGISTRY, "lacam", broken)
    again = run_benchmark(_cfg(bench_root, resume=str(out)), out)
    ours = [(e.suite, e.scenario, e.solver, e.solved, e.soc) for e in first.episodes]
    assert [(e.suite, e.scenario, e.solver, e.solved, e.soc) for e in again.episodes] == ours


def test_cli_runs_and_a_missing_folder_is_a_clear_exit(bench_root: Path, tmp_path: Path) -> None:
    base = [
        sys.executable,
        "-m",
        "panama.evaluate",
        "benchmark=pogema",
        "benchmark.suites=[random]",
        "benchmark.agents=[2]",
        "policies=[pibt_swap]",
        "progress=false",
        "plots=false",
    ]
    ok = subprocess.run(
        [*base, f"benchmark.root={bench_root}", f"out_dir={tmp_path / 'cli'}"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=240,
    )
    assert ok.returncode == 0, ok.stderr[-2000:]
    assert "| random | 2 | 2 | 1.00 | 1.00 | 0.50 |" in ok.stdout  # pibt_swap, LaCAM, GPT
    assert (tmp_path / "cli" / "comparison.csv").is_file()
    missing = subprocess.run(
        [*base, f"benchmark.root={tmp_path / 'absent'}", f"out_dir={tmp_path / 'cli2'}"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=240,
    )
    assert missing.returncode == 2
    assert "absent: no such folder" in missing.stdout + missing.stderr
    assert "Traceback" not in missing.stderr
