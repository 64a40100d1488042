"""Blackouts against makespan: the shield's two coverage knobs, beside the network-aware planners.

    python benchmarks/tradeoff_curve.py                           # warehouse, N = 8-64, 25 scenarios
    python benchmarks/tradeoff_curve.py --agents 8 16 --scenario-limit 5 --weights 1 --costs 2
    python benchmarks/tradeoff_curve.py --map room-32-32-4 --generated 25   # no .scen needed
    python benchmarks/tradeoff_curve.py --map warehouse-5-8-4-6-2-m --generated 16 --family

One evaluation of ``panama_cs`` per ``shield_sinr_weight`` (``panama_cs@w<weight>``) and per
``shield_blackout_cost`` (``panama_cs@c<cost>``), the other knob at 0, and one with both at 0
(``panama_cs@w0``): the policy sees its usual network-off observation; only the shield's
ranking reads D-Net's SINR map. ``--net-policies`` (e.g. ``panama_net_cs``) run with the
network on, once per ``--env-costs`` value of the env's blackout cost (``<entry>@e<cost>``).
Then the network-aware planners (``lacam_net``, ``pibt_net``, ``pibt_swap_net``, network on)
and the plain ones (``lacam``, ``pibt_swap``). Blackout agent-steps are measured with the same
D-Net on every solution. Per N the table compares each policy with ``panama_cs`` at weight 0
and with ``lacam_net`` on the instances both solved (ratios of the sums, as
:func:`panama.evaluation.tradeoff.paired_tradeoff` defines them), beside the blackout lower
bound; the plot draws mean blackout agent-steps against mean makespan over the instances every
policy solved, one curve per knob. Writes ``tradeoff.csv``, ``tradeoff.md`` and
``tradeoff.png`` under ``--out``; the run dirs under it keep their journals, so a second call
with the same settings reads the results back (docs/results.md's trade-off section is
``benchmarks/tradeoff_page.py``).
"""

from __future__ import annotations

import argparse
import subprocess
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from panama.evaluation.config import EvalConfig
from panama.evaluation.reports import write_csv
from panama.evaluation.runner import build_instances
from panama.evaluation.tradeoff import instance_bounds, paired_tradeoff
from panama.evaluation.tradeoff_sweep import Entry, run_entries, tagged
from panama.evaluation.types import ResultRow

REPO = Path(__file__).resolve().parents[1]
SHIELDED = "panama_cs"
REFERENCE_PLANNER = "lacam_net"


def weighted_name(weight: float) -> str:
    return f"{SHIELDED}@w{weight:g}"


Bounds = dict[str, tuple[str, int, float]]  # instance key -> (map, N, blackout lower bound)


def instances_of(args: argparse.Namespace) -> tuple[dict[str, Any], str]:
    """The EvalConfig fields naming the instances, and how the table names them."""
    if args.generated:
        map_file = Path(args.movingai, "maps", f"{args.map}.map")
        if args.family or not map_file.is_file():  # a generated family: a map per instance
            return ({"instances": {"family": args.map, "count": args.generated,
                                   "swap_fraction": 0.0}},
                    f"{args.generated} generated instances (map and random starts and goals "
                    "per seed)")
        return ({"instances": {"family": str(map_file), "count": args.generated,
                               "swap_fraction": 0.0}},
                f"{args.generated} instances, random starts and goals on the MovingAI map")
    scen = sorted(Path(args.movingai, "scen").rglob(f"{args.map}-even-*.scen"),
                  key=lambda p: int(p.stem.rsplit("-", 1)[1]))[: args.scenario_limit]
    if not scen:
        raise SystemExit(f"no {args.map}-even-*.scen under {args.movingai}/scen "
                         "(--generated K: K instances with random starts and goals on its map)")
    return ({"scenarios": [str(p) for p in scen], "map": str(Path(args.movingai, "maps"))},
            f"even-1..{len(scen)}")


