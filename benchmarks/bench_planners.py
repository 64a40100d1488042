"""PIBT and LaCAM* on the shared MovingAI scenarios: success, makespan, SoC and time vs N.

Usage:
    python benchmarks/bench_planners.py                      # all maps, N = 8..256, 10 s LaCAM*
    python benchmarks/bench_planners.py --time-limit 30 --ns 64 128 --maps warehouse-even-1
    python benchmarks/bench_planners.py --planners pibt pibt_swap pibt_net   # registry names
    python benchmarks/bench_planners.py --reference          # LaCAM* at 1/5/30 s vs lacam3
    python benchmarks/bench_planners.py --reference --checkpoints 1 5 --only random-1:128

Prints a Markdown table (one row per instance and planner). SoC is the standard sum of costs
(last arrival per agent), SoL LaCAM*'s objective (sum of loss); LB is the collision-free lower
bound of independent shortest paths; "first" columns are LaCAM*'s first solution, the others its
best plan at the time limit. ``pibt_net`` sees D-Net's SINR map of the map (wireless seed 0,
the evaluation's default). Each plan is re-checked by the independent checker. JIT compilation
happens before any clock starts. Run single-threaded (the machine is shared).

``--reference`` prints instead one row per instance of the reference set (:data:`REFERENCE`):
LaCAM*'s first-solution time and cost, then the sum of costs / makespan of its best plan at each
checkpoint of one run (1, 5 and 30 s by default, every plan re-checked), beside lacam3's
published numbers for the same instance (the authors' C++ LaCAM*, 10 s, default settings, which
runs PIBT and four refiners on parallel threads; here everything shares one thread).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

from panama.evaluation.links import sinr_map
from panama.mapf.checker import makespan, sum_of_costs, sum_of_loss, validate_solution
from panama.mapf.independent import plan_independent
from panama.mapf.lacam import plan_lacam
from panama.mapf.lacam import warmup as warm_lacam
from panama.mapf.pibt import plan_pibt
from panama.mapf.pibt import warmup as warm_pibt
from panama.maps import GridMap, load_map, load_scenario

MOVINGAI = Path(
    os.environ.get(
        "PANAMA_MOVINGAI_DIR", Path(__file__).resolve().parents[1].parent / "shared" / "movingai"
    )
)
SCENARIOS = {
    "random-1": "random-32-32-10-random-1.scen",
    "warehouse-even-1": "even/warehouse-10-20-10-2-1-even-1.scen",
    "warehouse-even-2": "even/warehouse-10-20-10-2-1-even-2.scen",
    "warehouse-even-3": "even/warehouse-10-20-10-2-1-even-3.scen",
}
HEADER = (
    "| scenario | N | planner | solved | makespan | SoC | SoL | LB makespan / SoC | first (s) "
    "| first makespan / SoC | total (s) |"
)
PLANNERS = ("pibt", "pibt_swap", "pibt_net", "lacam*")
# (scenario, N) -> lacam3's published sum of costs and makespan (10 s, default settings).
REFERENCE = {
    ("random-1", 128): (3036, 53),
    ("random-1", 256): (6433, 64),
    ("warehouse-even-1", 128): (12518, 200),
    ("warehouse-even-1", 256): (26242, 203),
    ("warehouse-even-2", 256): (24936, 206),
    ("warehouse-even-3", 256): (23864, 190),
}
ALIASES = {"pibt+swap": "pibt_swap"}  # the name in earlier tables


def run_instance(
    label: str, n: int, time_limit: float, pibt_steps: int, planners: list[str]
) -> list[str]:
    grid, starts, goals = load_instance(label, n)
    bound = plan_independent(grid, starts, goals).info
    lb = f"{bound['lower_bound_makespan']} / {bound['lower_bound_soc']}"
    sinr = sinr_map(grid, 0) if "pibt_net" in planners else None
    rows = []
    for name in planners:
        if name.startswith("pibt"):
            res = plan_pibt(
                grid,
                starts,
                goals,
                seed=0,
                max_steps=pibt_steps,
                swap=name == "pibt_swap",
                sinr=sinr,
                network_aware=name == "pibt_net",
            )
        else:
            res = plan_lacam(grid, starts, goals, seed=0, time_limit_s=time_limit)
        ok = res.solved and validate_solution(grid, starts, goals, res.paths).ok
        if res.solved and not ok:
            print(f"INVALID plan: {label} N={n} {name}", file=sys.stderr)
        if ok:
            ms, soc, sol = (
                makespan(res.paths, goals),
                sum_of_costs(res.paths, goals),
                sum_of_loss(res.paths, goals),
            )
            first = f"{res.info.get('first_makespan', ms)} / {res.info.get('first_soc', soc)}"
        else:
            ms = soc = sol = first = "-"
        t_first = "-" if res.first_solution_s is None else f"{res.first_solution_s:.3f}"
        rows.append(
            f"| {label} | {n} | {name} | {'yes' if ok else 'no'} | {ms} | {soc} | {sol} | {lb} "
            f"| {t_first} | {first} | {res.wall_s:.2f} |"
        )
    return rows


def load_instance(label: str, n: int) -> tuple[GridMap, np.ndarray, np.ndarray]:
    scen = load_scenario(MOVINGAI / "scen" / SCENARIOS[label]).first(n)
    return load_map(MOVINGAI / "maps" / scen.map_name), scen.starts, scen.goals


def reference_row(label: str, n: int, checkpoints: list[float], seed: int) -> str:
    """One LaCAM* run with checkpoints on a reference instance, as a Markdown row."""
    grid, starts, goals = load_instance(label, n)
    res = plan_lacam(
        grid, starts, goals, seed=seed, time_limit_s=max(checkpoints), checkpoints_s=checkpoints
    )
    cells, soc = [], None
    for record in res.info["checkpoints"]:
        configs = record["configs"]
        if configs is None:
            cells.append("-")
            continue
        paths = np.stack([configs // grid.shape[1], configs % grid.shape[1]], axis=-1)
        if not validate_solution(grid, starts, goals, paths).ok:
            print(f"INVALID plan: {label} N={n} at {record['t_s']:g} s", file=sys.stderr)
            cells.append("invalid")
            continue
        soc = sum_of_costs(paths, goals)
        cells.append(f"{soc} / {makespan(paths, goals)}")
    ref_soc, ref_ms = REFERENCE[(label, n)]
    ratio = "-" if cells[-1] in ("-", "invalid") else f"{soc / ref_soc:.3f}"
    first = f"{res.info['first_soc']} / {res.info['first_makespan']}"
    t_first = "-" if res.first_solution_s is None else f"{res.first_solution_s:.3f}"
    return (
        f"| {label} | {n} | {t_first} | {first} | {' | '.join(cells)} "
        f"| {ref_soc} / {ref_ms} | {ratio} |"
    )


def reference_table(checkpoints: list[float], only: list[str] | None, seed: int) -> None:
    heads = " | ".join(f"SoC / makespan at {c:g} s" for c in checkpoints)
    header = (
        f"| scenario | N | first (s) | first SoC / makespan | {heads} "
        f"| lacam3 10 s SoC / makespan | SoC at {checkpoints[-1]:g} s / lacam3 |"
    )
    print(f"LaCAM* (seed {seed}) against lacam3's published numbers\n")
    print(header)
    print("|" + "---|" * (header.count("|") - 1))
    for label, n in REFERENCE:
        if only is None or f"{label}:{n}" in only:
            print(reference_row(label, n, checkpoints, seed), flush=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--time-limit", type=float, default=10.0, help="LaCAM* budget (s)")
    parser.add_argument("--ns", type=int, nargs="+", default=[8, 16, 32, 64, 128, 256])
    parser.add_argument("--maps", nargs="+", default=list(SCENARIOS), choices=list(SCENARIOS))
    parser.add_argument("--pibt-steps", type=int, default=2000, help="PIBT max_steps")
    parser.add_argument(
        "--planners", nargs="+", default=["pibt", "lacam*"], choices=[*PLANNERS, *ALIASES]
    )
    parser.add_argument(
        "--reference", action="store_true", help="LaCAM* checkpoints vs lacam3 (REFERENCE)"
    )
    parser.add_argument("--checkpoints", type=float, nargs="+", default=[1.0, 5.0, 30.0])
    parser.add_argument("--only", nargs="+", help="reference instances as scenario:N")
    parser.add_argument("--seed", type=int, default=0, help="LaCAM* seed of --reference")
    args = parser.parse_args(argv)
    args.planners = [ALIASES.get(p, p) for p in args.planners]
    if not (MOVINGAI / "maps").is_dir():
        print(f"MovingAI files not found at {MOVINGAI}", file=sys.stderr)
        return 1
    warm_pibt()
    warm_lacam()
    if args.reference:
        reference_table(sorted(args.checkpoints), args.only, args.seed)
        return 0
    print(f"LaCAM* time limit {args.time_limit:g} s; PIBT max_steps {args.pibt_steps}\n")
    print(HEADER)
    print("|" + "---|" * (HEADER.count("|") - 1))
    for label in args.maps:
        for n in args.ns:
            for row in run_instance(label, n, args.time_limit, args.pibt_steps, args.planners):
                print(row, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
