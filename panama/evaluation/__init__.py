"""Evaluation: classical MAPF baselines (PIBT, LaCAM*, independent paths), checker, metrics.

Importing this package is cheap: the numba-backed planners load on first use, either through
the registry (``get_planner("lacam")``) or as attributes (``panama.evaluation.plan_lacam``).
"""

from __future__ import annotations

import importlib
from typing import Any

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

_LAZY = {
    "plan_pibt": "panama.evaluation.pibt",
    "plan_pibt_net": "panama.evaluation.pibt",
    "plan_lacam": "panama.evaluation.lacam",
    "plan_lacam_net": "panama.evaluation.lacam",
    "plan_independent": "panama.evaluation.independent",
    "count_conflicts": "panama.evaluation.independent",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'panama.evaluation' has no attribute {name!r}")


__all__ = [
    "PlanResult",
    "Planner",
    "ValidationReport",
    "Violation",
    "agent_costs",
    "available_planners",
    "count_conflicts",
    "get_planner",
    "isr",
    "makespan",
    "plan",
    "plan_independent",
    "plan_lacam",
    "plan_lacam_net",
    "plan_pibt",
    "plan_pibt_net",
    "register_planner",
    "success",
    "sum_of_costs",
    "sum_of_loss",
    "validate_solution",
]
