"""One trade-off panel: every policy at its network settings on the same instances.

The network trade-off is a family of points (blackout agent-steps, mean SINR, makespan), one per
policy and setting, on one set of instances. An :class:`Entry` is one such point's recipe (a
policy, the network on or off, the shield's and the env's blackout costs); :func:`run_entries`
evaluates a list of them, each in its own run dir whose journal is kept, so a second call with
the same entries and instances reads the results back instead of recomputing them (a new
checkpoint or a changed setting changes the job digest and is run again). :func:`points` reads
the means on the instances every entry that is nearly complete solved (a mean over each entry's
own solved runs would compare different instances).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from panama.evaluation.config import EvalConfig
from panama.evaluation.runner import run_evaluation
from panama.evaluation.types import EvalRun, ResultRow

# An entry is drawn when it solved at least this share of the group's instances; the common set
# is what all drawn entries solved (a raw greedy policy that solves a few would otherwise shrink
# it to the easy instances).
DRAWN_SHARE = 0.8


@dataclass(frozen=True)
class Entry:
    """A point of the figure: ``policy`` at these settings, shown as ``name``.

    Attributes:
        name: ``<policy>`` or ``<policy>@<tag>`` (the tag names the settings; entries with the
            same part before ``@`` form one curve).
        policy: the registry name (a planner, ``panama_cs``, ...).
        network: the network on (the SINR channel, the network-aware tie-breaks) or off.
        shield_blackout_cost: ``EvalConfig.shield_blackout_cost`` (shielded entries).
        blackout_cost: ``EvalConfig.blackout_cost``, the env's (learned, network on); None is
            the policy's own.
        shield_sinr_weight: ``EvalConfig.shield_sinr_weight`` (shielded entries).
    """

    name: str
    policy: str
    network: bool
    shield_blackout_cost: int = 0
    blackout_cost: int | None = None
    shield_sinr_weight: float = 0.0

    @property
    def curve(self) -> str:
        return self.name.split("@")[0]


def tagged(policy: str, network: bool, *, env: int | None = None, shield: int = 0) -> Entry:
    """An entry named ``policy@e<env>`` / ``@c<shield>`` / ``@e<env>s<shield>`` by its knobs."""
    tag = ("" if env is None else f"e{env}") + (
        f"{'s' if env is not None else 'c'}{shield}" if shield else "")
    return Entry(f"{policy}@{tag}" if tag else policy, policy, network, shield, env)


def _dir_name(entry: Entry) -> str:
    return entry.name.replace("/", "_").replace("@", "-")


def run_entry(entry: Entry, common: Mapping[str, Any], out: Path) -> EvalRun:
    """Evaluate one entry under ``out/<entry>``, reading back what its journal already holds;
    its rows carry the entry's name as their policy."""
    run_dir = out / _dir_name(entry)
    resume = str(run_dir) if (run_dir / "partial").is_dir() else None
    cfg = EvalConfig(policies=[entry.policy], network=entry.network,
                     shield_blackout_cost=entry.shield_blackout_cost,
                     shield_sinr_weight=entry.shield_sinr_weight,
                     blackout_cost=entry.blackout_cost if entry.network else None,
                     resume=resume, **dict(common))
    run = run_evaluation(cfg, run_dir)
    run.rows = [dataclasses.replace(r, policy=entry.name) for r in run.rows]
    return run


def run_entries(entries: Sequence[Entry], common: Mapping[str, Any], out: Path) -> list[ResultRow]:
    """Every entry through :func:`run_entry` (``common``: the EvalConfig fields they share,
    instances included)."""
    return [row for entry in entries for row in run_entry(entry, common, out).rows]


@dataclass(frozen=True)
class Point:
    """Means of one entry over a group's common instances (``solved`` of ``runs`` overall)."""

    entry: str
    solved: int
    runs: int
    blackout: float
    sinr_db: float
    makespan: float


def common_keys(group: Sequence[ResultRow]) -> tuple[set[tuple[str, int]], list[str]]:
    """The (instance, seed) keys every drawn entry solved, and the drawn entries."""
    names = list(dict.fromkeys(r.policy for r in group))
    solved = {p: {(r.instance, r.seed) for r in group if r.policy == p and r.solved}
              for p in names}
    runs = {p: sum(1 for r in group if r.policy == p) for p in names}
    drawn = [p for p in names if runs[p] and len(solved[p]) >= DRAWN_SHARE * runs[p]]
    keys = set.intersection(*(solved[p] for p in drawn)) if drawn else set()
    return keys, drawn


def points(rows: Sequence[ResultRow], map_name: str,
           agents: int) -> tuple[list[Point], set[tuple[str, int]]]:
    """Every entry's point on (map, N) and the common (instance, seed) keys; entries not drawn
    get NaN means (their ``solved`` says why)."""
    group = [r for r in rows if r.map == map_name and r.agents == agents]
    keys, drawn = common_keys(group)
    out = []
    for name in dict.fromkeys(r.policy for r in group):
        mine = [r for r in group if r.policy == name]
        on = [r for r in mine if (r.instance, r.seed) in keys] if name in drawn else []

        def mean(values: list[float]) -> float:
            return sum(values) / len(values) if values else math.nan

        out.append(Point(name, sum(r.solved for r in mine), len(mine),
                         mean([r.blackout_steps for r in on]), mean([r.mean_sinr_db for r in on]),
                         mean([r.makespan for r in on])))
    return out, keys


__all__ = ["DRAWN_SHARE", "Entry", "Point", "common_keys", "points", "run_entries", "run_entry",
           "tagged"]
