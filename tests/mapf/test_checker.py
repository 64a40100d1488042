"""The checker on hand-made plans: each rule broken once, by a known agent at a known time."""

import numpy as np
import pytest

from panama.mapf.checker import (
    agent_costs,
    isr,
    makespan,
    success,
    sum_of_costs,
    sum_of_loss,
    validate_solution,
)
from panama.maps import parse_ascii

POCKET = parse_ascii("""
#.###
.....
""")
STARTS = np.array([[1, 0], [1, 4]])
GOALS = np.array([[1, 4], [1, 0]])
# The optimal pocket plan: agent 0 ducks into (0, 1) and lets agent 1 pass (SoC 11, makespan 7).
GOOD = np.array(
    [
        [[1, 0], [1, 4]],
        [[1, 1], [1, 3]],
        [[0, 1], [1, 2]],
        [[0, 1], [1, 1]],
        [[1, 1], [1, 0]],
        [[1, 2], [1, 0]],
        [[1, 3], [1, 0]],
        [[1, 4], [1, 0]],
    ]
)  # (8, 2, 2)


def only(report, kind):
    assert not report.ok
    assert {v.kind for v in report.violations} == {kind}, report.errors
    assert len(report.violations) == 1, report.errors
    return report.violations[0]


def test_valid_plan_is_accepted_and_measured():
    report = validate_solution(POCKET, STARTS, GOALS, GOOD)
    assert report.ok and bool(report) and report.errors == []
    np.testing.assert_array_equal(agent_costs(GOOD, GOALS), [7, 4])
    assert sum_of_costs(GOOD, GOALS) == 11
    assert makespan(GOOD, GOALS) == 7
    assert isr(GOOD, GOALS) == 1.0 and success(GOOD, GOALS)


def test_accepts_a_raw_bool_grid_and_padding():
    padded = np.concatenate([GOOD, GOOD[-1:], GOOD[-1:]])
    assert validate_solution(POCKET.blocked, STARTS, GOALS, padded).ok
    assert makespan(padded, GOALS) == 7 and sum_of_costs(padded, GOALS) == 11


def test_wrong_start():
    bad = GOOD.copy()
    bad[0, 1] = [1, 3]  # agent 1 claims to start one cell left of its start
    v = only(validate_solution(POCKET, STARTS, GOALS, bad), "start")
    assert (v.agent, v.t) == (1, 0)
    assert "agent 1, t=0" in v.message and "(1, 3)" in v.message


def test_goal_not_reached():
    v = only(validate_solution(POCKET, STARTS, GOALS, GOOD[:6]), "goal")
    assert (v.agent, v.t) == (0, 5)
    assert "ends at (1, 2)" in v.message
    np.testing.assert_array_equal(agent_costs(GOOD[:6], GOALS), [5, 4])  # unfinished = horizon
    assert isr(GOOD[:6], GOALS) == 0.5 and not success(GOOD[:6], GOALS)
    assert makespan(GOOD[:6], GOALS) == 5


def test_outside_the_map():
    grid = parse_ascii("...")
    paths = np.array([[[0, 2]], [[0, 3]], [[0, 2]]])
    v = only(validate_solution(grid, [[0, 2]], [[0, 2]], paths), "bounds")
    assert (v.agent, v.t) == (0, 1) and "outside the 1x3 map" in v.message


def test_on_an_obstacle():
    paths = np.array([[[1, 2]], [[0, 2]], [[1, 2]]])
    v = only(validate_solution(POCKET, [[1, 2]], [[1, 2]], paths), "obstacle")
    assert (v.agent, v.t) == (0, 1) and "(0, 2)" in v.message


@pytest.mark.parametrize(
    ("cell", "jump"), [([1, 1], [1, 3]), ([1, 0], [0, 1])], ids=["two-cells", "diagonal"]
)
def test_non_neighbour_move(cell, jump):
    paths = np.array([[cell], [cell], [jump], [cell]])
    report = validate_solution(POCKET, [cell], [cell], paths)
    assert {v.kind for v in report.violations} == {"move"}
    moves = report.of_kind("move")
    assert [(m.agent, m.t) for m in moves] == [(0, 1), (0, 2)]
    assert "t=1->2" in moves[0].message


