"""Regenerate docs/results.md: shipped PANAMA policies against LaCAM* and PIBT+swap on MovingAI.

    python benchmarks/results.py                    # the full protocol (hours on 2 cores)
    python benchmarks/results.py --quick            # 3 scenarios per map, N <= 64 (minutes)
    python benchmarks/results.py --movingai ../shared/movingai --agents 8 16 32

Every ``.scen`` file under ``<movingai>/scen`` is used with its map from ``<movingai>/maps``
(warehouse-10-20-10-2-1 even-1..25, random-32-32-10 random-1, and whatever else is there), with
the first N agents of each file (the MovingAI rule). Two evaluations:

1. network off: ``panama`` and ``panama_cs`` (CS-PIBT shield) against ``lacam`` and
   ``pibt_swap``;
2. network on (the SINR channel and the network-aware tie-breaks): ``panama_net`` and
   ``panama_net_cs`` against ``lacam_net`` and ``pibt_net``.

Links (mean SINR, blackout agent-steps below kappa) are measured along every solution with the
same D-Net, and every solution goes through the checker. Learned policies that are not shipped
yet are left out and named on the page. Outputs: ``docs/results.md``, ``docs/results/``
(results.csv, plots, GIFs of one warehouse episode per policy over the SINR map, at most
``GIF_MAX_FRAMES`` frames each: under 1 MB).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from panama import pretrained
from panama.evaluation.config import EvalConfig
from panama.evaluation.reports import kept_block, summarize, summary_markdown, write_csv
from panama.evaluation.runner import build_instances, run_evaluation
from panama.evaluation.tradeoff import instance_bounds, paired_tradeoff
from panama.viz.plots import plot_results

REPO = Path(__file__).resolve().parents[1]
FULL_AGENTS = (8, 16, 32, 64, 128, 256)
QUICK_AGENTS = (8, 16, 32, 64)
SETTINGS = {  # network setting -> (learned policies, planners)
    False: (("panama", "panama_cs"), ("lacam", "pibt_swap")),
    True: (("panama_net", "panama_net_cs"), ("lacam_net", "pibt_net")),
}
# Frames of each committed GIF: a 175-step warehouse episode at every 3rd-4th step is about
# 0.8 MB (all 175 frames were 2.7 MB); the episode's full paths are in the PNG beside it.
GIF_MAX_FRAMES = 48


def git_revision() -> str:
    proc = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO,
                          capture_output=True, text=True, check=False)
    return proc.stdout.strip() or "unknown"


def policies_for(network: bool) -> tuple[list[str], list[str]]:
    """(policies to run, learned policies missing from the package)."""
    learned, planners = SETTINGS[network]
    shipped = set(pretrained.available())
    have = [p for p in learned if p.removesuffix("_cs") in shipped]
    return have + list(planners), [p for p in learned if p not in have]


def blackout_table(rows: list, bounds: dict[str, tuple[str, int, float]]) -> list[str]:
    """Markdown: mean blackout agent-steps per (map, N) and policy beside the lower bound."""
    bound: dict[tuple[str, int], list[float]] = {}
    for map_name, n, lb in bounds.values():
        bound.setdefault((map_name, n), []).append(lb)
    learned = sorted({r.policy for r in rows if r.policy.startswith("panama")})
    head = "| map | N | " + " | ".join(learned) + " | lower bound |"
    lines = ["## Blackout agent-steps against what any policy could reach", "",
             "Mean over solved runs; lower bound: per agent the fewest blackout steps over paths at "
             "most 10 % longer than its shortest (other agents ignored), summed.", "",
             head, "|" + "---|" * (len(learned) + 3)]
    for (map_name, n), values in sorted(bound.items()):
        cells = []
        for policy in learned:
            got = [r.blackout_steps for r in rows
                   if r.map == map_name and r.agents == n and r.policy == policy and r.solved]
            cells.append(f"{np.mean(got):.1f}" if got else "–")
        lines.append(f"| {map_name} | {n} | " + " | ".join(cells) + f" | {np.mean(values):.1f} |")
    return [*lines, ""]


def _pct(x: float) -> str:
    return "–" if np.isnan(x) else f"{100 * x:.0f}%"


def _two(x: float) -> str:
    return "–" if np.isnan(x) else f"{x:.2f}"


def _success(rows: list, policy: str, map_name: str, n: int) -> float:
    """Share of ``policy``'s runs on (map, N) that solved their instance; NaN without runs."""
    got = [r.solved for r in rows if r.map == map_name and r.agents == n and r.policy == policy]
    return float(np.mean(got)) if got else float("nan")


