"""The common planner interface and a small name -> planner registry.

Every baseline (PIBT, LaCAM*, independent shortest paths, later the random and learned policies)
is a function with the :class:`Planner` signature returning a :class:`PlanResult`, so the
evaluation code can loop over names without knowing which algorithm it runs. Built-in planners
are imported lazily: importing this module does not compile any numba kernel.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from panama.maps.grid import GridMap


@dataclass
class PlanResult:
    """What a planner returns.

    Attributes:
        paths: (T+1, N, 2) int64 (row, col); t=0 is the start configuration, agents that have
            finished are padded by staying. T is the makespan of the returned plan.
        solved: every agent on its goal at the last step (and, for collision-aware planners,
            the plan is conflict-free).
        wall_s: wall-clock seconds spent inside the planner (distance fields included).
        first_solution_s: seconds until the first solution (LaCAM*'s anytime phase starts
            there); equals ``wall_s`` for one-shot planners, None when nothing was found.
        expanded: search effort (high-level nodes for LaCAM*, PIBT steps for PIBT).
        info: planner-specific extras (costs, iteration counts, conflict counts, ...).
    """

    paths: np.ndarray  # (T+1, N, 2) int64
    solved: bool
    wall_s: float
    first_solution_s: float | None = None
    expanded: int = 0
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def makespan(self) -> int:
        """Number of timesteps of the returned plan (T)."""
        return int(self.paths.shape[0]) - 1


class Planner(Protocol):
    """``plan(grid, starts, goals, *, time_limit_s, seed, max_steps, sinr) -> PlanResult``.

    ``starts``/``goals`` are (N, 2) int (row, col); ``sinr`` is an optional (H, W) normalized
    SINR map in [0, 1] that network-aware variants use as a tie-break.
    """

    def __call__(
        self,
        grid: GridMap | np.ndarray,
        starts: np.ndarray,
        goals: np.ndarray,
        *,
        time_limit_s: float = ...,
        seed: int = ...,
        max_steps: int | None = ...,
        sinr: np.ndarray | None = ...,
    ) -> PlanResult: ...


# name -> "module:attribute", resolved on first use so numba compiles only what is used.
_BUILTIN: dict[str, str] = {
    "pibt": "panama.evaluation.pibt:plan_pibt",
    "pibt_net": "panama.evaluation.pibt:plan_pibt_net",
    "pibt_swap": "panama.evaluation.pibt:plan_pibt_swap",
    "pibt_swap_env": "panama.evaluation.pibt:plan_pibt_swap_env",
    "lacam": "panama.evaluation.lacam:plan_lacam",
    "lacam_net": "panama.evaluation.lacam:plan_lacam_net",
    "independent": "panama.evaluation.independent:plan_independent",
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
        module, attr = entry.split(":")
        entry = getattr(importlib.import_module(module), attr)
        _REGISTRY[name] = entry
    return entry


def available_planners() -> list[str]:
    return sorted(_REGISTRY)


def plan(
    name: str, grid: GridMap | np.ndarray, starts: np.ndarray, goals: np.ndarray, **kwargs: Any
) -> PlanResult:
    """Shortcut: ``get_planner(name)(grid, starts, goals, **kwargs)``."""
    return get_planner(name)(grid, starts, goals, **kwargs)


__all__ = ["PlanResult", "Planner", "available_planners", "get_planner", "plan", "register_planner"]
