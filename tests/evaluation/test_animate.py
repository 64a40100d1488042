"""What an evaluation animation draws: the intentions of each policy kind."""

from __future__ import annotations

import numpy as np

from panama.evaluation.animate import future_cells, intentions
from panama.mapf.types import SavedSolution

PATHS = np.array([[[0, 0], [5, 7]], [[0, 1], [5, 6]], [[0, 2], [4, 6]], [[0, 3], [4, 6]]])


def test_future_cells_pad_with_the_last_cell():
    plan = future_cells(PATHS, 3)  # (T+1, N, m, 2)
    assert plan.shape == (4, 2, 3, 2)
    np.testing.assert_array_equal(plan[0, 0], [[0, 1], [0, 2], [0, 3]])
    np.testing.assert_array_equal(plan[3, 1], [[4, 6]] * 3)


def test_a_planner_s_intentions_are_its_own_next_cells():
    sol = SavedSolution(meta={}, paths=PATHS, starts=PATHS[0], goals=PATHS[-1])
    np.testing.assert_array_equal(intentions(sol, "planner", 2), future_cells(PATHS, 2))
