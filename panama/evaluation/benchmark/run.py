"""Run a benchmark: every (suite, N) slice at its suite's horizon through the usual evaluation
(every solution checked, journaled, resumable), then join with the published results.

``out_dir/runs/<suite>/n<N>/`` holds each slice's evaluation run dir (``results.csv``,
``summary.md``, ``paths.npz``, ``partial/``); ``out_dir`` holds ``episodes.csv`` (both sides,
one row per episode), ``comparison.csv``, ``paired.csv``, ``comparison.md`` and the plots.
``resume=<old out_dir>`` resumes each slice from its journal there.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

from panama.evaluation.benchmark.compare import (
    PANAMA,
    ComparisonRow,
    Episode,
    PairedRow,
    compare,
    from_published,
    paired,
    write_rows,
)
from panama.evaluation.benchmark.published import read_published
from panama.evaluation.benchmark.suites import SuiteSlice, plan_slices, resolve_root
from panama.evaluation.benchmark.tables import comparison_markdown
from panama.evaluation.config import EvalConfig
from panama.evaluation.runner import run_evaluation
from panama.evaluation.types import EvalRun
from panama.mapf.checker import isr

log = logging.getLogger(__name__)


@dataclass
class BenchmarkRun:
    """What a benchmark run produced (``files``: name -> path)."""

    episodes: list[Episode]
    comparison: list[ComparisonRow]
    pairs: list[PairedRow]
    notes: list[str]
    files: dict[str, Path] = field(default_factory=dict)


def slice_config(cfg: EvalConfig, part: SuiteSlice, resume: Path | None) -> EvalConfig:
    """The evaluation of one slice: its files, whole (N = the file's), at the suite's horizon."""
    return dataclasses.replace(
        cfg,
        benchmark=None,
        scenarios=[str(p) for p in part.scenarios],
        map=str(part.maps),
        agents=[part.agents],
        max_steps=part.horizon,
        scenario_limit=None,
        plots=False,
        animations=0,
        out_dir=None,
        resume=str(resume) if resume is not None else None,
    )


def episodes_of(run: EvalRun, part: SuiteSlice) -> list[Episode]:
    """The slice's rows as episodes; ISR is read at the horizon (a longer plan is cut there)."""
    out = []
    for row, sol in zip(run.rows, run.solutions, strict=True):
        solved = bool(row.solved)
        out.append(
            Episode(
                suite=part.suite,
                agents=part.agents,
                scenario=row.scenario,
                solver=row.policy,
                source=PANAMA,
                solved=solved,
                isr=isr(sol.paths[: part.horizon + 1], sol.goals),
                soc=row.sum_of_costs if solved else math.nan,
                makespan=row.makespan if solved else math.nan,
                wall_s=row.wall_s,
            )
        )
    return out


def _slice_dir(out_dir: Path, part: SuiteSlice) -> Path:
    return out_dir / "runs" / part.suite / f"n{part.agents}"


def _resume_dir(cfg: EvalConfig, part: SuiteSlice) -> Path | None:
    """The slice's run dir under ``cfg.resume``, if that slice had started there."""
    if not cfg.resume:
        return None
    old = _slice_dir(Path(cfg.resume).expanduser(), part)
    return old if (old / "partial").is_dir() else None


def run_benchmark(cfg: EvalConfig, out_dir: str | Path) -> BenchmarkRun:
    """Run ``cfg.policies`` on ``cfg.benchmark``'s slices and write the comparison."""
    from tqdm.auto import tqdm

    if cfg.benchmark is None:
        raise ValueError("run_benchmark needs cfg.benchmark (benchmark=pogema)")
    out_dir = Path(out_dir)
    root = resolve_root(cfg.benchmark.root)
    published = read_published(root / "published.csv")
    slices, notes = plan_slices(cfg.benchmark, root)
    for line in notes:
        log.warning("skipped: %s", line)
    episodes: list[Episode] = []
    invalid = 0
    bar = tqdm(slices, desc="benchmark", unit="slice", disable=not cfg.progress)
    for part in bar:
        bar.set_postfix_str(f"{part.suite} N={part.agents}")
        run = run_evaluation(
            slice_config(cfg, part, _resume_dir(cfg, part)), _slice_dir(out_dir, part)
        )
        invalid += sum(1 for r in run.rows if not r.valid)
        episodes += episodes_of(run, part)
    bar.close()
    covered = {e.scenario for e in episodes}
    episodes += from_published(published, covered)
    rows, pairs = compare(episodes), paired(episodes)
    notes = [
        f"benchmark root: {root}; {len(slices)} (suite, N) slices, {len(covered)} instances, "
        f"horizons {sorted({p.horizon for p in slices})}",
        f"{invalid} invalid solution(s) among this project's episodes (counted as failures)",
        *[f"skipped: {line}" for line in notes],
    ]
    out_dir.mkdir(parents=True, exist_ok=True)
    files = {
        "episodes": write_rows(episodes, out_dir / "episodes.csv", Episode),
        "comparison": write_rows(rows, out_dir / "comparison.csv"),
        "paired": write_rows(pairs, out_dir / "paired.csv"),
    }
    files["markdown"] = out_dir / "comparison.md"
    files["markdown"].write_text(comparison_markdown(rows, pairs, notes=notes))
    if cfg.plots:
        from panama.viz.benchmark import plot_benchmark

        files.update(plot_benchmark(rows, out_dir / "plots"))
    return BenchmarkRun(episodes, rows, pairs, notes, files)


__all__ = ["BenchmarkRun", "episodes_of", "run_benchmark", "slice_config"]
