"""LaCAM*'s LNS refiner: exact replanned paths on hand-built plans, never an invalid or costlier
plan, optima kept, and the anytime loop's checkpoints.

No test here asserts on what a clock-limited run finds: the refiner runs a fixed number of
steps, LaCAM* a ``refine_steps`` or ``max_nodes`` budget, and time limits are ones the tiny
searches never reach (they end by proving optimality). What the checkpoints hold depends on the
machine's speed, so their test asserts only what holds at any speed.
"""

import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_lacam import brute_force, tiny_instance  # the tiny instances and their optimum

from panama.mapf.checker import makespan, sum_of_loss, validate_solution
from panama.mapf.lacam import plan_lacam, warmup
from panama.mapf.lacam_search import LaCAMSearch
from panama.mapf.pibt import prepare
from panama.mapf.refine import RefineConfig, Refiner
from panama.mapf.refine_kernels import _goal_penalty, clear, plan_path
from panama.maps import GridMap, largest_component, parse_ascii, sample_instance

OPEN_2X3 = parse_ascii("""
...
...
""")
TEE = parse_ascii("""
...
#.#
""")
PLUS = parse_ascii("""
#.#
...
#.#
""")


UNREACHED_S = 300.0  # a time limit these tiny searches never reach: they prove optimality first


@pytest.fixture(scope="module", autouse=True)
def _compiled():
    warmup()


def refine_steps(refiner: Refiner, steps: int = 100) -> None:
    """A fixed amount of refinement (``Refiner.run`` stops at a clock deadline instead)."""
    for _ in range(steps):
        refiner.step()


def refiner_for(grid, paths, sinr=None, **kwargs):
    """A refiner on a hand-built plan: ``paths`` lists each agent's cells, padded by staying."""
    horizon = max(len(p) for p in paths) - 1
    cells = np.array([p + [p[-1]] * (horizon + 1 - len(p)) for p in paths])  # (N, T+1, 2)
    starts, goals = cells[:, 0], cells[:, -1]
    problem = prepare(grid, starts, goals, sinr)
    configs = (cells[..., 0] * grid.shape[1] + cells[..., 1]).T.astype(np.int32)  # (T+1, N)
    assert validate_solution(grid, starts, goals, problem.to_cells(configs)).ok
    return Refiner(problem, configs, **kwargs), problem


def replanned_cells(refiner, problem, agent):
    path = refiner.replan_agent(agent)
    return None if path is None else [tuple(c) for c in problem.to_cells(path).tolist()]


def test_waits_for_an_agent_crossing_its_way():
    crosser = [(0, 1), (1, 1), (2, 1)]
    slow = [(1, 0)] * 4 + [(1, 1), (1, 2)]
    refiner, problem = refiner_for(PLUS, [crosser, slow])
    assert refiner.loss == 2 + 5
    assert replanned_cells(refiner, problem, 1) == [(1, 0), (1, 0), (1, 1), (1, 2)]
    assert refiner.loss == 7  # replan_agent leaves the plan as it was


def test_never_swaps_with_an_oncoming_agent():
    # Agent 0 walks (0,0) -> (0,2) through agent 1's start; stepping straight to (0,0) would swap
    # with it, and dodging to (0,2) is a dead end, so agent 1 ducks into the stem and comes back.
    walker = [(0, 0), (0, 1), (0, 2)]
    ducker = [(0, 1), (1, 1), (1, 1), (0, 1), (0, 0)]
    refiner, problem = refiner_for(TEE, [walker, ducker])
    assert replanned_cells(refiner, problem, 1) == [(0, 1), (1, 1), (0, 1), (0, 0)]


def test_waits_on_its_goal_for_free_and_steps_aside_for_a_passer_by():
    # Agent 1 passes agent 0's goal (0,1) at t=3 on its way to (0,0). Least loss: arrive at t=1,
    # wait on the goal (free), step down at t=3, come back at t=4 (loss 3; arriving at t=4
    # by waiting elsewhere would cost 4). Dodging sideways would swap with the passer-by.
    arriving = [(0, 0), (1, 0), (1, 1), (1, 1), (0, 1)]
    passer = [(0, 2), (0, 2), (0, 2), (0, 1), (0, 0)]
    refiner, problem = refiner_for(OPEN_2X3, [arriving, passer])
    assert replanned_cells(refiner, problem, 0) == [(0, 0), (0, 1), (0, 1), (1, 1), (0, 1)]
    refine_steps(refiner)
    assert refiner.loss <= 3 + 4
    plan = problem.to_cells(refiner.configs())
    assert validate_solution(OPEN_2X3, plan[0], plan[-1], plan).ok


