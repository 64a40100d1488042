"""Evaluation: run policies (planners, random, checkpoints) on instances, check every solution,
and write results, summaries, plots and animations.

The planners, the checker and the paths file live in :mod:`panama.mapf`; their names are
re-exported here for compatibility. Importing this package is cheap: the numba-backed planners
and the runner's entry points (``run_evaluation``, ``EvalConfig``, ``summarize``, ...) load on
first use.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from panama import mapf
from panama.mapf import (
    Planner,
    PlanResult,
    SavedSolution,
    ValidationReport,
    Violation,
    agent_costs,
    available_planners,
    get_planner,
    isr,
    load_paths,
    makespan,
    plan,
    recheck,
    register_planner,
    save_paths,
    success,
    sum_of_costs,
    sum_of_loss,
    validate_solution,
)

if TYPE_CHECKING:  # what __getattr__ loads on first use, for type checkers and IDEs
    from panama.evaluation.config import EvalConfig
    from panama.evaluation.reports import read_csv, summarize
    from panama.evaluation.runner import run_evaluation
    from panama.evaluation.types import EvalRun

# name -> module, imported on first access (the runner's dependencies); the planners' names
# are panama.mapf's, which loads each on first use itself.
_PLANNERS = ("count_conflicts", "plan_independent", "plan_lacam", "plan_lacam_net", "plan_pibt",
             "plan_pibt_net", "plan_pibt_swap")
_ON_FIRST_USE = {
    "EvalConfig": "panama.evaluation.config",
    "EvalRun": "panama.evaluation.types",
    "run_evaluation": "panama.evaluation.runner",
    "read_csv": "panama.evaluation.reports",
    "summarize": "panama.evaluation.reports",
}


def __getattr__(name: str) -> Any:
    if name in _ON_FIRST_USE:
        return getattr(importlib.import_module(_ON_FIRST_USE[name]), name)
    if name in _PLANNERS:
        return getattr(mapf, name)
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
