"""Per-instance result rows (:class:`~panama.evaluation.types.ResultRow`): every solution is
re-checked by the independent checker.

A row's ``solved`` is strict: the paths end with every agent on its goal, obey every MAPF rule
(``validate_solution``) and fit in ``max_steps``. ``reached`` only says the paths end on the goals,
so a collision-ignoring lower bound (``independent``) has ``reached`` without ``solved``.
``makespan``/``sum_of_costs`` are filled when ``reached`` (NaN otherwise): for solved rows they
are the real costs, for the lower bound they are its bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from panama.evaluation.types import LinkStats, ResultRow
from panama.mapf.checker import agent_costs, isr, validate_solution
from panama.maps import GridMap

# Planners whose solutions are allowed to conflict (a bound, not a solver): their invalid
# solutions are expected, so they are counted but not warned about one by one.
LOWER_BOUND_POLICIES = frozenset({"independent"})


@dataclass(frozen=True)
class Verdict:
    """The checker's opinion of one solution."""

    valid: bool  # no rule broken (not reaching the goals is a failure, not a rule break)
    reached: bool
    violations: int
    first_error: str


def check(grid: GridMap, starts: np.ndarray, goals: np.ndarray, paths: np.ndarray) -> Verdict:
    """Run ``validate_solution`` and split "broke a rule" from "did not reach the goals"."""
    report = validate_solution(grid, starts, goals, paths)
    rule_breaks = [v for v in report.violations if v.kind != "goal"]
    reached = not report.of_kind("goal") and not report.of_kind("shape")
    first = rule_breaks[0].message if rule_breaks else ""
    if report.truncated and rule_breaks:
        first += " (and more)"
    return Verdict(not rule_breaks, reached, len(rule_breaks), first)


def make_row(
    *,
    grid: GridMap,
    starts: np.ndarray,
    goals: np.ndarray,
    paths: np.ndarray,
    identity: dict[str, object],
    wall_s: float,
    first_solution_s: float | None,
    max_steps: int,
    soc_lower_bound: int,
    links: LinkStats,
    error: str = "",
) -> ResultRow:
    """Check ``paths`` (T+1, N, 2) and turn it into a row; ``identity`` has the naming columns
    (map, scenario, agents, policy, network, seed, instance)."""
    verdict = check(grid, starts, goals, paths)
    # a policy that crashed or refused produced no solution to call valid (its paths are the
    # starts, which break no rule): docs/evaluation.md promises valid=False for such rows
    ran = not error
    steps = int(paths.shape[0]) - 1 if paths.ndim == 3 else 0
    fits = steps <= max_steps
    solved = verdict.valid and verdict.reached and fits and not error
    if verdict.reached and paths.ndim == 3:
        costs = agent_costs(paths, goals)
        makespan, soc = float(costs.max(initial=0)), float(costs.sum())
    else:
        makespan = soc = math.nan
    if not error and verdict.reached and not fits:
        error = f"plan of {steps} steps exceeds max_steps={max_steps}"
    if not error and verdict.first_error:
        error = f"invalid: {verdict.first_error}"
    return ResultRow(
        solved=solved,
        valid=verdict.valid and ran,
        reached=verdict.reached,
        makespan=makespan,
        sum_of_costs=soc,
        isr=isr(paths, goals) if paths.ndim == 3 else 0.0,
        steps=steps,
        soc_lower_bound=int(soc_lower_bound),
        wall_s=float(wall_s),
        step_wall_s=float(wall_s) / max(steps, 1),
        first_solution_s=math.nan if first_solution_s is None else float(first_solution_s),
        mean_sinr_db=links.mean_sinr_db,
        min_sinr_db=links.min_sinr_db,
        blackout_steps=links.blackout_steps,
        violations=verdict.violations,
        error=error,
        **identity,  # type: ignore[arg-type]
    )


def errored(row: ResultRow) -> bool:
    """Whether ``row`` records a run that ended with an error (no solution, nothing broken)
    rather than a solution that broke a rule (``violations`` > 0) or a too long plan."""
    return not row.valid and row.violations == 0


__all__ = ["LOWER_BOUND_POLICIES", "Verdict", "check", "errored", "make_row"]
