"""Independent shortest paths: a lower bound whose conflicts are counted exactly."""

import numpy as np
import pytest

from panama.mapf import available_planners, get_planner, plan, register_planner, registry
from panama.mapf.checker import makespan, sum_of_costs, validate_solution
from panama.mapf.independent import count_conflicts, plan_independent
from panama.maps import GridMap, parse_ascii, sample_instance
from panama.planning import astar


def test_single_agent_shortest_path():
    grid = parse_ascii("""
        ....
        .##.
        ....
    """)
    res = plan_independent(grid, [[0, 0]], [[2, 3]])
    assert res.solved and res.info["collision_free"]
    assert res.makespan == len(astar(grid, (0, 0), (2, 3))) - 1 == 5
    # Greedy descent breaks ties in action order: up, down, left, right -> down first.
    assert res.paths[:, 0].tolist() == [[0, 0], [1, 0], [2, 0], [2, 1], [2, 2], [2, 3]]
    assert validate_solution(grid, [[0, 0]], [[2, 3]], res.paths).ok


def test_head_on_in_an_odd_corridor_is_one_vertex_conflict():
    grid = parse_ascii(".....")
    res = plan_independent(grid, [[0, 0], [0, 4]], [[0, 4], [0, 0]])
    assert res.solved and not res.info["collision_free"]
    assert (res.info["vertex_conflicts"], res.info["swap_conflicts"]) == (1, 0)  # meet at t=2
    report = validate_solution(grid, [[0, 0], [0, 4]], [[0, 4], [0, 0]], res.paths)
    assert [(v.kind, v.agent, v.other, v.t) for v in report.violations] == [("vertex", 0, 1, 2)]


def test_head_on_in_an_even_corridor_is_one_swap_conflict():
    grid = parse_ascii("....")
    res = plan_independent(grid, [[0, 0], [0, 3]], [[0, 3], [0, 0]])
    assert (res.info["vertex_conflicts"], res.info["swap_conflicts"]) == (0, 1)  # t=1->2
    assert res.info["lower_bound_soc"] == 6 and res.info["lower_bound_makespan"] == 3


def test_waiting_on_a_goal_in_the_way_counts():
    # Agent 1 reaches its goal (0, 1) at t=1 and stays; agent 0 walks through it at t=1.
    grid = parse_ascii("....")
    starts, goals = np.array([[0, 0], [0, 2]]), np.array([[0, 3], [0, 1]])
    res = plan_independent(grid, starts, goals)
    assert res.info["vertex_conflicts"] == 1 and res.info["swap_conflicts"] == 0
    assert makespan(res.paths, goals) == 3 and sum_of_costs(res.paths, goals) == 4


def test_conflict_counts_match_the_checker():
    grid = GridMap(np.random.default_rng(0).random((10, 10)) < 0.15)
    for seed in range(10):
        starts, goals = sample_instance(grid, 20, np.random.default_rng(seed))
        res = plan_independent(grid, starts, goals)
        report = validate_solution(grid, starts, goals, res.paths)
        assert len(report.of_kind("vertex")) == res.info["vertex_conflicts"]
        assert len(report.of_kind("swap")) == res.info["swap_conflicts"]
        assert not report.of_kind("move") and not report.of_kind("obstacle")


def test_count_conflicts_by_hand():
    paths = np.array(
        [
            [[0, 0], [0, 1], [5, 5]],
            [[0, 1], [0, 0], [5, 5]],  # 0 and 1 swap; 2 stays
            [
                [0, 1],
                [0, 1],
                [0, 1],
            ],  # three agents on one cell: three pairs (2 jumps, ignored here)
        ]
    )
    assert count_conflicts(paths) == (3 + 0, 1)


def test_max_steps_truncates_and_unreachable_fails():
    grid = parse_ascii("......")
    res = plan_independent(grid, [[0, 0]], [[0, 5]], max_steps=3)
    assert not res.solved and res.paths.shape == (4, 1, 2)
    res = plan_independent(parse_ascii("..#.."), [[0, 0], [0, 3]], [[0, 4], [0, 4]])
    assert not res.solved and not res.info["reachable"]


def test_registry():
    builtin = {"pibt", "pibt_swap", "pibt_net", "lacam", "lacam_net", "independent"}
    assert builtin <= set(available_planners())
    assert get_planner("independent") is plan_independent
    with pytest.raises(KeyError, match="unknown planner 'nope'"):
        get_planner("nope")

    def stay(grid, starts, goals, **_):
        return plan_independent(grid, starts, starts)

    register_planner("_test_stay", stay)
    try:
        with pytest.raises(KeyError, match="already registered"):
            register_planner("_test_stay", stay)
        res = plan(
            "_test_stay",
            parse_ascii("..."),
            [[0, 0]],
            [[0, 2]],
            time_limit_s=1.0,
            seed=0,
            max_steps=5,
        )
        assert res.makespan == 0
    finally:
        registry._REGISTRY.pop("_test_stay")
