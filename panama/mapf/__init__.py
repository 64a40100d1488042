"""Classical multi-agent path finding: PIBT, PIBT+swap, LaCAM* (with its LNS refiner), independent
shortest paths, the planner registry, the independent solution checker and the paths file.

Depends only on ``maps`` and ``planning`` (never on ``env``, ``training`` or ``evaluation``):
the training's demonstrations replay these planners' plans, and the evaluation compares the
learned policy against them.

Importing this package is cheap: the numba-backed planners load on first use, either through
the registry (``get_planner("lacam")``) or as attributes (``panama.mapf.plan_lacam``).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from panama.mapf.checker import (
    agent_costs,
    isr,
    makespan,
    success,
    sum_of_costs,
    sum_of_loss,
    validate_solution,
)
from panama.mapf.registry import available_planners, get_planner, plan, register_planner
from panama.mapf.solutions import load_paths, recheck, save_paths
from panama.mapf.types import (
    VIOLATION_KINDS,
    Planner,
    PlanResult,
    SavedSolution,
    ValidationReport,
    Violation,
)

if TYPE_CHECKING:  # what __getattr__ loads on first use, for type checkers and IDEs
    from panama.mapf.independent import count_conflicts, plan_independent
    from panama.mapf.lacam import plan_lacam, plan_lacam_net
    from panama.mapf.pibt import plan_pibt, plan_pibt_net, plan_pibt_swap, plan_pibt_swap_env
    from panama.mapf.refine import RefineConfig

# name -> module, imported on first access so numba compiles only what is used.
_ON_FIRST_USE = {
    "plan_pibt": "panama.mapf.pibt",
    "plan_pibt_net": "panama.mapf.pibt",
    "plan_pibt_swap": "panama.mapf.pibt",
    "plan_pibt_swap_env": "panama.mapf.pibt",
    "plan_lacam": "panama.mapf.lacam",
    "plan_lacam_net": "panama.mapf.lacam",
    "plan_independent": "panama.mapf.independent",
    "count_conflicts": "panama.mapf.independent",
    "RefineConfig": "panama.mapf.refine",
}


def __getattr__(name: str) -> Any:
    if name in _ON_FIRST_USE:
        return getattr(importlib.import_module(_ON_FIRST_USE[name]), name)
    raise AttributeError(f"module 'panama.mapf' has no attribute {name!r}")


__all__ = [
    "VIOLATION_KINDS",
    "PlanResult",
    "Planner",
    "RefineConfig",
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
    "plan_pibt_swap_env",
    "recheck",
    "register_planner",
    "save_paths",
    "success",
    "sum_of_costs",
    "sum_of_loss",
    "validate_solution",
]
