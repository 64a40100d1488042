import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from panama.maps import ACTION_DELTAS, make_map, parse_ascii, random_map
from panama.planning import UNREACHABLE, FieldCache, astar, distance_fields, next_cells

U = UNREACHABLE

POCKET = """
#.###
.....
"""


def test_hand_made_distances():
    grid = parse_ascii(POCKET)
    field = distance_fields(grid, [(1, 0)], cache=None)[0]
    np.testing.assert_array_equal(field, [[U, 2, U, U, U], [0, 1, 2, 3, 4]])


def test_distances_around_a_wall():
    grid = parse_ascii("""
        ...
        ##.
        ...
    """)
    field = distance_fields(grid, [(2, 0)], cache=None)[0]
    np.testing.assert_array_equal(field, [[6, 5, 4], [U, U, 3], [0, 1, 2]])


def test_unreachable_and_blocked_goal():
    grid = parse_ascii("""
        ..#..
        ..#..
    """)
    field = distance_fields(grid, [(0, 0)], cache=None)[0]
    assert (field[:, 3:] == U).all() and (field[:, 2] == U).all() and field[1, 1] == 2
    assert (distance_fields(grid, [(0, 2)], cache=None) == U).all()  # goal is an obstacle
    assert astar(grid, (0, 0), (0, 4)) is None


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 1000), density=st.sampled_from([0, 10, 25, 35]))
def test_bfs_equals_astar_on_random_maps(seed, density):
    grid = random_map(12, 14, density, seed=seed)
    rng = np.random.default_rng(seed)
    free = np.argwhere(grid.free)
    pairs = free[rng.integers(len(free), size=(6, 2))]
    fields = distance_fields(grid, pairs[:, 1], cache=None)
    for (start, goal), field in zip(pairs, fields, strict=True):
        path = astar(grid, tuple(start), tuple(goal))
        assert path is not None and path[0] == tuple(start) and path[-1] == tuple(goal)
        assert len(path) - 1 == field[tuple(start)]


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 1000), k=st.integers(1, 12))
def test_planned_steps_decrease_distance_by_one(seed, k):
    grid = random_map(16, 16, 20, seed=seed)
    rng = np.random.default_rng(seed)
    free = np.argwhere(grid.free)
    goals = free[rng.choice(len(free), 8, replace=False)]
    pos = free[rng.choice(len(free), 8, replace=False)]
    fields = distance_fields(grid, goals, cache=None)
    path = next_cells(fields, pos, k)  # (8, k, 2)
    prev = pos
    for t in range(k):
        cur = path[:, t]
        d_prev = fields[np.arange(8), prev[:, 0], prev[:, 1]]
        d_cur = fields[np.arange(8), cur[:, 0], cur[:, 1]]
        moved = np.abs(cur - prev).sum(1)
        np.testing.assert_array_equal(d_cur, np.maximum(d_prev - 1, 0))
        np.testing.assert_array_equal(moved, (d_prev > 0).astype(int))
        assert grid.is_free(cur).all()
        prev = cur


def test_tie_break_order_is_up_down_left_right():
    grid = make_map("empty-3-3")
    fields = distance_fields(grid, [(0, 0), (2, 2)], cache=None)
    path = next_cells(fields, np.array([[2, 2], [0, 0]]), 4)
    # From (2,2) to (0,0): up first, then up, then left; padded with the goal.
    np.testing.assert_array_equal(path[0], [[1, 2], [0, 2], [0, 1], [0, 0]])
    # From (0,0) to (2,2): down beats right.
    np.testing.assert_array_equal(path[1], [[1, 0], [2, 0], [2, 1], [2, 2]])
    assert ACTION_DELTAS.tolist() == [[0, 0], [-1, 0], [1, 0], [0, -1], [0, 1]]


def test_cache_hits_and_readonly():
    cache = FieldCache()
    grid = make_map("random-32-32-10", 0)
    free = np.argwhere(grid.free)
    goals = free[:5]
    first = distance_fields(grid, goals, cache=cache)
    assert cache.misses == 5 and len(cache) == 5
    again = distance_fields(grid, goals[::-1], cache=cache)
    assert cache.hits == 5
    np.testing.assert_array_equal(again, first[::-1])
    other = make_map("random-32-32-10", 1)
    distance_fields(other, goals[:1], cache=cache)
    assert len(cache) == 6  # keyed by map content, not by goal alone
    small = FieldCache(max_bytes=first[0].nbytes * 2)
    distance_fields(grid, goals, cache=small)
    assert len(small) == 2


def test_next_cells_validates():
    fields = np.zeros((2, 3, 3), np.int32)
    with pytest.raises(ValueError, match="1 positions for 2 fields"):
        next_cells(fields, np.zeros((1, 2), int), 2)
