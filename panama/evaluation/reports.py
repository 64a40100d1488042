"""Results on disk: ``results.csv`` (one row per instance), ``summary.md``, paths, plots, GIFs.

The summary groups rows by (map, N, policy, network): success rate (strict: reached + valid),
valid share, mean ISR, mean makespan and sum of costs over solved rows (over reached rows for
a lower-bound planner, marked ``lb``), mean wall time, mean time to the first solution (LaCAM*'s
``wall_s`` is its whole anytime budget; its first solution usually comes far earlier), mean SINR
and blackout agent-steps.
"""

from __future__ import annotations

import csv
import logging
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from panama.evaluation.animate import animate_run
from panama.evaluation.config import EvalConfig
from panama.evaluation.metrics import LOWER_BOUND_POLICIES
from panama.evaluation.types import EvalRun, ResultRow
from panama.mapf.solutions import save_paths
from panama.viz.plots import plot_results

log = logging.getLogger(__name__)


def row_record(row: ResultRow) -> dict[str, object]:
    """A row as CSV cells (NaN -> empty)."""
    return {
        k: ("" if isinstance(v, float) and math.isnan(v) else v) for k, v in row.as_dict().items()
    }


def write_csv(rows: Iterable[ResultRow], file: Path) -> Path:
    with open(file, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=ResultRow.columns())
        writer.writeheader()
        for row in rows:
            writer.writerow(row_record(row))
    return file


def _parse(value: str, kind: type) -> object:
    if kind is bool:
        return value == "True"
    if kind is int:
        return int(value)
    if kind is float:
        return float(value) if value != "" else math.nan
    return value


_TYPES = {"bool": bool, "int": int, "float": float, "str": str}
_KINDS = {name: _TYPES.get(str(ann), str) for name, ann in ResultRow.__annotations__.items()}


def row_from_record(rec: dict[str, str]) -> ResultRow:
    """A ``results.csv`` record back as a row (types restored, empty cells -> NaN)."""
    return ResultRow(**{k: _parse(v, _KINDS[k]) for k, v in rec.items()})  # type: ignore[arg-type]


def read_csv(file: Path) -> list[ResultRow]:
    """Read ``results.csv`` back into rows (types restored, empty cells -> NaN)."""
    with open(file, newline="") as fh:
        return [row_from_record(rec) for rec in csv.DictReader(fh)]


@dataclass(frozen=True)
class SummaryRow:
    map: str
    agents: int
    policy: str
    network: bool
    runs: int
    success: float
    valid: float
    isr: float
    makespan: float
    sum_of_costs: float
    soc_ratio: float  # mean SoC / SoC lower bound over the same rows
    lower_bound: bool  # makespan/SoC averaged over reached (not solved) rows
    wall_s: float
    first_solution_s: float  # mean over runs that found a solution (NaN: none did / not reported)
    step_ms: float
    mean_sinr_db: float
    blackout_steps: float


def _mean(values: Sequence[float]) -> float:
    vals = [v for v in values if not math.isnan(v)]
    return float(np.mean(vals)) if vals else math.nan


def summarize(rows: Sequence[ResultRow]) -> list[SummaryRow]:
    groups: dict[tuple[str, int, str, bool], list[ResultRow]] = {}
    for r in rows:
        groups.setdefault((r.map, r.agents, r.policy, r.network), []).append(r)
    out = []
    for (map_name, n, policy, net), group in sorted(groups.items()):
        bound = policy in LOWER_BOUND_POLICIES and not any(r.solved for r in group)
        costed = [r for r in group if (r.reached if bound else r.solved)]
        out.append(
            SummaryRow(
                map=map_name,
                agents=n,
                policy=policy,
                network=net,
                runs=len(group),
                success=_mean([float(r.solved) for r in group]),
                valid=_mean([float(r.valid) for r in group]),
                isr=_mean([r.isr for r in group]),
                makespan=_mean([r.makespan for r in costed]),
                sum_of_costs=_mean([r.sum_of_costs for r in costed]),
                soc_ratio=_mean([r.sum_of_costs / max(r.soc_lower_bound, 1) for r in costed]),
                lower_bound=bound,
                wall_s=_mean([r.wall_s for r in group]),
                first_solution_s=_mean([r.first_solution_s for r in group]),
                step_ms=1e3 * _mean([r.step_wall_s for r in group]),
                mean_sinr_db=_mean([r.mean_sinr_db for r in group]),
                blackout_steps=_mean([r.blackout_steps for r in group]),
            )
        )
    return out


