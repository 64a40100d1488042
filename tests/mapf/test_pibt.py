"""PIBT on hand-checked tiny maps, and the checker's verdict on random instances."""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from panama.mapf.checker import makespan, sum_of_costs, validate_solution
from panama.mapf.pibt import plan_pibt, plan_pibt_net, plan_pibt_swap, warmup
from panama.mapf.registry import get_planner
from panama.maps import (
    GridMap,
    largest_component,
    load_map,
    load_scenario,
    parse_ascii,
    sample_instance,
)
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
    for seed in range(10):  # both first moves are equally short: SINR decides, not the seed
        res = plan_pibt_net(grid, [[0, 0]], [[2, 2]], seed=seed, sinr=sinr)
        assert res.paths[:, 0].tolist() == [[0, 0], [1, 0], [2, 0], [2, 1], [2, 2]]
    sinr_right = sinr.T.copy()  # top row and right column covered: go right first
    res = plan_pibt_net(grid, [[0, 0]], [[2, 2]], seed=0, sinr=sinr_right)
    assert res.paths[:, 0].tolist() == [[0, 0], [0, 1], [0, 2], [1, 2], [2, 2]]
    # Plain PIBT ignores the map; the tie-break never lengthens the plan.
    assert plan_pibt(grid, [[0, 0]], [[2, 2]], sinr=sinr).makespan == 4


def test_network_aware_prefers_high_sinr_next_to_another_agent():
    # Agent 0 (top left -> bottom right) has two equally short first moves, down (SINR 0.8) and
    # right (SINR 0.4); agent 1 crosses the bottom row and never blocks either. Every seed takes
    # the better-covered one, and both agents still arrive in their optimal time.
    grid = GridMap(np.zeros((3, 4), dtype=bool))
    sinr = np.full((3, 4), 0.4)
    sinr[1, 0] = 0.8
    starts, goals = np.array([[0, 0], [2, 3]]), np.array([[2, 2], [0, 3]])
    for seed in range(10):
        res = plan_pibt_net(grid, starts, goals, seed=seed, sinr=sinr)
        assert res.solved and validate_solution(grid, starts, goals, res.paths).ok
        assert res.paths[1, 0].tolist() == [1, 0]
        assert sum_of_costs(res.paths, goals) == 4 + 2


def test_network_aware_escape_from_the_goal_stays_random():
    # Agent 1 rests on its goal, the centre of a plus; agent 0 walks through it. Agent 1's
    # escapes (up, down, right) are all one step from its goal and none brings it closer, so
    # the tie-break stays classic PIBT's random one even though "up" is far better covered:
    # always stepping to the same cell is what livelocked pibt_net in corridors.
    plus = parse_ascii("""
        #.#
        ...
        #.#
    """)
    sinr = np.zeros((3, 3))
    sinr[0, 1] = 1.0
    starts, goals = np.array([[1, 0], [1, 1]]), np.array([[1, 2], [1, 1]])
    escapes, solved = set(), 0
    for seed in range(20):
        res = plan_pibt_net(plus, starts, goals, seed=seed, sinr=sinr, max_steps=50)
        report = validate_solution(plus, starts, goals, res.paths)
        assert {v.kind for v in report.violations} <= {"goal"}, report.errors
        assert res.paths[1, 0].tolist() == [1, 1]  # agent 0 pushes agent 1 off its goal
        escapes.add(tuple(res.paths[1, 1].tolist()))
        # Escaping right into agent 0's goal is classic PIBT's dead-end livelock; up/down solve.
        solved += res.solved
        assert res.solved == (res.paths[1, 1].tolist() != [1, 2])
    assert escapes == {(0, 1), (2, 1), (1, 2)} and solved >= 5


def _random1(movingai_dir: Path):
    scen = load_scenario(movingai_dir / "scen" / "random-32-32-10-random-1.scen")
    return scen, load_map(movingai_dir / "maps" / scen.map_name)


