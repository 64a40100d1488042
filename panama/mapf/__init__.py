"""Classical multi-agent path finding: PIBT, PIBT+swap, LaCAM* (with its LNS refiner), independent
shortest paths, the planner registry, the independent solution checker and the paths file.

Depends only on ``maps`` and ``planning`` (never on ``env``, ``training`` or ``evaluation``):
the training's demonstrations replay these planners' plans, and the evaluation compares the
learned policy against them.

Planners are found by name through the registry, the one list of them (``get_planner("lacam")``,
``available_planners()``); a planner's own options live beside it (``panama.mapf.lacam``,
``panama.mapf.refine.RefineConfig``). Importing this package is cheap: the registry imports a
numba-backed planner only when it is first asked for.
"""

from __future__ import annotations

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

__all__ = [
    "VIOLATION_KINDS",
    "PlanResult",
    "Planner",
    "SavedSolution",
    "ValidationReport",
    "Violation",
    "agent_costs",
    "available_planners",
    "get_planner",
    "isr",
    "load_paths",
    "makespan",
    "plan",
    "recheck",
    "register_planner",
    "save_paths",
    "success",
    "sum_of_costs",
    "sum_of_loss",
    "validate_solution",
]
