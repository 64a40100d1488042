"""The scale stages' map families: city street grids, braided mazes, small warehouses."""

from __future__ import annotations

import numpy as np
import pytest

from panama.maps import component_labels, make_map
from panama.maps.generators import maze_map
from panama.maps.layouts import braided_maze_map, city_map, small_warehouse_map


def _one_component(blocked: np.ndarray) -> bool:
    return int(component_labels(blocked).max()) == 0


def _dead_ends(blocked: np.ndarray) -> int:
    free = np.pad(~blocked, 1)
    nbrs = free[:-2, 1:-1].astype(int) + free[2:, 1:-1] + free[1:-1, :-2] + free[1:-1, 2:]
    return int(((nbrs == 1) & ~blocked).sum())


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_city_maps_are_connected_street_grids(seed: int) -> None:
    grid = city_map(64, 64, seed)
    assert grid.shape == (64, 64) and _one_component(grid.blocked)
    assert 0.2 < grid.blocked.mean() < 0.6  # buildings, streets and squares, not a wall
    assert make_map("city-64-64", seed) == grid
    assert make_map("city-64-64", seed + 1) != grid
    # streets: at least one long run of free cells along a row and along a column
    free = ~grid.blocked
    assert free.all(axis=1).any() or free.sum(axis=1).max() >= 48
    assert free.all(axis=0).any() or free.sum(axis=0).max() >= 48


def test_city_map_refuses_tiny_sizes() -> None:
    with pytest.raises(ValueError, match="at least 5x5, got 4x64"):
        city_map(4, 64)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_braiding_opens_dead_ends_into_loops(seed: int) -> None:
    perfect = maze_map(21, 21, 1, seed)
    braided = braided_maze_map(21, 21, 1, 100.0, seed)
    none = braided_maze_map(21, 21, 1, 0.0, seed)
    np.testing.assert_array_equal(none.blocked, perfect.blocked)  # 0 % = the perfect maze
    assert _one_component(braided.blocked)
    assert (braided.blocked <= perfect.blocked).all()  # only walls removed
    assert _dead_ends(braided.blocked) < _dead_ends(perfect.blocked) / 2
    # a perfect maze is a tree: free cells - 1 edges; each opened wall adds a loop
    assert braided.blocked.sum() < perfect.blocked.sum()
    assert make_map("maze-21-21-1-100", seed) == braided
    with pytest.raises(ValueError, match=r"loops_pct must be in \[0, 100\]"):
        braided_maze_map(21, 21, 1, 120.0)


def test_small_warehouse_layout() -> None:
    grid = small_warehouse_map(5, 8, 4, 6, 2)
    # 4 shelves of 5 with 1-cell aisles + 6-cell margins + border; 8 rows of 2 + aisles
    assert grid.shape == (2 * 2 + 8 * 2 + 7 + 2, 2 * 6 + 4 * 5 + 3 + 2)
    assert grid.blocked.sum() == 2 * 29 + 2 * 35 + 8 * 4 * 10  # border + shelves
    assert _one_component(grid.blocked)
    assert make_map("warehouse-5-8-4-6-2-m") == grid