def test_vertex_conflict():
    grid = parse_ascii("...\n...")
    starts, goals = np.array([[0, 0], [0, 2]]), np.array([[0, 1], [1, 1]])
    paths = np.array([[[0, 0], [0, 2]], [[0, 1], [0, 1]], [[0, 1], [1, 1]]])
    v = only(validate_solution(grid, starts, goals, paths), "vertex")
    assert (v.agent, v.other, v.t) == (0, 1, 1)
    assert v.message == "agent 0, t=1: vertex conflict with agent 1 at (0, 1)"


def test_three_agents_on_one_cell_are_three_conflicts():
    grid = parse_ascii("...\n...")
    starts = np.array([[0, 0], [0, 2], [1, 1]])
    paths = np.array([starts, [[0, 1], [0, 1], [0, 1]]])
    report = validate_solution(grid, starts, paths[-1], paths)
    assert [(v.agent, v.other, v.t) for v in report.of_kind("vertex")] == [
        (0, 1, 1),
        (0, 2, 1),
        (1, 2, 1),
    ]


def test_swap_conflict():
    grid = parse_ascii("....")
    starts, goals = np.array([[0, 1], [0, 2]]), np.array([[0, 2], [0, 1]])
    paths = np.array([[[0, 1], [0, 2]], [[0, 2], [0, 1]]])
    v = only(validate_solution(grid, starts, goals, paths), "swap")
    assert (v.agent, v.other, v.t) == (0, 1, 0)
    assert "swap conflict with agent 1" in v.message and "t=0->1" in v.message


def test_following_and_rotation_are_allowed():
    grid = parse_ascii("..\n..\n..")
    # Following: a train of two agents moves down together.
    follow = np.array([[[0, 0], [1, 0]], [[1, 0], [2, 0]]])
    assert validate_solution(grid, follow[0], follow[-1], follow).ok
    # Rotation: four agents cycle around the top 2x2 block in one step.
    ring = np.array([[0, 0], [0, 1], [1, 1], [1, 0]])
    rotate = np.array([ring, np.roll(ring, -1, axis=0)])
    assert validate_solution(grid, rotate[0], rotate[-1], rotate).ok


def test_shape_mismatch():
    v = only(validate_solution(POCKET, STARTS, GOALS, GOOD[:, :1]), "shape")
    assert "expected (T+1, 2, 2)" in v.message


def test_several_errors_are_all_listed_and_capped():
    paths = GOOD.copy()
    paths[3, 0] = [1, 1]  # agent 0 leaves the pocket early: vertex conflict with agent 1 at t=3
    report = validate_solution(POCKET, STARTS, GOALS, paths)
    assert [(v.kind, v.agent, v.t) for v in report.violations] == [("vertex", 0, 3)]
    wild = np.zeros((4, 2, 2), dtype=np.int64) + 9  # everything off the map
    capped = validate_solution(POCKET, STARTS, GOALS, wild, max_errors=3)
    assert len(capped.violations) == 3 and capped.truncated


def test_costs_count_the_last_arrival():
    goals = np.array([[0, 0]])
    # At the goal at t=0, leaves at t=1, back at t=3: cost 3 (standard SoC), not 0.
    paths = np.array([[[0, 0]], [[0, 1]], [[0, 1]], [[0, 0]], [[0, 0]]])
    assert agent_costs(paths, goals).tolist() == [3]
    assert agent_costs(paths[:1], goals).tolist() == [0]
    assert sum_of_loss(paths, goals) == 3 == sum_of_costs(paths, goals)
    # Arrive at t=1, wait, leave at t=2, return at t=3->4: SoC 4, but LaCAM*'s sum of loss
    # does not charge the wait on the goal (t=1->2), so 3.
    paths = np.array([[[0, 1]], [[0, 0]], [[0, 0]], [[0, 1]], [[0, 0]]])
    assert sum_of_costs(paths, goals) == 4 and sum_of_loss(paths, goals) == 3
