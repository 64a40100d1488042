"""What a training run dir says about itself: its CSV scalars, its events, one row per stage.

Used by ``benchmarks/learning_curve.py`` (tables and plots) and by
``panama.pretrained.ship`` (the graduation record shipped with a policy). Reads only files:
``csv/scalars/<name>.csv`` (step, value rows) and ``events.jsonl``.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any


def read_scalar(run: Path, name: str) -> list[tuple[float, float]]:
    """(step, value) rows of the scalar ``name`` (e.g. ``eval/success``); [] when never logged.

    A run resumed from an older checkpoint logs agent-steps it has logged before; the rows of
    the abandoned branch (steps at or after the resumed point) are dropped, so the result is
    the history of the run that went on. Equal consecutive steps (pretraining, an evaluation
    right after a graduation) are kept.
    """
    path = run / "csv" / "scalars" / f"{name}.csv"
    if not path.is_file():
        return []
    rows: list[tuple[float, float]] = []
    with path.open() as f:
        for step, value in csv.reader(f):
            row = (float(step), float(value))
            if rows and row[0] < rows[-1][0]:  # steps went back: a resume from an older point
                while rows and rows[-1][0] >= row[0]:
                    rows.pop()
            rows.append(row)
    return rows


def read_events(run: Path) -> list[dict[str, Any]]:
    """The run's events with ``wall_s`` counted over the whole run: a resumed process restarts
    its clock at 0, so each ``resumed`` event adds the wall time reached before it."""
    path = run / "events.jsonl"
    events = [json.loads(line) for line in path.open()] if path.is_file() else []
    offset = last = 0.0
    for e in events:
        if e["event"] == "resumed":
            offset = last
        if e["event"] != "graduated":  # graduation records carry the run's own total already
            e["wall_s"] = e.get("wall_s", 0.0) + offset
        last = e["wall_s"]
    return events


def summarize(run: Path) -> list[dict[str, Any]]:
    """One row per stage seen: graduation agent-steps/minutes, best and last greedy success."""
    events = read_events(run)
    starts = {e["stage"]: e for e in events if e["event"] == "stage_start"}
    grads = {e["stage"]: e for e in events if e["event"] == "graduated"}
    evals = read_scalar(run, "eval/success")
    heldout = read_scalar(run, "eval/heldout_success")
    stages = read_scalar(run, "eval/stage")
    updates = read_scalar(run, "train/updates")
    end = events[-1] if events else {"agent_steps": 0, "wall_s": 0.0}
    rows = []
    for k, start in sorted(starts.items()):
        mine = [v for (s, v), (_, st) in zip(evals, stages, strict=False) if int(st) == k]
        held = [v for (s, v), (_, st) in zip(heldout, stages, strict=False) if int(st) == k]
        g = grads.get(k)
        stop = g or end
        before = grads[k - 1]["updates"] if k - 1 in grads else 0  # learning steps are cumulative
        last_updates = g["updates"] if g else max(updates[-1][1] if updates else 0.0, before)
        rows.append(
            {
                "stage": k,
                "name": start.get("name", ""),
                "graduated": g is not None,
                "agent_steps": stop["agent_steps"] - start["agent_steps"],
                "minutes": (stop["wall_s"] - start["wall_s"]) / 60.0,
                "updates": int(last_updates - before),
                "best": max(mine, default=float("nan")),
                "last": mine[-1] if mine else float("nan"),
                "heldout_best": max(held, default=float("nan")),
                "heldout_at_graduation": held[-1] if (g and held) else float("nan"),
                "evals": len(mine),
            }
        )
    return rows


__all__ = ["read_events", "read_scalar", "summarize"]
