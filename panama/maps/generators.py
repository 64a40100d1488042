"""Seeded generators for the curriculum's map families (MovingAI look-alikes).

Each generator is a pure function of its parameters and a seed, so a run is reproducible and
workers can rebuild the same maps from ``(name, seed)`` alone.
"""

from __future__ import annotations

import numpy as np

from panama.maps.components import largest_component
from panama.maps.grid import GridMap, check_cells


def empty_map(height: int, width: int) -> GridMap:
    """An obstacle-free ``height`` x ``width`` grid."""
    _check_size(height, width)
    return GridMap(np.zeros((height, width), dtype=bool), name=f"empty-{height}-{width}")


def random_map(height: int, width: int, density_pct: float, seed: int = 0) -> GridMap:
    """Uniformly random obstacles (MovingAI random-H-W-D style), one connected free component.

    Exactly ``round(density * H * W)`` cells are drawn as obstacles; free cells outside the largest
    connected component are then blocked too, so every free cell can reach every other.
    """
    _check_size(height, width)
    if not 0.0 <= density_pct < 100.0:
        raise ValueError(f"density must be in [0, 100) percent, got {density_pct}")
    rng = np.random.default_rng(seed)
    n_cells = height * width
    n_obst = round(density_pct / 100.0 * n_cells)
    flat = np.zeros(n_cells, dtype=bool)
    flat[rng.choice(n_cells, size=n_obst, replace=False)] = True
    keep = largest_component(flat.reshape(height, width))
    return GridMap(~keep, name=f"random-{height}-{width}-{density_pct:g}-s{seed}")


