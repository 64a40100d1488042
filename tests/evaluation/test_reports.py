"""Result rows, CSV round trip, summary aggregation and the paths file format."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from panama.evaluation.metrics import make_row
from panama.evaluation.reports import read_csv, summarize, summary_markdown, write_csv
from panama.evaluation.types import LinkStats, ResultRow
from panama.mapf import SavedSolution, load_paths, recheck, save_paths
from panama.maps import make_map, parse_ascii

CORRIDOR = parse_ascii("....\n.#..\n....")


def _row(
    policy: str = "pibt", solved: bool = True, makespan: float = 10.0, agents: int = 8, **kw: object
) -> ResultRow:
    base = dict(
        map="m",
        scenario="s",
        agents=agents,
        policy=policy,
        network=False,
        seed=0,
        solved=solved,
        valid=solved,
        reached=solved,
        makespan=makespan if solved or kw.get("reached") else math.nan,
        sum_of_costs=4 * makespan if solved else math.nan,
        isr=1.0 if solved else 0.5,
        steps=int(makespan),
        soc_lower_bound=20,
        wall_s=0.5,
        step_wall_s=0.05,
        first_solution_s=math.nan,
        mean_sinr_db=3.0,
        min_sinr_db=-9.0,
        blackout_steps=2.0,
        violations=0,
        error="",
        instance=f"s/n{agents}",
    )
    base.update(kw)
    return ResultRow(**base)  # type: ignore[arg-type]


def test_make_row_metrics_on_a_hand_checked_plan():
    starts, goals = np.array([[0, 0], [2, 3]]), np.array([[0, 2], [2, 3]])
    # agent 0 walks right twice; agent 1 steps away and back (cost 3 = last arrival).
    paths = np.array([[[0, 0], [2, 3]], [[0, 1], [2, 2]], [[0, 2], [2, 2]], [[0, 2], [2, 3]]])
    row = make_row(
        grid=CORRIDOR,
        starts=starts,
        goals=goals,
        paths=paths,
        identity=dict(
            map="c", scenario="s", agents=2, policy="p", network=False, seed=0, instance="s/n2"
        ),
        wall_s=0.3,
        first_solution_s=None,
        max_steps=10,
        soc_lower_bound=2,
        links=LinkStats(1.0, -2.0, 0.0),
    )
    assert row.solved and row.valid and row.reached
    assert (row.makespan, row.sum_of_costs, row.isr, row.steps) == (3.0, 5.0, 1.0, 3)
    assert row.step_wall_s == pytest.approx(0.1)
    short = make_row(
        grid=CORRIDOR,
        starts=starts,
        goals=goals,
        paths=paths,
        identity=dict(
            map="c", scenario="s", agents=2, policy="p", network=False, seed=0, instance="s/n2"
        ),
        wall_s=0.3,
        first_solution_s=None,
        max_steps=2,
        soc_lower_bound=2,
        links=LinkStats(),
    )
    assert not short.solved and short.valid and "max_steps" in short.error


def test_unreached_goals_are_a_failure_but_not_invalid():
    starts, goals = np.array([[0, 0]]), np.array([[0, 3]])
    paths = np.array([[[0, 0]], [[0, 1]]])
    row = make_row(
        grid=CORRIDOR,
        starts=starts,
        goals=goals,
        paths=paths,
        identity=dict(
            map="c", scenario="s", agents=1, policy="p", network=False, seed=0, instance="s/n1"
        ),
        wall_s=0.1,
        first_solution_s=None,
        max_steps=10,
        soc_lower_bound=3,
        links=LinkStats(),
    )
    assert row.valid and not row.reached and not row.solved
    assert math.isnan(row.makespan) and row.isr == 0.0


def test_csv_round_trip(tmp_path: Path):
    rows = [_row(), _row("random", solved=False), _row(error="boom, with a comma")]
    back = read_csv(write_csv(rows, tmp_path / "r.csv"))
    for a, b in zip(rows, back, strict=True):
        for name in ResultRow.columns():
            va, vb = getattr(a, name), getattr(b, name)
            assert (
                (math.isnan(va) and math.isnan(vb))
                if isinstance(va, float) and math.isnan(va)
                else va == vb
            ), name


def test_summary_means_over_solved_and_lower_bounds():
    rows = [
        _row(makespan=10),
        _row(makespan=20),
        _row(solved=False),
        _row(
            "independent",
            solved=False,
            reached=True,
            valid=False,
            makespan=7.0,
            sum_of_costs=30.0,
            isr=1.0,
        ),
    ]
    pibt, ind = (s for s in sorted(summarize(rows), key=lambda s: s.policy, reverse=True))
    assert pibt.runs == 3 and pibt.success == pytest.approx(2 / 3)
    assert pibt.makespan == 15.0 and pibt.sum_of_costs == 60.0 and not pibt.lower_bound
    assert ind.lower_bound and ind.success == 0.0 and ind.makespan == 7.0
    text = summary_markdown(summarize(rows), verdict="validation: ok")
    assert "| m | 8 | pibt | off | 3 | 67% |" in text
    assert "7.0 (lb)" in text and "**validation: ok**" in text


def test_summary_reports_the_first_solution_time():
    # An anytime planner: wall_s is the whole budget, the first plan came much earlier.
    rows = [
        _row("lacam", wall_s=30.0, first_solution_s=0.01),
        _row("lacam", wall_s=30.0, first_solution_s=0.03),
        _row("lacam", solved=False, wall_s=30.0),  # nothing found: not part of the mean
        _row("random", wall_s=2.0),  # env policies report none
    ]
    lacam, rand = summarize(rows)
    assert lacam.wall_s == 30.0 and lacam.first_solution_s == pytest.approx(0.02)
    assert math.isnan(rand.first_solution_s)
    lines = summary_markdown([lacam, rand]).splitlines()
    head = [c.strip() for c in lines[2].strip("|").split("|")]
    cells = {
        line.split("|")[3].strip(): [c.strip() for c in line.strip("|").split("|")]
        for line in lines[4:6]
    }
    assert len(lines[3].split("|")) - 2 == len(head)  # separator matches the header
    col = head.index("first s")
    assert head[col - 1] == "wall s"
    assert cells["lacam"][col] == "0.020" and cells["lacam"][col - 1] == "30.000"
    assert cells["random"][col] == "–"


def test_paths_file_round_trip_and_recheck(tmp_path: Path):
    grid = make_map("empty-4-4")
    starts, goals = np.array([[0, 0], [3, 3]]), np.array([[0, 1], [3, 2]])
    good = np.array([[[0, 0], [3, 3]], [[0, 1], [3, 2]]])
    bad = np.array([[[0, 0], [3, 3]], [[0, 1], [0, 1]]])  # agent 1 jumps onto agent 0
    meta = dict(
        map="empty-4-4", map_source="empty-4-4", map_seed=0, map_hash=grid.content_hash, policy="p"
    )
    file = save_paths(
        tmp_path / "paths.npz",
        [
            SavedSolution(dict(meta, id=0), good, starts, goals),
            SavedSolution(dict(meta, id=1), bad, starts, goals),
        ],
    )
    loaded = load_paths(file)
    assert [s.meta["id"] for s in loaded] == [0, 1]
    np.testing.assert_array_equal(loaded[0].paths, good)
    assert loaded[0].paths.dtype == np.int64
    assert recheck(loaded[0]).ok
    kinds = {v.kind for v in recheck(loaded[1]).violations}
    assert {"move", "vertex"} <= kinds
    with np.load(file) as raw:  # the documented layout
        assert json.loads(str(raw["index"]))[1]["policy"] == "p"
        assert raw["paths_1"].shape == (2, 2, 2)
    stale = SavedSolution(dict(meta, map_hash="0" * 40), good, starts, goals)
    with pytest.raises(ValueError, match="changed"):
        recheck(stale)
