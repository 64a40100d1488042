"""Seeded generators for the scale stages' families, beside the paper's (``generators``).

- ``city_map``: street grids of irregular blocks, the look of MovingAI's city maps (Berlin,
  Paris, ...) at crop size: long streets of 1-3 cells, buildings that fill most blocks, a few
  open squares and courtyards.
- ``braided_maze_map``: a perfect maze with a share of its dead-end walls knocked out, so
  corridors have loops (a perfect maze is a tree, in which two agents meeting in a dead-end
  branch cannot pass each other).
- ``small_warehouse_map``: the parametric warehouse with its margins as parameters, for
  warehouses of tens of cells a side instead of the 161x63 MovingAI one.

Like ``generators``, each is a pure function of its parameters and the seed.
"""

from __future__ import annotations

import numpy as np

from panama.maps.components import largest_component
from panama.maps.generators import maze_map, warehouse_map
from panama.maps.grid import GridMap, check_cells


def _split(rect: tuple[int, int, int, int], rng: np.random.Generator, max_block: int,
           out: list[tuple[int, int, int, int]]) -> None:
    """Binary space partition of ``rect`` (r0, c0, r1, c1; exclusive ends) into blocks no larger
    than ``max_block`` a side, with a street of 1-3 cells between the two halves of each cut."""
    stack = [rect]
    while stack:
        r0, c0, r1, c1 = stack.pop()
        h, w = r1 - r0, c1 - c0
        if max(h, w) <= max_block or min(h, w) < 5:
            out.append((r0, c0, r1, c1))
            continue
        street = int(rng.choice([1, 1, 2, 3]))
        along_rows = h >= w
        size = h if along_rows else w
        cut = int(rng.integers(2, size - 2 - street + 1))
        if along_rows:
            stack += [(r0, c0, r0 + cut, c1), (r0 + cut + street, c0, r1, c1)]
        else:
            stack += [(r0, c0, r1, c0 + cut), (r0, c0 + cut + street, r1, c1)]


def city_map(height: int, width: int, seed: int = 0, max_block: int = 12) -> GridMap:
    """Blocks from a random partition of the map, separated by streets of 1-3 cells; about
    three in four blocks are buildings (a courtyard in the larger ones), the rest open squares
    with a few scattered obstacles. One connected free component (the rest is blocked)."""
    if height < 5 or width < 5:
        raise ValueError(f"city map must be at least 5x5, got {height}x{width}")
    check_cells(height, width)
    if max_block < 3:
        raise ValueError(f"max_block must be >= 3, got {max_block}")
    rng = np.random.default_rng(seed)
    blocked = np.zeros((height, width), dtype=bool)
    blocks: list[tuple[int, int, int, int]] = []
    _split((0, 0, height, width), rng, max_block, blocks)
    for r0, c0, r1, c1 in blocks:
        if rng.random() < 0.75:  # a building, with its footprint jittered by a cell
            rr0, cc0 = r0 + int(rng.integers(0, 2)), c0 + int(rng.integers(0, 2))
            rr1, cc1 = r1 - int(rng.integers(0, 2)), c1 - int(rng.integers(0, 2))
            blocked[rr0:rr1, cc0:cc1] = True
            if rr1 - rr0 >= 7 and cc1 - cc0 >= 7 and rng.random() < 0.5:  # a courtyard
                blocked[rr0 + 2 : rr1 - 2, cc0 + 2 : cc1 - 2] = False
        else:  # an open square with scattered obstacles (kiosks, trees)
            patch = rng.random((r1 - r0, c1 - c0)) < 0.08
            blocked[r0:r1, c0:c1] |= patch
    keep = largest_component(blocked)
    return GridMap(~keep, name=f"city-{height}-{width}-s{seed}")


def braided_maze_map(
    height: int, width: int, corridor: int, loops_pct: float, seed: int = 0
) -> GridMap:
    """``maze_map`` with ``loops_pct`` percent of its dead ends opened into a neighbour corridor
    (the wall cell between them removed), so most corridors become part of a loop."""
    if not 0.0 <= loops_pct <= 100.0:
        raise ValueError(f"loops_pct must be in [0, 100], got {loops_pct}")
    base = maze_map(height, width, corridor, seed=seed)
    blocked = base.blocked.copy()
    rng = np.random.default_rng([seed, 1])
    h, w = blocked.shape
    free = ~blocked
    steps = ((-1, 0), (1, 0), (0, -1), (0, 1))
    ends = [
        (r, c)
        for r in range(h)
        for c in range(w)
        if free[r, c]
        and sum(0 <= r + dr < h and 0 <= c + dc < w and free[r + dr, c + dc] for dr, dc in steps)
        == 1
    ]
    for k in rng.permutation(len(ends)):
        if rng.random() * 100.0 >= loops_pct:
            continue
        r, c = ends[k]
        for dr, dc in rng.permutation(steps):
            wr, wc, fr, fc = r + dr, c + dc, r + 2 * dr, c + 2 * dc
            if 0 <= fr < h and 0 <= fc < w and blocked[wr, wc] and not blocked[fr, fc]:
                blocked[wr, wc] = False
                break
    keep = largest_component(blocked)
    return GridMap(~keep, name=f"maze-{height}-{width}-{corridor}-{loops_pct:g}-s{seed}")


def small_warehouse_map(
    shelf_length: int, shelf_rows: int, shelves_per_row: int, side_margin: int, end_margin: int
) -> GridMap:
    """A warehouse of 2-deep shelves with 1-wide aisles and the given margins (the free side
    columns are the workstation areas); deterministic, like the MovingAI one."""
    grid = warehouse_map(shelf_length, shelf_rows, shelves_per_row, 2, 1, side_margin, end_margin)
    name = f"warehouse-{shelf_length}-{shelf_rows}-{shelves_per_row}-{side_margin}-{end_margin}-m"
    return GridMap(grid.blocked, name=name)


__all__ = ["braided_maze_map", "city_map", "small_warehouse_map"]
