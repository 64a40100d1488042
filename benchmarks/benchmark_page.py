"""Regenerate docs/benchmark.md: panama's policies and planners on the POGEMA benchmark, beside
the published LaCAM, MAPF-GPT(-DDG), SCRIMP, EPH and DCC, instance by instance.

    python benchmarks/benchmark_page.py                      # the full dev half (64 per (suite, N))
    python benchmarks/benchmark_page.py --limit 4            # 4 instances per (suite, N), minutes
    python benchmarks/benchmark_page.py --resume /tmp/pogema-full   # continue a killed run

It runs the same thing as ``python -m panama.evaluate benchmark=pogema workers=2`` (every
solution checked, journaled under ``--out``) and writes the page with the exact command, the
revision, the time it took and the tables; the plots go to docs/img/benchmark_*.png.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import time
from pathlib import Path

from panama.evaluation.benchmark import BenchmarkConfig
from panama.evaluation.benchmark.run import BenchmarkRun, run_benchmark
from panama.evaluation.benchmark.tables import METRICS, comparison_markdown, metric_table
from panama.evaluation.config import EvalConfig

REPO = Path(__file__).resolve().parents[1]
POLICIES = ("panama", "panama_sample", "panama_cs", "lacam", "pibt_swap")

RULES = """\
## Rules, and where they differ

- **Instances.** Each `.scen` file of `<suite>/scen/n<N>/` is one instance with exactly N agents,
  run whole (not the first N agents of a longer file). These are the instances behind the
  published results; the results are joined with `published.csv` by the file's name.
- **Horizon.** Each suite's own: 128 steps (random, mazes, warehouse), 256 (movingai city
  crops). A solution that needs more steps is a failure, and its ISR is read at the horizon.
- **CSR, ISR, SoC, makespan** as published: CSR = every agent on its goal at once within the
  horizon; ISR = share of agents on their goals at the end; SoC = the sum over agents of the
  step at which each last arrived at its goal (leaving and coming back counts the last
  arrival); makespan = the largest of those steps. This project computes them with the same
  definitions (`panama.mapf.checker.agent_costs`), and its LaCAM* finds the published LaCAM's
  costs on these instances (a test checks it instance by instance).
- **SoC ratio** = a solver's SoC / the published LaCAM's SoC on the instances both solved,
  averaged; makespan is the mean over the solver's own solved instances.
- **Every solution of this project is checked** by the independent checker (vertex and swap
  conflicts, obstacles, moves of one cell); an invalid solution counts as a failure.
- **Conflicts.** The published solvers ran in POGEMA with "soft" collisions: all agents move at
  once; a move into a cell that another agent also claims (or stays in), or a swap, fails and the
  agent stays, and so do the agents behind it. panama's env lets the *higher-priority* of the
  claimants move and stops the others, with the same cascade; following and rotations are
  allowed in both. A policy that asks for a conflicting move loses it in both; only who loses
  differs. The planners (LaCAM, LaCAM*, PIBT) produce conflict-free plans, for which both rules
  agree. Both rules yield plans that pass the same checker, so costs and CSR mean the same thing.
- **Observations.** The published learned solvers see POGEMA's observations (MAPF-GPT: tokens
  of a local window and A* costs); panama's policy sees its own (an 11x11 or 15x15 window of
  obstacles, agents, higher-priority intentions, and goal and A* waypoint features). Each
  solver is scored on the same instances under the same horizon, as the field compares them.
- **Time.** panama's seconds per episode are measured on this machine (a 2-core CPU, no GPU;
  LaCAM* spends its whole anytime budget, 1 s); learned policies on one map are run in batches
  of up to 16 episodes (the time is the batch's divided by its size). The published
  `runtime_s` comes from hardware the source does not state: compare it as orders of magnitude.
"""


def git_revision() -> str:
    proc = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=False,
    )
    return proc.stdout.strip() or "unknown"


def headline(run: BenchmarkRun) -> str:
    """CSR per suite at its largest N covered, for the solvers that matter most."""
    keep = (*POLICIES, "LaCAM", "MAPF-GPT-DDG-2M", "MAPF-GPT-85M", "SCRIMP")
    largest: dict[str, int] = {}
    for r in run.comparison:
        largest[r.suite] = max(largest.get(r.suite, 0), r.agents)
    rows = [r for r in run.comparison if r.agents == largest[r.suite] and r.solver in keep]
    return metric_table(rows, METRICS[0])


def page(
    run: BenchmarkRun,
    command: str,
    minutes: float,
    plots: dict[str, str],
    note: str = "",
    revision: str | None = None,
) -> str:
    lines = [
        "# The POGEMA benchmark: panama beside the field's solvers",
        "",
        f"Generated by `{command}` at revision `{revision or git_revision()}` in {minutes:.0f} "
        "minutes on "
        "this machine (2 CPU cores, no GPU). The same run: `python -m panama.evaluate "
        "benchmark=pogema workers=2` (see docs/evaluation.md). Instances: the shared half of the "
        "POGEMA benchmark (the instances of the published MAPF-GPT, SCRIMP, EPH, DCC and LaCAM "
        "results); nothing in this project was trained or tuned on them.",
        "",
        *([f"**Conditions.** {note}", ""] if note else []),
        "## Headline: CSR at each suite's largest N",
        "",
        headline(run),
        "",
        *[f"![{name}]({path})" for name, path in plots.items()],
        "",
        RULES,
        comparison_markdown(
            run.comparison, run.pairs, title="All results", notes=run.notes
        ).replace("# All results", "## All results", 1),
    ]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", default=str(REPO.parent / "shared" / "pogema-benchmark"))
    ap.add_argument("--limit", type=int, default=None, help="instances per (suite, N)")
    ap.add_argument("--suites", nargs="*", default=[])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--time-limit", type=float, default=1.0, help="LaCAM*'s budget (s)")
    ap.add_argument("--out", default="/tmp/panama-pogema-benchmark", help="run dir (journal)")
    ap.add_argument("--resume", default=None, help="an earlier --out to continue")
    ap.add_argument("--page", default=str(REPO / "docs" / "benchmark.md"))
    ap.add_argument("--note", default="", help="conditions of the run, printed on the page")
    ap.add_argument("--revision", default=None, help="the revision that ran (default: HEAD)")
    ap.add_argument(
        "--minutes",
        type=float,
        default=None,
        help="the run's wall time, for a page made from a finished --resume run",
    )
    args = ap.parse_args()
    cfg = EvalConfig(
        benchmark=BenchmarkConfig(suites=args.suites, limit=args.limit, root=args.root),
        policies=list(POLICIES),
        time_limit_s=args.time_limit,
        link_metrics=False,
        workers=args.workers,
        save_paths=False,
        resume=args.resume,
    )
    t0 = time.perf_counter()
    run = run_benchmark(cfg, args.out)
    minutes = args.minutes if args.minutes is not None else (time.perf_counter() - t0) / 60
    img = REPO / "docs" / "img"
    plots = {}
    for key, file in run.files.items():
        if key.startswith("plot_"):
            target = img / f"benchmark_{file.name}"
            shutil.copyfile(file, target)
            plots[key.removeprefix("plot_")] = f"img/{target.name}"
    limit = f" --limit {args.limit}" if args.limit else ""
    suites = f" --suites {' '.join(args.suites)}" if args.suites else ""
    command = f"python benchmarks/benchmark_page.py{limit}{suites}"
    if args.resume:
        command += f" --resume {args.resume}"
    Path(args.page).write_text(page(run, command, minutes, plots, args.note, args.revision))
    print(Path(args.page).read_text())


if __name__ == "__main__":
    main()