def _fmt(x: float, digits: int = 1) -> str:
    return "–" if math.isnan(x) else f"{x:.{digits}f}"


def summary_markdown(
    summary: Sequence[SummaryRow], *, verdict: str = "", title: str = "Evaluation summary",
    notes: Sequence[str] = (),
) -> str:
    """The summary table, its legend, the validation ``verdict`` and ``notes`` (e.g. the agent
    counts no scenario could serve), each note on a line of its own."""
    head = (
        "| map | N | policy | net | runs | success | valid | ISR | makespan | SoC | "
        "SoC/LB | wall s | first s | ms/step | SINR dB | blackout |"
    )
    lines = [f"# {title}", "", head, "|" + "---|" * 16]
    for s in summary:
        lb = " (lb)" if s.lower_bound else ""
        lines.append(
            f"| {s.map} | {s.agents} | {s.policy} | {'on' if s.network else 'off'} | {s.runs} | "
            f"{s.success:.0%} | {s.valid:.0%} | {_fmt(s.isr, 2)} | {_fmt(s.makespan)}{lb} | "
            f"{_fmt(s.sum_of_costs)}{lb} | {_fmt(s.soc_ratio, 3)} | {_fmt(s.wall_s, 3)} | "
            f"{_fmt(s.first_solution_s, 3)} | "
            f"{_fmt(s.step_ms, 2)} | {_fmt(s.mean_sinr_db)} | {_fmt(s.blackout_steps)} |"
        )
    lines += [
        "",
        "success = all agents on their goals with a valid solution within max_steps; "
        "makespan and SoC are means over solved runs ((lb): over runs of a "
        "collision-ignoring lower bound); SoC/LB = SoC / sum of shortest distances; "
        "wall s = time in the policy (LaCAM*: its whole anytime budget), first s = time to the "
        "first solution (LaCAM*'s first plan; = wall s for one-shot planners; – for env "
        "policies); "
        "SINR and blackout (agent-steps with SINR < kappa) along the paths.",
    ]
    if verdict:
        lines += ["", f"**{verdict}**"]
    for note in notes:
        lines += ["", f"**{note}**"]
    return "\n".join(lines) + "\n"


def splice_block(text: str, name: str, block: str) -> str:
    """``text`` with the part between ``<!-- name:begin -->`` and ``<!-- name:end -->``
    replaced by ``block`` (appended, with its markers, when the markers are absent), so two
    scripts can each regenerate their own part of one page."""
    begin, end = f"<!-- {name}:begin -->", f"<!-- {name}:end -->"
    new = f"{begin}\n{block.strip()}\n{end}"
    if begin in text and end in text.split(begin, 1)[1]:
        head, rest = text.split(begin, 1)
        return head + new + rest.split(end, 1)[1]
    return (text.rstrip() + "\n\n" if text.strip() else "") + new + "\n"


def kept_block(text: str, name: str) -> str:
    """The part of ``text`` between ``name``'s markers, markers included ("" when absent)."""
    begin, end = f"<!-- {name}:begin -->", f"<!-- {name}:end -->"
    if begin not in text or end not in text.split(begin, 1)[1]:
        return ""
    return begin + text.split(begin, 1)[1].split(end, 1)[0] + end


def write_outputs(run: EvalRun, cfg: EvalConfig, out_dir: Path, *, verdict: str,
                  notes: Sequence[str] = ()) -> dict[str, Path]:
    """CSV, summary, paths, plots and animations under ``out_dir``; returns {name: path}."""
    out_dir.mkdir(parents=True, exist_ok=True)
    files = {"csv": write_csv(run.rows, out_dir / "results.csv")}
    summary = summarize(run.rows)
    files["summary"] = out_dir / "summary.md"
    files["summary"].write_text(summary_markdown(summary, verdict=verdict, notes=notes))
    if cfg.save_paths:
        files["paths"] = save_paths(out_dir / "paths.npz", run.solutions)
    if cfg.plots:
        files.update(plot_results(run.rows, out_dir / "plots", LOWER_BOUND_POLICIES))
    if cfg.animations:
        files.update(animate_run(run, cfg, out_dir / "animations"))
    log.info("results in %s", out_dir)
    return files


__all__ = [
    "SummaryRow",
    "kept_block",
    "read_csv",
    "row_from_record",
    "row_record",
    "splice_block",
    "summarize",
    "summary_markdown",
    "write_csv",
    "write_outputs",
]
