"""A small name -> planner registry.

Every planner (PIBT, LaCAM*, independent shortest paths) is a function with the
:class:`~panama.mapf.types.Planner` signature returning a :class:`~panama.mapf.types.PlanResult`,
so the evaluation and the demonstrations can loop over names without knowing which algorithm
they run. Built-in planners are imported on first use: importing this module does not compile
any numba kernel.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from panama.mapf.types import Planner, PlanResult
from panama.maps.grid import GridMap
from panama.utils.lazy import load

# name -> "module:attribute", resolved on first use so numba compiles only what is used.
_BUILTIN: dict[str, str] = {
    "pibt": "panama.mapf.pibt:plan_pibt",
    "pibt_net": "panama.mapf.pibt:plan_pibt_net",
    "pibt_swap": "panama.mapf.pibt:plan_pibt_swap",
    "pibt_swap_net": "panama.mapf.pibt:plan_pibt_swap_net",
    "pibt_swap_env": "panama.mapf.pibt:plan_pibt_swap_env",
    "lacam": "panama.mapf.lacam:plan_lacam",
    "lacam_net": "panama.mapf.lacam:plan_lacam_net",
    "independent": "panama.mapf.independent:plan_independent",
}
_REGISTRY: dict[str, Planner | str] = dict(_BUILTIN)


def register_planner(name: str, planner: Planner | str, *, overwrite: bool = False) -> None:
    """Add a planner under ``name`` (a callable, or a lazy ``"module:attribute"`` string)."""
    if name in _REGISTRY and not overwrite:
        raise KeyError(f"planner {name!r} is already registered")
    _REGISTRY[name] = planner


def get_planner(name: str) -> Planner:
    """The planner registered as ``name``; raises KeyError listing the known names."""
    try:
        entry = _REGISTRY[name]
    except KeyError:
        raise KeyError(f"unknown planner {name!r}; known: {available_planners()}") from None
    if isinstance(entry, str):
        entry = _REGISTRY[name] = load(entry)
    return entry


def available_planners() -> list[str]:
    """Every registered name, sorted."""
    return sorted(_REGISTRY)


def plan(
    name: str, grid: GridMap | np.ndarray, starts: np.ndarray, goals: np.ndarray, **kwargs: Any
) -> PlanResult:
    """Shortcut: ``get_planner(name)(grid, starts, goals, **kwargs)``."""
    return get_planner(name)(grid, starts, goals, **kwargs)


__all__ = ["available_planners", "get_planner", "plan", "register_planner"]
