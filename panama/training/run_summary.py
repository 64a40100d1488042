"""What a training run dir says about itself: its CSV scalars, its events, one row per stage.

Used by ``benchmarks/learning_curve.py`` (tables and plots) and by
``panama.training.ship`` (the graduation record shipped with a policy). Reads only files:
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
    """The run's events with ``wall_s`` counted over the whole run.

    Runs from before the trainer carried its clock across a resume restart it at 0 in the
    resumed process; there a ``resumed`` event earlier than the event before it moves the
    rest of the run's times on by the gap. A clock that was carried is left as it is.
    """
    path = run / "events.jsonl"
    events = [json.loads(line) for line in path.open()] if path.is_file() else []
    offset = last = 0.0
    for e in events:
        raw = e.get("wall_s", 0.0)
        if e["event"] == "resumed" and raw + offset < last:
            offset = last - raw
        if e["event"] != "graduated":  # graduation records carry the run's own total already
            e["wall_s"] = raw + offset
        last = e["wall_s"]
    return events


def _value_at(rows: list[tuple[float, float]], step: float, default: float) -> float:
    """The last value logged at or before ``step``."""
    before = [v for s, v in rows if s <= step]
    return before[-1] if before else default


def stage_rows(run: Path) -> list[dict[str, Any]]:
    """One row per stage seen: agent-steps/minutes/learning steps until the stage ended, best
    and last greedy success, and how it ended (``outcome``): ``graduated``, ``budget`` (the
    run moved on when the stage's agent-step budget was spent: ``advance_on_budget``) or
    ``open`` (the run stopped in it)."""
    events = read_events(run)
    starts = {e["stage"]: e for e in events if e["event"] == "stage_start"}
    grads = {e["stage"]: e for e in events if e["event"] == "graduated"}
    spent = {e["stage"]: e for e in events if e["event"] == "budget_spent"}
    evals = read_scalar(run, "eval/success")
    heldout = read_scalar(run, "eval/heldout_success")
    stages = read_scalar(run, "eval/stage")
    updates = read_scalar(run, "train/updates")
    end = events[-1] if events else {"agent_steps": 0, "wall_s": 0.0}
    rows = []
    for k, start in sorted(starts.items()):
        mine = [v for (s, v), (_, st) in zip(evals, stages, strict=False) if int(st) == k]
        held = [v for (s, v), (_, st) in zip(heldout, stages, strict=False) if int(st) == k]
        # a stage left on its budget: its budget_spent event, or (runs from before that event)
        # the next stage's start
        g, left = grads.get(k), spent.get(k) or starts.get(k + 1)
        stop = g or left or end
        outcome = "graduated" if g else ("budget" if left else "open")
        # learning steps are cumulative: those of the stage before, at its end
        ended = grads.get(k - 1) or spent.get(k - 1)
        before = ended["updates"] if ended else _value_at(updates, start["agent_steps"], 0.0)
        last_updates = stop["updates"] if "updates" in stop else max(
            _value_at(updates, stop["agent_steps"], 0.0), before)
        rows.append(
            {
                "stage": k,
                "name": start.get("name", ""),
                "graduated": g is not None,
                "outcome": outcome,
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


__all__ = ["read_events", "read_scalar", "stage_rows"]
