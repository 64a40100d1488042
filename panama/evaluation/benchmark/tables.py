"""Markdown tables of a benchmark comparison: one table per metric, a row per (suite, N), a
column per solver (this project's first, then the published ones), and the paired counts."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from panama.evaluation.benchmark.compare import PANAMA, ComparisonRow, PairedRow

Metric = tuple[str, str, Callable[[ComparisonRow], str]]


def _num(x: float, digits: int) -> str:
    return "–" if math.isnan(x) else f"{x:.{digits}f}"


def magnitude(seconds: float) -> str:
    """An order of magnitude (``~0.1 s``): for times measured on hardware nobody states."""
    if math.isnan(seconds) or seconds <= 0:
        return "–"
    exp = math.floor(math.log10(seconds) + 0.5)
    return f"~{10.0**exp:g}"


METRICS: tuple[Metric, ...] = (
    (
        "CSR",
        "share of instances with every agent on its goal within the horizon",
        lambda r: _num(r.CSR, 2),
    ),
    (
        "SoC ratio",
        "mean SoC / published LaCAM's SoC, on the instances both solved",
        lambda r: _num(r.soc_ratio, 3),
    ),
    ("ISR", "mean share of agents on their goals at the end", lambda r: _num(r.ISR, 2)),
    ("makespan", "mean makespan over the solver's solved instances", lambda r: _num(r.makespan, 1)),
    (
        "seconds per episode",
        "this project: measured here; published: order of magnitude only "
        "(their hardware is not stated)",
        lambda r: _num(r.wall_s, 3) if r.source == PANAMA else magnitude(r.wall_s),
    ),
)


def solvers(rows: Sequence[ComparisonRow]) -> list[str]:
    """Column order: this project's solvers in run order, then the published ones."""
    ours = [r.solver for r in rows if r.source == PANAMA]
    theirs = [r.solver for r in rows if r.source != PANAMA]
    return list(dict.fromkeys(ours + theirs))


def metric_table(rows: Sequence[ComparisonRow], metric: Metric) -> str:
    """One metric: rows (suite, N, instances), a column per solver."""
    name, meaning, cell = metric
    cols = solvers(rows)
    by_key: dict[tuple[str, int], dict[str, ComparisonRow]] = {}
    for r in rows:
        by_key.setdefault((r.suite, r.agents), {})[r.solver] = r
    lines = [
        f"**{name}**: {meaning}.",
        "",
        "| suite | N | inst | " + " | ".join(cols) + " |",
        "|---" * (3 + len(cols)) + "|",
    ]
    for (suite, n), cells in by_key.items():
        inst = max((r.instances for r in cells.values() if r.source == PANAMA), default=0)
        values = [cell(cells[c]) if c in cells else "" for c in cols]
        lines.append(f"| {suite} | {n} | {inst} | " + " | ".join(values) + " |")
    return "\n".join(lines)


def paired_table(rows: Sequence[PairedRow], solver: str) -> str:
    """``solver`` against each published solver: +a = instances only it solved, −b = only the
    published one did."""
    mine = [r for r in rows if r.solver == solver]
    cols = list(dict.fromkeys(r.published for r in mine))
    by_key: dict[tuple[str, int], dict[str, PairedRow]] = {}
    for r in mine:
        by_key.setdefault((r.suite, r.agents), {})[r.published] = r
    lines = [
        f"**{solver}, paired**: +a = instances {solver} solved and the published solver "
        "did not, −b = the reverse.",
        "",
        "| suite | N | " + " | ".join(cols) + " |",
        "|---" * (2 + len(cols)) + "|",
    ]
    for (suite, n), cells in by_key.items():
        values = [
            f"+{cells[c].only_solver} / −{cells[c].only_published}" if c in cells else ""
            for c in cols
        ]
        lines.append(f"| {suite} | {n} | " + " | ".join(values) + " |")
    return "\n".join(lines)


def comparison_markdown(
    rows: Sequence[ComparisonRow],
    pairs: Sequence[PairedRow],
    *,
    title: str = "Benchmark comparison",
    notes: Sequence[str] = (),
) -> str:
    """Every metric table, then one paired table per solver of this project."""
    parts = [f"# {title}", ""]
    parts += [f"- {n}" for n in notes]
    if notes:
        parts.append("")
    for metric in METRICS:
        parts += [metric_table(rows, metric), ""]
    for solver in dict.fromkeys(r.solver for r in pairs):
        parts += [paired_table(pairs, solver), ""]
    return "\n".join(parts)


def console_table(rows: Sequence[ComparisonRow]) -> str:
    """CSR and SoC ratio per (suite, N) and solver, for the terminal."""
    return metric_table(rows, METRICS[0]) + "\n\n" + metric_table(rows, METRICS[1]) + "\n"


__all__ = [
    "METRICS",
    "comparison_markdown",
    "console_table",
    "magnitude",
    "metric_table",
    "paired_table",
    "solvers",
]