def room_map(
    height: int, width: int, room: int, seed: int = 0, extra_door_prob: float = 0.5
) -> GridMap:
    """Square rooms of ``room - 1`` free cells separated by 1-cell walls (room-H-W-R style).

    Wall lines run along rows and columns 0, R, 2R, ...; each wall segment between two corners
    gets at most one door. A random spanning tree of rooms always gets doors (so the map is
    connected); every other inner segment gets one with ``extra_door_prob``; segments on the
    map's outer edge get one with the same probability (they are free cells that lead nowhere).
    """
    _check_size(height, width)
    if room < 2:
        raise ValueError(f"room period must be >= 2, got {room}")
    rng = np.random.default_rng(seed)
    blocked = np.zeros((height, width), dtype=bool)
    blocked[0:height:room, :] = True
    blocked[:, 0:width:room] = True
    n_r = -(-height // room)  # rooms per column (last one may be cut by the edge)
    n_c = -(-width // room)

    def span(k: int, size: int) -> tuple[int, int]:
        return k * room + 1, min((k + 1) * room, size)

    # Inner segments: vertical wall between room (i, j) and (i, j+1) at col (j+1)*room,
    # horizontal wall between (i, j) and (i+1, j) at row (i+1)*room.
    edges: list[tuple[str, int, int]] = []
    for i in range(n_r):
        for j in range(n_c):
            if (j + 1) * room < width:
                edges.append(("v", i, j))
            if (i + 1) * room < height:
                edges.append(("h", i, j))
    order = rng.permutation(len(edges))
    parent = list(range(n_r * n_c))

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    def open_door(kind: str, i: int, j: int) -> None:
        if kind == "v":
            lo, hi = span(i, height)
            blocked[rng.integers(lo, hi), (j + 1) * room] = False
        else:
            lo, hi = span(j, width)
            blocked[(i + 1) * room, rng.integers(lo, hi)] = False

    for e in order:
        kind, i, j = edges[e]
        a, b = i * n_c + j, (i * n_c + j + 1) if kind == "v" else ((i + 1) * n_c + j)
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[ra] = rb
            open_door(kind, i, j)
        elif rng.random() < extra_door_prob:
            open_door(kind, i, j)
    for j in range(n_c):  # outer top edge
        lo, hi = span(j, width)
        if lo < hi and rng.random() < extra_door_prob:
            blocked[0, rng.integers(lo, hi)] = False
    for i in range(n_r):  # outer left edge
        lo, hi = span(i, height)
        if lo < hi and rng.random() < extra_door_prob:
            blocked[rng.integers(lo, hi), 0] = False
    return GridMap(blocked, name=f"room-{height}-{width}-{room}-s{seed}")


def warehouse_map(
    shelf_length: int = 10,
    shelf_rows: int = 20,
    shelves_per_row: int = 10,
    shelf_depth: int = 2,
    aisle: int = 1,
    side_margin: int = 25,
    end_margin: int = 1,
    border: bool = True,
) -> GridMap:
    """The parametric MovingAI warehouse (warehouse-L-R-S-D-A): blocks of shelves and aisles.

    ``shelf_rows`` rows of ``shelves_per_row`` shelves, each ``shelf_length`` wide and
    ``shelf_depth`` deep, separated by ``aisle``-wide corridors, with ``side_margin`` free columns
    left and right (the workstation areas), ``end_margin`` free rows top and bottom, and a
    one-cell wall around everything. The defaults reproduce warehouse-10-20-10-2-1 (161x63).
    """
    for label, v in (
        ("shelf_length", shelf_length),
        ("shelf_rows", shelf_rows),
        ("shelves_per_row", shelves_per_row),
        ("shelf_depth", shelf_depth),
        ("aisle", aisle),
    ):
        if v < 1:
            raise ValueError(f"warehouse {label} must be >= 1, got {v}")
    b = 1 if border else 0
    inner_w = 2 * side_margin + shelves_per_row * shelf_length + (shelves_per_row - 1) * aisle
    inner_h = 2 * end_margin + shelf_rows * shelf_depth + (shelf_rows - 1) * aisle
    check_cells(inner_h + 2 * b, inner_w + 2 * b)
    blocked = np.zeros((inner_h + 2 * b, inner_w + 2 * b), dtype=bool)
    if border:
        blocked[[0, -1], :] = True
        blocked[:, [0, -1]] = True
    for i in range(shelf_rows):
        r0 = b + end_margin + i * (shelf_depth + aisle)
        for j in range(shelves_per_row):
            c0 = b + side_margin + j * (shelf_length + aisle)
            blocked[r0 : r0 + shelf_depth, c0 : c0 + shelf_length] = True
    name = f"warehouse-{shelf_length}-{shelf_rows}-{shelves_per_row}-{shelf_depth}-{aisle}"
    return GridMap(blocked, name=name)


def maze_map(height: int, width: int, corridor: int, seed: int = 0) -> GridMap:
    """A perfect maze (randomized depth-first search) with ``corridor``-wide passages and walls."""
    _check_size(height, width)
    if corridor < 1:
        raise ValueError(f"maze corridor width must be >= 1, got {corridor}")
    rng = np.random.default_rng(seed)
    n_r, n_c = (
        max(1, (height + corridor) // (2 * corridor)),
        max(1, (width + corridor) // (2 * corridor)),
    )
    blocked = np.ones((height, width), dtype=bool)

    def carve(r: int, c: int, dr: int = 0, dc: int = 0) -> None:
        r0, c0 = r * 2 * corridor, c * 2 * corridor
        blocked[r0 : r0 + corridor, c0 : c0 + corridor] = False
        if dr or dc:  # open the wall towards the previous cell
            pr, pc = r0 - dr * corridor, c0 - dc * corridor
            blocked[pr : pr + corridor, pc : pc + corridor] = False

    seen = np.zeros((n_r, n_c), dtype=bool)
    stack = [(0, 0)]
    seen[0, 0] = True
    carve(0, 0)
    while stack:
        r, c = stack[-1]
        nbrs = [
            (r + dr, c + dc, dr, dc)
            for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1))
            if 0 <= r + dr < n_r and 0 <= c + dc < n_c and not seen[r + dr, c + dc]
        ]
        if not nbrs:
            stack.pop()
            continue
        nr, nc, dr, dc = nbrs[rng.integers(len(nbrs))]
        seen[nr, nc] = True
        carve(nr, nc, dr, dc)
        stack.append((nr, nc))
    keep = largest_component(blocked)
    return GridMap(~keep, name=f"maze-{height}-{width}-{corridor}-s{seed}")


def _check_size(height: int, width: int) -> None:
    if height < 1 or width < 1:
        raise ValueError(f"map size must be positive, got {height}x{width}")
    check_cells(height, width)