def entries_of(args: argparse.Namespace) -> list[Entry]:
    """The knobs on ``panama_cs``, the ``--net-policies`` at their costs, then the planners."""
    entries = [Entry(weighted_name(0.0), SHIELDED, False)]
    entries += [Entry(weighted_name(w), SHIELDED, False, shield_sinr_weight=w)
                for w in args.weights if w > 0]
    entries += [tagged(SHIELDED, False, shield=c) for c in args.costs if c > 0]
    entries += [tagged(policy, True, env=cost, shield=shield) for policy in args.net_policies
                for cost in args.env_costs for shield in args.net_shield_costs]
    entries += [Entry(p, p, True) for p in ("lacam_net", "pibt_net", "pibt_swap_net")]
    return entries + [Entry(p, p, False) for p in ("lacam", "pibt_swap")]


def run_all(args: argparse.Namespace) -> tuple[list[ResultRow], Bounds]:
    which, _ = instances_of(args)
    common = dict(**which, agents=list(args.agents), max_steps=args.max_steps, link_metrics=True,
                  time_limit_s=args.time_limit, workers=args.workers, plots=False,
                  animations=0, save_paths=False, progress=True)
    rows = run_entries(entries_of(args), common, Path(args.out))
    bounds = instance_bounds(build_instances(EvalConfig(policies=["pibt"], **common)))
    return rows, bounds


def table(rows: Sequence[ResultRow], bounds: Bounds, map_name: str, agents: Sequence[int]) -> str:
    policies = list(dict.fromkeys(r.policy for r in rows))
    base = weighted_name(0.0) if weighted_name(0.0) in policies else policies[0]
    lines = ["| N | policy | solved | blackout / makespan vs " + base + " (pairs) | blackout / "
             "makespan vs " + REFERENCE_PLANNER + " (pairs) | mean blackout | mean makespan |",
             "|---|---|---|---|---|---|---|"]
    for n in agents:
        group = [r for r in rows if r.agents == n and r.map == map_name]
        runs = {p: [r for r in group if r.policy == p] for p in policies}
        for p in policies:
            solved = [r for r in runs[p] if r.solved]
            cells = []
            for ref in (base, REFERENCE_PLANNER):
                t = paired_tradeoff(group, ref, p, map_name, n)
                cells.append(f"{t.blackout_ratio:.2f} / {t.makespan_ratio:.3f} ({t.pairs})"
                             if t.pairs and p != ref else "–")
            mean_b = sum(r.blackout_steps for r in solved) / max(len(solved), 1)
            mean_m = sum(r.makespan for r in solved) / max(len(solved), 1)
            lines.append(f"| {n} | {p} | {len(solved)}/{len(runs[p])} | {cells[0]} | {cells[1]} "
                         f"| {mean_b:.1f} | {mean_m:.1f} |")
        lb = [b for m, k, b in bounds.values() if m == map_name and k == n]
        if lb:
            lines.append(f"| {n} | lower bound | {len(lb)} instances | – | – | "
                         f"{sum(lb) / len(lb):.1f} | – |")
    return "\n".join(lines) + ("\n\nLower bound: per agent the fewest blackout steps over paths "
                               "at most 10 % longer than its shortest, other agents ignored, "
                               "summed; mean over all instances." if bounds else "")