@pytest.mark.parametrize("source", ["dnet", "noise"])
def test_network_aware_solves_random1_like_plain_pibt(movingai_dir: Path, source: str):
    """Regression: pibt_net livelocked on random-32-32-10-random-1 at N = 32..128 (ISR 0.94-0.98
    after 1000 steps) where plain PIBT solves, because SINR ordered the escapes of agents pushed
    off their goals. ``dnet``: the D-Net map the evaluation uses; ``noise``: i.i.d. SINR, which
    livelocked the old tie-break at N = 128 for every seed (no D-Net needed)."""
    scen, grid = _random1(movingai_dir)
    if source == "dnet":
        from panama.evaluation.links import sinr_map

        sinr, seeds = sinr_map(grid, 0), [0]
        if sinr is None:
            pytest.skip("panama.wireless cannot build a network for this map")
    else:
        sinr, seeds = np.random.default_rng(0).random(grid.shape), [0, 1, 2]
    for n in (32, 64, 128):
        starts, goals = scen.first(n).starts, scen.first(n).goals
        for seed in seeds:
            assert plan_pibt(grid, starts, goals, seed=seed).solved
            res = plan_pibt_net(grid, starts, goals, seed=seed, sinr=sinr, max_steps=1000)
            assert res.solved, f"N={n} seed={seed}: pibt_net did not solve"
            assert validate_solution(grid, starts, goals, res.paths).ok


def test_pibt_swap_is_registered_and_passes_the_pocket():
    planner = get_planner("pibt_swap")
    assert planner is plan_pibt_swap
    res = planner(POCKET, SWAP_STARTS, SWAP_GOALS, seed=0, max_steps=40, sinr=np.ones((2, 5)))
    assert res.solved and res.info["swap"] and res.info["planner"] == "pibt_swap"
    np.testing.assert_array_equal(
        res.paths, plan_pibt(POCKET, SWAP_STARTS, SWAP_GOALS, seed=0, max_steps=40, swap=True).paths
    )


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


RING = parse_ascii("""
.....
.###.
.....
""")  # top left to top right: 4 steps along the top, 8 around


@pytest.mark.parametrize(("cost", "makespan"), [(0, 4), (1, 4), (2, 8), (5, 8)])
def test_pibt_swap_net_detours_when_blackout_costs_more_than_the_detour(cost, makespan):
    sinr = np.ones((3, 5))
    sinr[0, 1:4] = 0.0  # three blackout cells on the short way: 1 + 3 (1 + c) against 8
    res = get_planner("pibt_swap_net")(RING, [[0, 0]], [[0, 4]], sinr=sinr, blackout_cost=cost,
                                       seed=0, max_steps=20)
    assert res.solved and res.makespan == makespan and res.info["blackout_cost"] == cost
    in_blackout = sum(sinr[r, c] == 0.0 for r, c in res.paths[:, 0])
    assert in_blackout == (3 if makespan == 4 else 0)
    assert res.info["planner"] == "pibt_swap_net"
    # the registry's default cost is BLACKOUT_COST; without a map it is plain PIBT+swap
    assert get_planner("pibt_swap_net")(RING, [[0, 0]], [[0, 4]], sinr=sinr).makespan == 8
    assert get_planner("pibt_swap_net")(RING, [[0, 0]], [[0, 4]]).makespan == 4


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), cost=st.integers(1, 4))
def test_coverage_weighted_pibt_never_breaks_the_rules(seed, cost):
    grid, starts, goals = random_instance(seed, 8, 12)
    sinr = np.random.default_rng(seed).random(grid.shape)
    res = plan_pibt(grid, starts, goals, seed=seed, max_steps=80, swap=True, sinr=sinr,
                    network_aware=True, blackout_cost=cost)
    report = validate_solution(grid, starts, goals, res.paths)
    if res.solved:
        assert report.ok, report.errors
    else:
        assert {v.kind for v in report.violations} <= {"goal"}, report.errors
