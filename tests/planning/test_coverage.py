"""Coverage-weighted cost-to-go: exact tables on hand-built maps, BFS at cost 0, and the
invariant PIBT relies on (every off-goal cell has a neighbour exactly its own cost closer)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from panama.maps import parse_ascii
from panama.planning import UNREACHABLE, distance_fields
from panama.planning.coverage import coverage_fields, step_costs

U = UNREACHABLE

# Two ways from the top left to the top right corner of a ring: along the top row (4 steps) or
# down, along the bottom row and up (8 steps).
RING = parse_ascii("""
.....
.###.
.....
""")


def test_a_blackout_row_costs_extra_per_step_held_in_it():
    black = np.zeros(RING.shape, dtype=bool)
    black[0, 1:4] = True  # the short way's three middle cells are in blackout
    field = coverage_fields(RING.free, [(0, 4)], black, 2)[0]
    # from (0, 0): the top row holds (0, 0) once and three blackout cells, 1 + 3 x 3 = 10;
    # around the bottom, eight covered positions: 8
    np.testing.assert_array_equal(field, [[8, 9, 6, 3, 0], [7, U, U, U, 1], [6, 5, 4, 3, 2]])
    # at cost 1 the top row is 1 + 3 x 2 = 7, cheaper than the detour; at 0 it is BFS's 4
    assert coverage_fields(RING.free, [(0, 4)], black, 1)[0][0, 0] == 7
    assert coverage_fields(RING.free, [(0, 4)], black, 0)[0][0, 0] == 4


def test_cost_zero_is_bfs_and_obstacles_and_cut_off_cells_are_unreachable():
    grid = parse_ascii("""
        ..#..
        ..#..
    """)
    black = np.ones(grid.shape, dtype=bool)
    np.testing.assert_array_equal(coverage_fields(grid.free, [(0, 0)], black, 0),
                                  distance_fields(grid, [(0, 0)], cache=None))
    field = coverage_fields(grid.free, [(0, 0)], black, 3)[0]
    assert (field[:, 2:] == U).all()
    np.testing.assert_array_equal(field[:, :2], [[0, 4], [4, 8]])  # every step held costs 4


def test_bad_costs_and_maps_are_refused():
    free = np.ones((2, 3), dtype=bool)
    with pytest.raises(ValueError, match="blackout_cost must be an int >= 0"):
        step_costs(free, np.zeros((2, 3), dtype=bool), -1)
    with pytest.raises(ValueError, match="blackout_cost must be an int >= 0"):
        step_costs(free, np.zeros((2, 3), dtype=bool), 1.5)
    with pytest.raises(ValueError, match=r"blackout map has shape \(3, 2\)"):
        step_costs(free, np.zeros((3, 2), dtype=bool), 1)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), cost=st.integers(0, 5))
def test_every_off_goal_cell_has_a_neighbour_one_own_cost_closer(seed, cost):
    rng = np.random.default_rng(seed)
    free = rng.random((7, 9)) > 0.25
    black = rng.random((7, 9)) < 0.4
    goal = np.argwhere(free)[0]
    field = coverage_fields(free, [goal], black, cost)[0]
    steps = step_costs(free, black, cost)
    bfs = distance_fields(~free, [goal], cache=None)[0]
    np.testing.assert_array_equal(field == U, bfs == U)  # the same cells reach the goal
    for r, c in np.argwhere(field > 0):
        nbrs = [field[r + dr, c + dc] for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1))
                if 0 <= r + dr < 7 and 0 <= c + dc < 9 and field[r + dr, c + dc] != U]
        assert min(nbrs) == field[r, c] - steps[r, c]  # the Bellman equation, exactly
    assert (field[bfs > 0] >= bfs[bfs > 0]).all() and (field[bfs > 0] <= (1 + cost) * bfs[bfs > 0]).all()
