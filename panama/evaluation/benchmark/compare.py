"""The comparison as the field reports it: per (suite, N, solver) CSR, ISR, SoC ratio to the
published LaCAM, makespan and time, for this project's policies and the published solvers, over
the same instances; plus paired counts (instances one solved and the other did not).

Both sides are reduced to :class:`Episode` records first, so one function computes every
metric the same way for a panama row and a published row.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from panama.evaluation.benchmark.published import REFERENCE, PublishedResult

PANAMA, PUBLISHED = "panama", "published"


@dataclass(frozen=True)
class Episode:
    """One solver on one instance (one seed): what every metric is computed from.

    Attributes:
        suite, agents, scenario: the instance (``scenario`` = the ``.scen`` stem).
        solver: policy or algorithm name.
        source: ``panama`` (run here) or ``published``.
        solved: CSR of the episode: every agent on its goal within the horizon, and (panama)
            the solution passed the checker.
        isr: share of agents on their goals at the end of the episode (at the horizon).
        soc, makespan: sum of and largest last-arrival step (NaN when not solved).
        wall_s: seconds for the episode (published: their ``runtime_s``).
    """

    suite: str
    agents: int
    scenario: str
    solver: str
    source: str
    solved: bool
    isr: float
    soc: float
    makespan: float
    wall_s: float


@dataclass(frozen=True)
class ComparisonRow:
    """One line of ``comparison.csv`` (column order = field order).

    ``soc_ratio`` is the mean over the instances both this solver and the published LaCAM
    solved of SoC / LaCAM's SoC (``soc_pairs`` of them); ``makespan`` and ``wall_s`` are means
    over the solver's solved episodes and all its episodes.
    """

    suite: str
    agents: int
    solver: str
    instances: int
    CSR: float
    ISR: float
    soc_ratio: float
    makespan: float
    source: str
    soc_pairs: int
    wall_s: float


@dataclass(frozen=True)
class PairedRow:
    """A panama solver against a published one on the same episodes of one (suite, N)."""

    suite: str
    agents: int
    solver: str
    published: str
    pairs: int
    both: int
    only_solver: int  # solved by the panama solver, not by the published one
    only_published: int
    neither: int


def from_published(results: Iterable[PublishedResult], covered: set[str]) -> list[Episode]:
    """The published episodes of the covered scenarios (stems)."""
    return [
        Episode(
            r.suite,
            r.agents,
            r.scenario,
            r.algorithm,
            PUBLISHED,
            r.solved,
            r.isr,
            r.soc if r.solved else math.nan,
            r.makespan if r.solved else math.nan,
            r.runtime_s,
        )
        for r in results
        if r.scenario in covered
    ]


def _mean(values: Sequence[float]) -> float:
    vals = [v for v in values if not math.isnan(v)]
    return float(np.mean(vals)) if vals else math.nan


def compare(episodes: Sequence[Episode]) -> list[ComparisonRow]:
    """One row per (suite, N, solver): panama solvers first (in run order), then published."""
    reference = {
        (e.suite, e.agents, e.scenario): e.soc
        for e in episodes
        if e.source == PUBLISHED and e.solver == REFERENCE and e.solved
    }
    groups: dict[tuple[str, int, str, str], list[Episode]] = {}
    for e in episodes:
        groups.setdefault((e.suite, e.agents, e.source, e.solver), []).append(e)
    rows = []
    for (suite, n, source, solver), group in groups.items():
        ratios = [
            e.soc / reference[(suite, n, e.scenario)]
            for e in group
            if e.solved and (suite, n, e.scenario) in reference
        ]
        rows.append(
            ComparisonRow(
                suite=suite,
                agents=n,
                solver=solver,
                instances=len(group),
                CSR=_mean([float(e.solved) for e in group]),
                ISR=_mean([e.isr for e in group]),
                soc_ratio=_mean(ratios),
                makespan=_mean([e.makespan for e in group if e.solved]),
                source=source,
                soc_pairs=len(ratios),
                wall_s=_mean([e.wall_s for e in group]),
            )
        )
    order = {name: k for k, name in enumerate(dict.fromkeys(e.suite for e in episodes))}
    return sorted(rows, key=lambda r: (order[r.suite], r.agents, r.source != PANAMA))


def paired(episodes: Sequence[Episode]) -> list[PairedRow]:
    """Every panama solver against every published one, per (suite, N), episode by episode."""
    published: dict[tuple[str, int, str], dict[str, bool]] = {}
    for e in episodes:
        if e.source == PUBLISHED:
            published.setdefault((e.suite, e.agents, e.scenario), {})[e.solver] = e.solved
    names = list(dict.fromkeys(e.solver for e in episodes if e.source == PUBLISHED))
    counts: dict[tuple[str, int, str, str], list[int]] = {}
    for e in episodes:
        if e.source != PANAMA:
            continue
        theirs = published.get((e.suite, e.agents, e.scenario), {})
        for name in names:
            if name not in theirs:
                continue
            cell = counts.setdefault((e.suite, e.agents, e.solver, name), [0, 0, 0, 0])
            cell[(0 if theirs[name] else 2) + (0 if e.solved else 1)] += 1
    return [
        PairedRow(suite, n, solver, name, sum(c), c[0], c[2], c[1], c[3])
        for (suite, n, solver, name), c in counts.items()
    ]


def _cell(value: object) -> object:
    return "" if isinstance(value, float) and math.isnan(value) else value


def write_rows(
    rows: Sequence[ComparisonRow] | Sequence[PairedRow] | Sequence[Episode],
    file: Path,
    kind: type = ComparisonRow,
) -> Path:
    """A CSV of dataclass rows (NaN -> empty cell); ``kind`` gives the header of an empty file."""
    kind = type(rows[0]) if rows else kind
    with open(file, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=[f.name for f in fields(kind)])
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _cell(v) for k, v in asdict(row).items()})
    return file


def read_comparison(file: Path) -> list[ComparisonRow]:
    """``comparison.csv`` back as rows (empty cells -> NaN)."""
    kinds = {f.name: f.type for f in fields(ComparisonRow)}

    def parse(name: str, text: str) -> object:
        if kinds[name] == "int":
            return int(text)
        if kinds[name] == "float":
            return float(text) if text else math.nan
        return text

    with open(file, newline="") as fh:
        return [
            ComparisonRow(**{k: parse(k, v) for k, v in rec.items()})  # type: ignore[arg-type]
            for rec in csv.DictReader(fh)
        ]


__all__ = [
    "PANAMA",
    "PUBLISHED",
    "ComparisonRow",
    "Episode",
    "PairedRow",
    "compare",
    "from_published",
    "paired",
    "read_comparison",
    "write_rows",
]
