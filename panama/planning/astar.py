"""Reference single-agent A* with the Manhattan heuristic (for tests and baselines)."""

from __future__ import annotations

import heapq

import numpy as np

from panama.maps.grid import GridMap, as_blocked

Cell = tuple[int, int]


def astar(grid: GridMap | np.ndarray, start: Cell, goal: Cell) -> list[Cell] | None:
    """Shortest 4-connected path from ``start`` to ``goal``, both included; None if unreachable.

    Ties are broken towards larger g (deeper nodes) and then insertion order, which keeps the
    open list small on open maps. Kept deliberately independent of the BFS kernels so tests can
    check one against the other.
    """
    blocked = as_blocked(grid)
    h, w = blocked.shape
    start, goal = (int(start[0]), int(start[1])), (int(goal[0]), int(goal[1]))
    for label, (r, c) in (("start", start), ("goal", goal)):
        if not (0 <= r < h and 0 <= c < w):
            raise ValueError(f"{label} {(r, c)} is outside the {h}x{w} map")
    if blocked[start] or blocked[goal]:
        return None

    def heuristic(cell: Cell) -> int:
        return abs(cell[0] - goal[0]) + abs(cell[1] - goal[1])

    g: dict[Cell, int] = {start: 0}
    parent: dict[Cell, Cell] = {}
    counter = 0
    open_list: list[tuple[int, int, int, Cell]] = [(heuristic(start), 0, counter, start)]
    closed: set[Cell] = set()
    while open_list:
        _, neg_g, _, cell = heapq.heappop(open_list)
        if cell in closed:
            continue
        if cell == goal:
            path = [cell]
            while path[-1] != start:
                path.append(parent[path[-1]])
            return path[::-1]
        closed.add(cell)
        r, c = cell
        for nxt in ((r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1)):
            if not (0 <= nxt[0] < h and 0 <= nxt[1] < w) or blocked[nxt] or nxt in closed:
                continue
            ng = -neg_g + 1
            if ng < g.get(nxt, 1 << 60):
                g[nxt] = ng
                parent[nxt] = cell
                counter += 1
                heapq.heappush(open_list, (ng + heuristic(nxt), -ng, counter, nxt))
    return None
