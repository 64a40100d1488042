"""PIBT and LaCAM* on the shared MovingAI scenarios: success, makespan, SoC and time vs N.

Usage:
    python benchmarks/bench_planners.py                      # all maps, N = 8..256, 10 s LaCAM*
    python benchmarks/bench_planners.py --time-limit 30 --ns 64 128 --maps warehouse-even-1
    python benchmarks/bench_planners.py --planners pibt pibt_swap pibt_net   # registry names

Prints a Markdown table (one row per instance and planner). SoC is the standard sum of costs
(last arrival per agent), SoL LaCAM*'s objective (sum of loss); LB is the collision-free lower
bound of independent shortest paths; "first" columns are LaCAM*'s first solution, the others its
best plan at the time limit. ``pibt_net`` sees D-Net's SINR map of the map (wireless seed 0,
the evaluation's default). Each plan is re-checked by the independent checker. JIT compilation
happens before any clock starts. Run single-threaded (the machine is shared).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from panama.evaluation.links import sinr_map
from panama.mapf.checker import makespan, sum_of_costs, sum_of_loss, validate_solution
from panama.mapf.independent import plan_independent
from panama.mapf.lacam import plan_lacam
from panama.mapf.lacam import warmup as warm_lacam
from panama.mapf.pibt import plan_pibt
from panama.mapf.pibt import warmup as warm_pibt
from panama.maps import load_map, load_scenario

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
ALIASES = {"pibt+swap": "pibt_swap"}  # the name in earlier tables


def run_instance(
    label: str, n: int, time_limit: float, pibt_steps: int, planners: list[str]
) -> list[str]:
    scen = load_scenario(MOVINGAI / "scen" / SCENARIOS[label]).first(n)
    grid = load_map(MOVINGAI / "maps" / scen.map_name)
    starts, goals = scen.starts, scen.goals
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--time-limit", type=float, default=10.0, help="LaCAM* budget (s)")
    parser.add_argument("--ns", type=int, nargs="+", default=[8, 16, 32, 64, 128, 256])
    parser.add_argument("--maps", nargs="+", default=list(SCENARIOS), choices=list(SCENARIOS))
    parser.add_argument("--pibt-steps", type=int, default=2000, help="PIBT max_steps")
    parser.add_argument(
        "--planners", nargs="+", default=["pibt", "lacam*"], choices=[*PLANNERS, *ALIASES]
    )
    args = parser.parse_args(argv)
    args.planners = [ALIASES.get(p, p) for p in args.planners]
    if not (MOVINGAI / "maps").is_dir():
        print(f"MovingAI files not found at {MOVINGAI}", file=sys.stderr)
        return 1
    warm_pibt()
    warm_lacam()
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
