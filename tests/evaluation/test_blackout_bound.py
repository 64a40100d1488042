"""The blackout lower bound: exact values on hand-built maps, and never above any real path."""

from __future__ import annotations

import numpy as np

from panama.evaluation.blackout_bound import blackout_lower_bound


def _grid(rows: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """'.' free, '#' wall, 'x' free but in blackout."""
    arr = np.array([list(r) for r in rows])
    return arr != "#", arr == "x"


def test_detour_within_budget_avoids_the_dark_cell():
    # straight path 0,0 -> 0,4 crosses two dark cells; the bottom row is clear.
    free, black = _grid(["..xx.", "....."])
    starts, goals = np.array([[0, 0]]), np.array([[0, 4]])
    # shortest path 4 steps: 2 dark positions. 10 %: budget 4 -> 2. 50 %: budget 6 -> 0.
    assert blackout_lower_bound(free, black, starts, goals, slack=0.1).tolist() == [2]
    assert blackout_lower_bound(free, black, starts, goals, slack=0.5).tolist() == [0]


def test_start_and_goal_positions_count():
    free, black = _grid(["x..x"])
    assert blackout_lower_bound(free, black, [[0, 0]], [[0, 3]], slack=1.0).tolist() == [2]
    assert blackout_lower_bound(free, black, [[0, 1]], [[0, 1]]).tolist() == [0]


def test_bound_never_exceeds_a_shortest_path_in_random_maps():
    rng = np.random.default_rng(0)
    for _ in range(20):
        free = rng.random((7, 9)) > 0.2
        black = rng.random((7, 9)) > 0.6
        cells = np.argwhere(free)
        s, g = cells[rng.integers(len(cells))], cells[rng.integers(len(cells))]
        # any BFS shortest path is a candidate path: the bound is at most its blackout count
        from panama.planning.bfs import bfs_fields

        dist = bfs_fields(free, g[None])[0]
        if dist[s[0], s[1]] < 0:
            continue
        pos, count = s.copy(), int(black[s[0], s[1]])
        while dist[pos[0], pos[1]] > 0:
            for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
                r, c = pos[0] + dr, pos[1] + dc
                if 0 <= r < 7 and 0 <= c < 9 and dist[r, c] == dist[pos[0], pos[1]] - 1:
                    pos = np.array([r, c])
                    break
            count += int(black[pos[0], pos[1]])
        bound = blackout_lower_bound(free, black, s[None], g[None], slack=0.1)[0]
        assert 0 <= bound <= count
