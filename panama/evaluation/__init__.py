"""Evaluation: classical MAPF baselines (PIBT, LaCAM*, independent paths), checker, metrics,
and the evaluation runner.

Importing this package is cheap: the numba-backed planners load on first use, either through
the registry (``get_planner("lacam")``) or as attributes (``panama.evaluation.plan_lacam``), and
so do the runner's entry points (``run_evaluation``, ``EvalConfig``, ``load_paths``, ...).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from panama.evaluation.baselines import (
    Planner,
    PlanResult,
    available_planners,
    get_planner,
    plan,
    register_planner,
)
from panama.evaluation.checker import (
    ValidationReport,
    Violation,
    agent_costs,
    isr,
    makespan,
    success,
    sum_of_costs,
    sum_of_loss,
    validate_solution,
)

if TYPE_CHECKING:  # what __getattr__ loads on first use, for type checkers and IDEs
    from panama.evaluation.config import EvalConfig
    from panama.evaluation.independent import count_conflicts, plan_independent
    from panama.evaluation.lacam import plan_lacam, plan_lacam_net
    from panama.evaluation.pibt import plan_pibt, plan_pibt_net, plan_pibt_swap
    from panama.evaluation.reports import read_csv, summarize
    from panama.evaluation.runner import EvalRun, run_evaluation
    from panama.evaluation.solutions import SavedSolution, load_paths, recheck, save_paths

_LAZY = {
    "plan_pibt": "panama.evaluation.pibt",
    "plan_pibt_net": "panama.evaluation.pibt",
    "plan_pibt_swap": "panama.evaluation.pibt",
    "plan_lacam": "panama.evaluation.lacam",
    "plan_lacam_net": "panama.evaluation.lacam",
    "plan_independent": "panama.evaluation.independent",
    "count_conflicts": "panama.evaluation.independent",
    "EvalConfig": "panama.evaluation.config",
    "EvalRun": "panama.evaluation.runner",
    "run_evaluation": "panama.evaluation.runner",
    "SavedSolution": "panama.evaluation.solutions",
    "load_paths": "panama.evaluation.solutions",
    "save_paths": "panama.evaluation.solutions",
    "recheck": "panama.evaluation.solutions",
    "read_csv": "panama.evaluation.reports",
    "summarize": "panama.evaluation.reports",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'panama.evaluation' has no attribute {name!r}")


__all__ = [
    "EvalConfig",
    "EvalRun",
    "PlanResult",
    "Planner",
    "SavedSolution",
    "ValidationReport",
    "Violation",
    "agent_costs",
    "available_planners",
    "count_conflicts",
    "get_planner",
    "isr",
    "load_paths",
    "makespan",
    "plan",
    "plan_independent",
    "plan_lacam",
    "plan_lacam_net",
    "plan_pibt",
    "plan_pibt_net",
    "plan_pibt_swap",
    "read_csv",
    "recheck",
    "register_planner",
    "run_evaluation",
    "save_paths",
    "success",
    "sum_of_costs",
    "sum_of_loss",
    "summarize",
    "validate_solution",
]