@pytest.mark.parametrize("good_row", [0, 1])
def test_network_aware_replanning_prefers_covered_cells(good_row):
    # Three equally short routes from (0,0) to (1,2); SINR decides between them (lacam_net).
    sinr = np.full(OPEN_2X3.shape, 0.2)
    sinr[good_row] = 0.9
    refiner, problem = refiner_for(OPEN_2X3, [[(0, 0), (0, 1), (1, 1), (1, 2)]], sinr=sinr)
    middle = [(0, 1), (0, 2)] if good_row == 0 else [(1, 0), (1, 1)]
    assert replanned_cells(refiner, problem, 0) == [(0, 0), *middle, (1, 2)]


def test_no_path_within_the_bound():
    crosser = [(0, 1), (1, 1), (2, 1)]
    slow = [(1, 0)] * 4 + [(1, 1), (1, 2)]
    refiner, _ = refiner_for(PLUS, [crosser, slow])
    nbr, deg, dist, start, goal, _, tbq = refiner.inst
    out = np.zeros(refiner.cap, dtype=np.int32)
    clear(refiner.occ, refiner.hz, refiner.paths[1], refiner.ends[1], goal[1], 1)
    args = (nbr, deg, refiner.occ, refiner.hz[0])
    for bound, arrival in ((2, -1), (3, 3)):  # the crosser forces one wait: loss 3
        e = plan_path(start[1], goal[1], dist[1], *args, bound, 9, tbq, refiner.aws, out, 1000)
        assert e == arrival
    e = plan_path(start[1], goal[1], dist[1], *args, 3, 9, tbq, refiner.aws, out, 2)
    assert e == -1  # out of expansions: the goal is found at the third


def test_goal_penalty_counts_the_dodges_a_busy_goal_forces():
    occ = np.full((10, 1), -1, dtype=np.int32)  # one cell, the goal, busy at t = 3, 4 and 7
    occ[[3, 4, 7], 0] = 5
    # From t <= 2: dodge [3, 4] (3) and [7] (2); from 5-6: dodge [7]; arriving at 7 means 8.
    assert _goal_penalty(occ, 0, 9).tolist() == [5, 5, 5, 4, 3, 2, 2, 1, 0, 0, 0]


def test_makespan_objective_never_lengthens_the_plan():
    crosser = [(0, 1), (1, 1), (2, 1)]
    slow = [(1, 0)] * 4 + [(1, 1), (1, 2)]
    refiner, _ = refiner_for(PLUS, [crosser, slow], makespan_objective=True)
    assert refiner.cost == 5
    refine_steps(refiner)
    assert refiner.cost == 3 and refiner.loss == 5


def test_max_makespan_caps_replanned_arrivals():
    crosser = [(0, 1), (1, 1), (2, 1)]
    slow = [(1, 0)] * 4 + [(1, 1), (1, 2)]
    for cap, expected in ((2, None), (3, [(1, 0), (1, 0), (1, 1), (1, 2)])):
        refiner, problem = refiner_for(PLUS, [crosser, slow], max_makespan=cap)
        assert replanned_cells(refiner, problem, 1) == expected


def test_table_growth_keeps_the_plan():
    refiner, problem = refiner_for(PLUS, [[(0, 1), (1, 1), (2, 1)], [(1, 0)] * 4 + [(1, 1)]])
    before, cap = refiner.configs().copy(), refiner.cap
    refiner._grow()
    assert refiner.cap > cap and np.array_equal(refiner.configs(), before)
    refine_steps(refiner)
    plan = problem.to_cells(refiner.configs())
    assert validate_solution(PLUS, plan[0], plan[-1], plan).ok


def test_config_checks_name_the_field():
    with pytest.raises(ValueError, match="neighbourhood_size"):
        RefineConfig(neighbourhood_size=0)
    with pytest.raises(ValueError, match="neighbourhoods"):
        RefineConfig(neighbourhoods=("bogus",))
    with pytest.raises(ValueError, match="search_share"):
        RefineConfig(search_share=1.0)


