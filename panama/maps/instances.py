"""Sampling MAPF instances (starts and goals) on a map, with planted head-on deadlocks."""

from __future__ import annotations

from functools import partial

import numpy as np

from panama.maps.components import largest_component
from panama.maps.grid import GridMap
from panama.utils.cache import LRUCache, one_entry

# map hash -> (F, 2) int64 read-only cells of its largest component, the 64 most recent maps
_CELLS: LRUCache[str, np.ndarray] = LRUCache(64, sizeof=one_entry)


def component_cells(grid: GridMap) -> np.ndarray:
    """(F, 2) int64 cells of the largest free component, cached per map content (a reset
    samples every episode on one of a few maps; labelling costs ~0.2 ms per call)."""
    return _CELLS.get_or_create(grid.content_hash, partial(_component_cells, grid))


def _component_cells(grid: GridMap) -> np.ndarray:
    cells = np.argwhere(largest_component(grid))
    cells.setflags(write=False)
    return cells


def first_duplicate(cells: np.ndarray) -> tuple[int, int] | None:
    """``(i, j)``, i < j, for the first agent j whose cell repeats agent i's, else None.

    Args:
        cells: (N, 2) int (row, col), one cell per agent.
    """
    seen: dict[tuple[int, int], int] = {}
    for j, (r, c) in enumerate(np.asarray(cells).reshape(-1, 2).tolist()):
        i = seen.setdefault((r, c), j)
        if i != j:
            return i, j
    return None


def sample_instance(
    grid: GridMap,
    num_agents: int,
    rng: np.random.Generator,
    swap_fraction: float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Draw ``num_agents`` distinct starts and distinct goals in the largest free component.

    Swapped pairs (see docs/env.md): for the first ``round(swap_fraction * N // 2)`` pairs (2k, 2k+1),
    agent 2k starts on agent 2k+1's goal and vice versa, planting head-on deadlocks that a
    policy must learn to break. The other agents get independent random starts and goals.

    Returns:
        starts: (N, 2) int64 (row, col); goals: (N, 2) int64 (row, col).
    """
    if num_agents < 1:
        raise ValueError(f"num_agents must be >= 1, got {num_agents}")
    if not 0.0 <= swap_fraction <= 1.0:
        raise ValueError(f"swap_fraction must be in [0, 1], got {swap_fraction}")
    cells = component_cells(grid)  # (F, 2) int64
    if num_agents > len(cells):
        raise ValueError(
            f"{grid.name}: {num_agents} agents need {num_agents} distinct free cells in one "
            f"connected component, but the largest component has only {len(cells)}"
        )
    n_swap = round(swap_fraction * (num_agents // 2))
    # Swapped pairs use 2 cells each (start of one = goal of the other); the rest need distinct
    # starts and distinct goals drawn independently.
    goal_idx = rng.choice(len(cells), size=num_agents, replace=False)
    goals = cells[goal_idx]
    starts = np.empty_like(goals)
    pair = np.arange(2 * n_swap)
    starts[pair] = goals[pair ^ 1]
    rest = num_agents - 2 * n_swap
    if rest:
        # Starts of the other agents must avoid the swapped agents' starts (= their goals).
        taken = np.zeros(len(cells), dtype=bool)
        taken[goal_idx[: 2 * n_swap]] = True
        pool = np.flatnonzero(~taken)
        starts[2 * n_swap :] = cells[rng.choice(pool, size=rest, replace=False)]
    return starts.astype(np.int64), goals.astype(np.int64)
