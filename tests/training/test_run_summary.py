"""What a run dir says about itself: scalars with rolled-back branches, per-stage rows."""

from __future__ import annotations

import json
from pathlib import Path

from panama.training.run_summary import read_events, read_scalar, stage_rows


def test_a_rolled_back_branch_is_dropped(tmp_path: Path):
    folder = tmp_path / "csv" / "scalars" / "eval"
    folder.mkdir(parents=True)
    # 100..300 logged, then the run resumed from a checkpoint at 150 and logged 200 and 250
    (folder / "success.csv").write_text("100,0.1\n200,0.2\n300,0.3\n200,0.5\n250,0.6\n")
    assert read_scalar(tmp_path, "eval/success") == [(100.0, 0.1), (200.0, 0.5), (250.0, 0.6)]
    assert read_scalar(tmp_path, "eval/missing") == []
    (folder / "loss.csv").write_text("0,1.0\n0,0.9\n0,0.8\n50,0.7\n")  # pretraining at step 0
    assert [v for _, v in read_scalar(tmp_path, "eval/loss")] == [1.0, 0.9, 0.8, 0.7]


def _write_run(run: Path, events: list[dict], updates: str, evals: str, stages: str) -> None:
    for folder in ("train", "eval"):
        (run / "csv" / "scalars" / folder).mkdir(parents=True, exist_ok=True)
    (run / "events.jsonl").write_text("".join(json.dumps(e) + "\n" for e in events))
    (run / "csv" / "scalars" / "train" / "updates.csv").write_text(updates)
    (run / "csv" / "scalars" / "eval" / "success.csv").write_text(evals)
    (run / "csv" / "scalars" / "eval" / "stage.csv").write_text(stages)


def test_a_stage_left_on_its_budget_ends_where_the_next_one_starts(tmp_path: Path):
    events = [
        {"event": "stage_start", "agent_steps": 0, "wall_s": 0.0, "stage": 0, "name": "A"},
        {"event": "graduated", "agent_steps": 100, "wall_s": 60.0, "stage": 0, "updates": 10},
        {"event": "stage_start", "agent_steps": 100, "wall_s": 61.0, "stage": 1, "name": "B"},
        # stage 1 never graduates: advance_on_budget moves the run on at 400 agent-steps
        {"event": "stage_start", "agent_steps": 400, "wall_s": 241.0, "stage": 2, "name": "C"},
        {"event": "interrupted", "agent_steps": 500, "wall_s": 301.0, "stage": 2},
    ]
    _write_run(tmp_path, events, updates="100,10\n300,30\n400,40\n500,50\n",
               evals="100,0.9\n300,0.5\n400,0.6\n500,0.7\n", stages="100,0\n300,1\n400,1\n500,2\n")
    a, b, c = stage_rows(tmp_path)
    assert (a["outcome"], a["agent_steps"], a["updates"]) == ("graduated", 100, 10)
    assert (b["outcome"], b["graduated"], b["agent_steps"], b["minutes"]) == ("budget", False, 300, 3.0)
    assert (b["updates"], b["best"], b["last"], b["evals"]) == (30, 0.6, 0.6, 2)
    assert (c["outcome"], c["agent_steps"], c["minutes"], c["updates"]) == ("open", 100, 1.0, 10)


def test_resumed_clocks_restarted_or_carried_give_the_same_minutes(tmp_path: Path):
    def run(resumed_at: float) -> list[dict]:
        later = 0.0 if resumed_at == 0.0 else 120.0  # the resumed process's first clock value
        return [
            {"event": "stage_start", "agent_steps": 0, "wall_s": 0.0, "stage": 0, "name": "A"},
            {"event": "interrupted", "agent_steps": 50, "wall_s": 120.0, "stage": 0},
            {"event": "resumed", "agent_steps": 50, "wall_s": resumed_at, "stage": 0},
            {"event": "stage_start", "agent_steps": 90, "wall_s": later + 60.0, "stage": 1},
        ]
    for resumed_at in (0.0, 120.0):  # an old trainer restarted its clock; today's carries it
        folder = tmp_path / f"r{resumed_at:.0f}"
        _write_run(folder, run(resumed_at), "90,9\n", "90,0.5\n", "90,0\n")
        assert [e["wall_s"] for e in read_events(folder)] == [0.0, 120.0, 120.0, 180.0]
        assert stage_rows(folder)[0]["minutes"] == 3.0