def first_solution(grid, starts, goals, seed):
    problem = prepare(grid, starts, goals)
    search = LaCAMSearch(
        problem,
        seed=seed,
        objective="sum_of_loss",
        anytime=False,
        swap=True,
        restart_prob=0.1,
        random_insert_prob=0.01,
    )
    search.search(time.perf_counter() + UNREACHED_S, time.perf_counter(), None)
    return problem, search.solution()


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**31 - 1),
    makespan_objective=st.booleans(),
    capped=st.booleans(),
    kinds=st.sampled_from([("random",), ("agent",), ("map",), ("random", "agent", "map")]),
)
def test_refined_plan_is_always_valid_and_never_costlier(seed, makespan_objective, capped, kinds):
    rng = np.random.default_rng(seed)
    h, w = rng.integers(3, 9, size=2)
    grid = GridMap(rng.random((h, w)) < 0.2)
    cells = int(largest_component(grid).sum())
    n = int(rng.integers(2, max(3, min(16, cells // 2)) + 1))
    if cells < n + 1:
        return
    starts, goals = sample_instance(grid, n, rng, swap_fraction=float(rng.uniform()))
    problem, configs = first_solution(grid, starts, goals, seed)
    if configs is None:
        return  # infeasible
    size = int(rng.integers(1, 5))
    config = RefineConfig(neighbourhood_size=size, neighbourhoods=kinds)
    span = len(configs) - 1
    refiner = Refiner(
        problem,
        configs,
        seed=seed,
        makespan_objective=makespan_objective,
        max_makespan=span if capped else None,
        config=config,
    )
    loss = sum_of_loss(problem.to_cells(configs), goals)
    assert (refiner.loss, refiner.makespan) == (loss, span)
    for _ in range(60):
        refiner.step()
        plan = problem.to_cells(refiner.configs())
        report = validate_solution(grid, starts, goals, plan)
        assert report.ok, report.errors
        assert sum_of_loss(plan, goals) == refiner.loss <= loss
        if makespan_objective or capped:
            assert makespan(plan, goals) <= span
        loss = refiner.loss


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1))
def test_refiner_keeps_a_brute_force_optimum(seed):
    grid, starts, goals = tiny_instance(seed)
    optimum = brute_force(grid, starts, goals, "sum_of_loss")
    if optimum is None:
        return
    res = plan_lacam(grid, starts, goals, time_limit_s=UNREACHED_S, seed=seed)
    assert res.info["optimal"] and res.info["cost"] == optimum
    problem = prepare(grid, starts, goals)
    configs = (res.paths[..., 0] * grid.shape[1] + res.paths[..., 1]).astype(np.int32)
    refiner = Refiner(problem, configs, seed=seed, config=RefineConfig(neighbourhood_size=2))
    for _ in range(40):
        refiner.step()
    assert refiner.loss == optimum
    plan = problem.to_cells(refiner.configs())
    assert validate_solution(grid, starts, goals, plan).ok


def _crowded_instance():
    grid = GridMap(np.random.default_rng(1).random((24, 24)) < 0.2)
    starts, goals = sample_instance(grid, 60, np.random.default_rng(2))
    return grid, starts, goals


def test_checkpoints_record_ever_better_valid_plans():
    # Checkpoints are wall-clock times, so how much has been found by each depends on the
    # machine's speed (none at all on a machine busy enough); this asserts what holds at any speed.
    grid, starts, goals = _crowded_instance()
    res = plan_lacam(grid, starts, goals, time_limit_s=0.6, seed=0, checkpoints_s=(0.2, 0.4, 0.6))
    records = res.info["checkpoints"]
    assert [r["t_s"] for r in records] == [0.2, 0.4, 0.6]
    found = [r for r in records if r["configs"] is not None]
    assert records[len(records) - len(found) :] == found  # once found, a plan is always there
    losses = [r["sum_of_loss"] for r in found]
    assert losses == sorted(losses, reverse=True)
    assert (losses[-1] if found else None) == res.info["cost"]
    for r in found:
        cells = np.stack([r["configs"] // grid.shape[1], r["configs"] % grid.shape[1]], axis=-1)
        assert validate_solution(grid, starts, goals, cells).ok


def test_refinement_beats_the_search_alone_on_a_work_budget():
    # Budgets instead of a clock, so the same plans come out on a busy or an idle machine: 200
    # refiner steps (about 0.05 s) against the search alone for 2,000 nodes (about 0.15 s).
    grid, starts, goals = _crowded_instance()
    res = plan_lacam(grid, starts, goals, time_limit_s=UNREACHED_S, seed=0, refine_steps=200)
    assert res.solved and res.info["refine_steps"] == 200
    assert res.info["cost"] < res.info["first_cost"]
    assert validate_solution(grid, starts, goals, res.paths).ok
    plain = plan_lacam(
        grid, starts, goals, time_limit_s=UNREACHED_S, seed=0, refine=False, max_nodes=2000
    )
    assert plain.solved and "refine_steps" not in plain.info and plain.expanded == 2000
    assert res.info["cost"] < plain.info["cost"] < plain.info["first_cost"]


def test_refinement_on_the_makespan_objective_keeps_the_search_optimum():
    grid = parse_ascii("""
        #.#
        ...
        ...
    """)
    starts, goals = np.array([[1, 0], [1, 2], [2, 1]]), np.array([[1, 2], [1, 0], [0, 1]])
    res = plan_lacam(grid, starts, goals, objective="makespan", time_limit_s=UNREACHED_S)
    plain = plan_lacam(
        grid, starts, goals, objective="makespan", time_limit_s=UNREACHED_S, refine=False
    )
    assert res.info["optimal"] and res.makespan == plain.makespan
    assert validate_solution(grid, starts, goals, res.paths).ok
