"""The data types of the MAPF layer: what a planner returns, what the checker reports, and a
stored solution.

Only records live here (no algorithm), so the planners, the checker and the paths file can all
depend on this module while the checker still shares no code with the planners.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from panama.maps import GridMap, cached_map

# The rules the checker knows, in the order it reports them (a Violation's ``kind``).
VIOLATION_KINDS = ("shape", "start", "goal", "bounds", "obstacle", "move", "vertex", "swap")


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


@dataclass(frozen=True)
class Violation:
    """One broken rule. ``t`` is the timestep (for moves and swaps: the step t -> t+1).

    ``kind`` is one of :data:`VIOLATION_KINDS`.
    """

    kind: str
    agent: int
    t: int
    message: str
    other: int | None = None  # the second agent of a vertex or swap conflict


@dataclass(frozen=True)
class ValidationReport:
    """Every violation the checker found (``ok`` when there is none)."""

    violations: tuple[Violation, ...] = field(default_factory=tuple)
    truncated: bool = False  # more violations existed than max_errors

    @property
    def ok(self) -> bool:
        return not self.violations

    @property
    def errors(self) -> list[str]:
        """Human-readable messages, e.g. 'agent 2, t=3: vertex conflict with agent 5 at (1, 4)'."""
        return [v.message for v in self.violations]

    def of_kind(self, kind: str) -> list[Violation]:
        return [v for v in self.violations if v.kind == kind]

    def __bool__(self) -> bool:
        return self.ok


@dataclass(frozen=True)
class SavedSolution:
    """One stored solution: its index entry (``meta``, see :mod:`panama.mapf.solutions`) and
    arrays."""

    meta: dict[str, Any]
    paths: np.ndarray  # (T+1, N, 2) int64
    starts: np.ndarray  # (N, 2) int64
    goals: np.ndarray  # (N, 2) int64

    def grid(self) -> GridMap:
        """The solution's map, rebuilt from its source (raises if it changed since the run)."""
        grid = cached_map(self.meta["map_source"], int(self.meta["map_seed"]))
        expected = self.meta.get("map_hash")
        if expected and grid.content_hash != expected:
            raise ValueError(
                f"map {self.meta['map_source']} changed since the run "
                f"(hash {grid.content_hash} != {expected})"
            )
        return grid


__all__ = [
    "VIOLATION_KINDS",
    "PlanResult",
    "Planner",
    "SavedSolution",
    "ValidationReport",
    "Violation",
]