def plot(rows: Sequence[ResultRow], bounds: Bounds, map_name: str, agents: Sequence[int],
         file: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(agents), figsize=(4.2 * len(agents), 3.6), squeeze=False)
    policies = list(dict.fromkeys(r.policy for r in rows))
    for ax, n in zip(axes[0], agents, strict=True):
        group = [r for r in rows if r.agents == n and r.map == map_name]
        keys = set.intersection(*({r.instance for r in group if r.policy == p and r.solved}
                                  for p in policies))
        point = {}
        for p in policies:
            mine = [r for r in group if r.policy == p and r.instance in keys]
            if mine:
                point[p] = (sum(r.makespan for r in mine) / len(mine),
                            sum(r.blackout_steps for r in mine) / len(mine))
        base = weighted_name(0.0)
        for knob, label in (("w", "SINR weight"), ("c", "blackout cost")):
            names = [p for p in policies if p in point and (p == base or p.startswith(
                f"{SHIELDED}@{knob}"))]
            if len(names) > 1:
                ax.plot(*zip(*(point[p] for p in names), strict=True), "o-",
                        label=f"{SHIELDED}, {label}")
                for p in names:
                    ax.annotate(p.split("@")[1], point[p], textcoords="offset points",
                                xytext=(4, 4), fontsize=8)
        curves: dict[str, list[str]] = {}  # a --net-policies entry: one curve over --env-costs
        for p in point:
            if "@e" in p:
                curves.setdefault(p.split("@e")[0], []).append(p)
        for entry, names in curves.items():
            ax.plot(*zip(*(point[p] for p in names), strict=True), "^-",
                    label=f"{entry}, env blackout cost")
            for p in names:
                ax.annotate("e" + p.split("@e")[1], point[p], textcoords="offset points",
                            xytext=(4, -10), fontsize=8)
        for p, (x, y) in point.items():
            if "@" not in p:  # the planners: one point each
                ax.plot(x, y, "s", label=p)
        lb = [bounds[k][2] for k in keys if k in bounds]
        if lb and len(lb) == len(keys):
            ax.axhline(sum(lb) / len(lb), color="grey", ls="--", lw=1, label="lower bound")
        ax.set_title(f"{map_name}, N = {n} ({len(keys)} instances all solved)", fontsize=9)
        ax.set_xlabel("mean makespan")
        ax.set_ylabel("mean blackout agent-steps")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(file, dpi=110)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--movingai", default=str(REPO.parent / "shared" / "movingai"))
    ap.add_argument("--map", default="warehouse-10-20-10-2-1")
    ap.add_argument("--agents", type=int, nargs="+", default=[8, 16, 32, 64])
    ap.add_argument("--weights", type=float, nargs="+", default=[1.0, 4.0],
                    help="shield SINR weights (besides 0)")
    ap.add_argument("--costs", type=int, nargs="+", default=[1, 2, 4],
                    help="shield blackout costs (besides 0)")
    ap.add_argument("--net-policies", nargs="*", default=[],
                    help="entries evaluated with the network on (e.g. panama_net_cs), once per "
                         "--env-costs value of the env's blackout cost")
    ap.add_argument("--env-costs", type=int, nargs="+", default=[0, 2])
    ap.add_argument("--net-shield-costs", type=int, nargs="+", default=[0],
                    help="the shield's blackout cost for --net-policies (each with every "
                         "--env-costs value; tag e<env>s<shield>)")
    ap.add_argument("--scenario-limit", type=int, default=25)
    ap.add_argument("--generated", type=int, default=0,
                    help="K > 0: K instances with random starts and goals on the map instead "
                         "of its even scenarios")
    ap.add_argument("--family", action="store_true",
                    help="with --generated: the in-project generator of the map family (a new "
                         "map per instance), not the MovingAI file of that name")
    ap.add_argument("--time-limit", type=float, default=2.0, help="planner seconds")
    ap.add_argument("--max-steps", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="/tmp/panama-tradeoff")
    args = ap.parse_args()
    t0 = time.perf_counter()
    rows, bounds = run_all(args)
    out = Path(args.out)
    write_csv(rows, out / "tradeoff.csv")
    rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True,
                         text=True, check=False).stdout.strip() or "unknown"
    md = (f"{args.map}, {instances_of(args)[1]}, revision {rev}, "
          f"{(time.perf_counter() - t0) / 60:.0f} minutes\n\n"
          + table(rows, bounds, args.map, args.agents))
    (out / "tradeoff.md").write_text(md + "\n")
    plot(rows, bounds, args.map, args.agents, out / "tradeoff.png")
    print(md)
    print(f"\n{out}/tradeoff.csv, tradeoff.md, tradeoff.png")


if __name__ == "__main__":
    main()
