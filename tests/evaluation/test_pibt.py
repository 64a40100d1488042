"""PIBT on hand-checked tiny maps, and the checker's verdict on random instances."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from panama.evaluation.checker import makespan, sum_of_costs, validate_solution
from panama.evaluation.pibt import plan_pibt, plan_pibt_net, warmup
from panama.maps import GridMap, largest_component, parse_ascii, sample_instance
from panama.planning import astar

POCKET = parse_ascii("""
#.###
.....
""")
SWAP_STARTS, SWAP_GOALS = np.array([[1, 0], [1, 4]]), np.array([[1, 4], [1, 0]])


@pytest.fixture(scope="module", autouse=True)
def _compiled():
    warmup()  # numba compiles (or loads its cache) once, outside the tests' time limits


def random_instance(seed: int, max_side: int, max_agents: int):
    """A seeded random map (H, W <= max_side) with an instance in its largest component."""
    rng = np.random.default_rng(seed)
    h, w = rng.integers(2, max_side + 1, size=2)
    grid = GridMap(rng.random((h, w)) < rng.uniform(0.0, 0.3))
    cells = int(largest_component(grid).sum())
    if cells == 0:
        grid, cells = GridMap(np.zeros((h, w), dtype=bool)), int(h * w)
    n = int(rng.integers(1, min(max_agents, cells) + 1))
    starts, goals = sample_instance(grid, n, rng, swap_fraction=float(rng.uniform()))
    return grid, starts, goals


def test_following_in_a_corridor_is_optimal():
    grid = parse_ascii(".....")
    starts, goals = np.array([[0, 0], [0, 1]]), np.array([[0, 3], [0, 4]])
    res = plan_pibt(grid, starts, goals, seed=3)
    assert res.solved and validate_solution(grid, starts, goals, res.paths).ok
    # The front agent inherits priority and moves first: both move every step.
    np.testing.assert_array_equal(res.paths[:, 0, 1], [0, 1, 2, 3])
    np.testing.assert_array_equal(res.paths[:, 1, 1], [1, 2, 3, 4])
    assert makespan(res.paths, goals) == 3 and sum_of_costs(res.paths, goals) == 6


def test_single_agent_follows_a_shortest_path():
    grid = parse_ascii("""
        .....
        .###.
        ...#.
        .#...
    """)
    res = plan_pibt(grid, [[0, 0]], [[3, 2]], seed=0)
    expected = len(astar(grid, (0, 0), (3, 2))) - 1
    assert res.solved and res.makespan == expected == 5
    assert validate_solution(grid, [[0, 0]], [[3, 2]], res.paths).ok


def test_agents_without_interaction_are_optimal():
    grid = GridMap(np.zeros((6, 6), dtype=bool))
    starts = np.array([[0, 0], [5, 5], [0, 5]])
    goals = np.array([[0, 4], [5, 1], [3, 5]])
    res = plan_pibt(grid, starts, goals, seed=0)
    assert res.solved and res.makespan == 4 and sum_of_costs(res.paths, goals) == 4 + 4 + 3


@pytest.mark.parametrize("seed", range(5))
def test_pocket_swap_classic_livelocks_swap_technique_solves(seed):
    classic = plan_pibt(POCKET, SWAP_STARTS, SWAP_GOALS, seed=seed, max_steps=40)
    assert not classic.solved and classic.paths.shape == (41, 2, 2)
    report = validate_solution(POCKET, SWAP_STARTS, SWAP_GOALS, classic.paths)
    assert {v.kind for v in report.violations} == {"goal"}  # incomplete, but never illegal
    swapped = plan_pibt(POCKET, SWAP_STARTS, SWAP_GOALS, seed=seed, max_steps=40, swap=True)
    assert swapped.solved and validate_solution(POCKET, SWAP_STARTS, SWAP_GOALS, swapped.paths).ok
    assert swapped.makespan >= 7  # 7 is optimal (one agent waits in the pocket)


def test_same_seed_same_plan():
    grid, starts, goals = random_instance(11, 8, 10)
    a = plan_pibt(grid, starts, goals, seed=5, swap=True)
    b = plan_pibt(grid, starts, goals, seed=5, swap=True)
    np.testing.assert_array_equal(a.paths, b.paths)


def test_unreachable_goal_and_bad_input():
    grid = parse_ascii("..#..")
    res = plan_pibt(grid, [[0, 0]], [[0, 4]])
    assert not res.solved and res.paths.shape == (1, 1, 2) and not res.info["reachable"]
    with pytest.raises(ValueError, match="share a start"):
        plan_pibt(grid, [[0, 0], [0, 0]], [[0, 1], [0, 3]])
    with pytest.raises(ValueError, match="obstacle"):
        plan_pibt(grid, [[0, 2]], [[0, 1]])


def test_network_aware_prefers_high_sinr_among_shortest_moves():
    grid = GridMap(np.zeros((3, 3), dtype=bool))
    sinr = np.zeros((3, 3))
    sinr[:, 0] = 1.0  # the left column and bottom row are well covered
    sinr[2, :] = 1.0
    for seed in range(5):
        res = plan_pibt_net(grid, [[0, 0]], [[2, 2]], seed=seed, sinr=sinr)
        assert res.paths[:, 0].tolist() == [[0, 0], [1, 0], [2, 0], [2, 1], [2, 2]]
    sinr_right = sinr.T.copy()  # top row and right column covered: go right first
    res = plan_pibt_net(grid, [[0, 0]], [[2, 2]], seed=0, sinr=sinr_right)
    assert res.paths[:, 0].tolist() == [[0, 0], [0, 1], [0, 2], [1, 2], [2, 2]]
    # Plain PIBT ignores the map; the tie-break never lengthens the plan.
    assert plan_pibt(grid, [[0, 0]], [[2, 2]], sinr=sinr).makespan == 4


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), swap=st.booleans(), net=st.booleans())
def test_random_instances_never_break_the_rules(seed, swap, net):
    grid, starts, goals = random_instance(seed, 8, 12)
    sinr = np.random.default_rng(seed).random(grid.shape) if net else None
    res = plan_pibt(
        grid, starts, goals, seed=seed, max_steps=60, swap=swap, sinr=sinr, network_aware=net
    )
    assert res.paths.shape[1:] == (len(starts), 2) and res.paths.dtype == np.int64
    assert res.paths.shape[0] <= 61
    report = validate_solution(grid, starts, goals, res.paths)
    if res.solved:
        assert report.ok, report.errors
    else:
        assert {v.kind for v in report.violations} <= {"goal"}, report.errors