def targets_section(rows: list, bounds: dict[str, tuple[str, int, float]]) -> list[str]:
    """Markdown: the issue's targets on the warehouse, each with what was measured."""
    lines = ["## Targets on the warehouse", "",
             "Success target: panama >= 95 % for N <= 64 and >= 80 % at N = 256. Trade-off "
             "target: panama_net at most half of panama's blackout agent-steps for at most 10 % "
             "more makespan, N = 8 to 64, on the runs both solved (paired by instance); the "
             "lower bound is summed over the same instances, and 'of the avoidable' is the share "
             "of panama's blackout steps above that bound that panama_net removed.", "",
             "| N | panama success | panama_cs success | pairs | blackout net/off | makespan "
             "net/off | of the avoidable | cs pairs | cs blackout net/off | cs makespan net/off |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    wh = sorted({r.map for r in rows if r.map.startswith("warehouse")})
    by_key = {key: lb for key, (_m, _n, lb) in bounds.items()}
    for map_name in wh:
        for n in sorted({r.agents for r in rows if r.map == map_name}):
            raw = paired_tradeoff(rows, "panama", "panama_net", map_name, n, by_key)
            cs = paired_tradeoff(rows, "panama_cs", "panama_net_cs", map_name, n, by_key)
            lines.append(
                f"| {n} | {_pct(_success(rows, 'panama', map_name, n))} "
                f"| {_pct(_success(rows, 'panama_cs', map_name, n))} | {raw.pairs} "
                f"| {_two(raw.blackout_ratio)} | {_two(raw.makespan_ratio)} "
                f"| {_pct(raw.avoidable_cut)} | {cs.pairs} | {_two(cs.blackout_ratio)} "
                f"| {_two(cs.makespan_ratio)} |"
            )
    return [*lines, ""]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--movingai", type=Path, default=REPO.parent / "shared" / "movingai")
    ap.add_argument("--quick", action="store_true", help="3 scenarios per map, N <= 64")
    ap.add_argument("--agents", type=int, nargs="*", default=None)
    ap.add_argument("--time-limit", type=float, default=None, help="planner seconds per instance")
    ap.add_argument("--max-steps", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=0)
    ap.add_argument("--out", type=Path, default=REPO / "docs" / "results.md")
    args = ap.parse_args()
    scen = args.movingai / "scen"
    if not scen.is_dir():
        raise SystemExit(f"no MovingAI scenarios under {scen}")
    agents = args.agents or list(QUICK_AGENTS if args.quick else FULL_AGENTS)
    time_limit = args.time_limit or (2.0 if args.quick else 10.0)
    assets = args.out.with_suffix("")  # docs/results/
    rows, missing, t0, cfg = [], [], time.perf_counter(), None
    for network in (False, True):
        policies, absent = policies_for(network)
        missing += absent
        cfg = EvalConfig(
            policies=policies, scenarios=[str(scen)], map=None, agents=agents,
            scenario_limit=3 if args.quick else None, max_steps=args.max_steps,
            time_limit_s=time_limit, network=network, link_metrics=True, workers=args.workers,
            animations=0, plots=False, save_paths=False,
        )
        out = assets / ("network-on" if network else "network-off")
        run = run_evaluation(cfg, out)
        shutil.rmtree(out / "partial", ignore_errors=True)  # the journal of a finished run
        rows += run.rows
        gif_scen = sorted(scen.rglob("warehouse-*-even-1.scen"))[:1]
        shown = [p for p in policies if p.startswith("panama") and not p.endswith("_cs")]
        if gif_scen and shown:  # one warehouse episode per learned policy over the SINR map
            gif_cfg = EvalConfig(
                policies=shown, scenarios=[str(gif_scen[0])], agents=[agents[0]],
                max_steps=args.max_steps, time_limit_s=time_limit, network=network,
                link_metrics=True, animations=1, animation_max_frames=GIF_MAX_FRAMES,
                plots=False, save_paths=False,
            )
            run_evaluation(gif_cfg, out / "gif")
            shutil.rmtree(out / "gif" / "partial", ignore_errors=True)
    minutes = (time.perf_counter() - t0) / 60
    write_csv(rows, assets / "results.csv")
    plots = plot_results(rows, assets)
    gifs = sorted(p.relative_to(args.out.parent) for p in assets.glob("network-*/gif/animations/*.gif"))
    lines = [
        "# Results: PANAMA policies on MovingAI benchmarks",
        "",
        f"Regenerated by `{' '.join(['python benchmarks/results.py', *sys.argv[1:]])}` at "
        f"revision `{git_revision()}` in {minutes:.0f} minutes on this machine (2 CPU cores"
        f"{'; 3 scenarios per map' if args.quick else ''}). "
        f"N = {', '.join(map(str, agents))}; planners get {time_limit:g} s per instance; "
        f"episodes end after {args.max_steps} steps; every solution passed the checker unless the "
        "`valid` column says otherwise.",
        "",
    ]
    if missing:
        lines += [f"Not shipped yet, so not in these tables: {', '.join(sorted(set(missing)))}.", ""]
    lines += [summary_markdown(summarize(rows), title="Summary").replace("# Summary", "## Summary"), ""]
    if cfg is not None:
        bounds = instance_bounds(build_instances(cfg))
        lines += targets_section(rows, bounds)
        lines += blackout_table(rows, bounds)
    for name, file in plots.items():
        lines += [f"![{name}]({file.relative_to(args.out.parent).as_posix()})", ""]
    if gifs:
        lines += ["## One warehouse episode per policy", ""]
        lines += [f"![{g.stem}]({g.as_posix()})" for g in gifs] + [""]
    # The network trade-off section belongs to benchmarks/tradeoff_page.py: kept as it was.
    kept = kept_block(args.out.read_text(), "tradeoff") if args.out.is_file() else ""
    args.out.write_text("\n".join(lines) + (f"\n{kept}\n" if kept else ""))
    print(f"wrote {args.out} ({len(rows)} rows, {minutes:.1f} min)")


if __name__ == "__main__":
    main()
