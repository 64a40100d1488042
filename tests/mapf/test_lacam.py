"""LaCAM*: optimal on tiny instances (by brute force), valid everywhere, solves MovingAI instances.

What a search finds never depends on the machine's speed here: searches that must prove
optimality get a limit they never reach (they end when the space is exhausted), MovingAI
instances a ``refine_steps`` budget, and clock-limited runs are checked only for what holds at
any speed. How fast the first solution comes is measured by ``benchmarks/bench_planners.py``.
"""

import heapq
import itertools
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from panama.mapf.checker import makespan, sum_of_costs, sum_of_loss, validate_solution
from panama.mapf.independent import plan_independent
from panama.mapf.lacam import plan_lacam, plan_lacam_net, warmup
from panama.maps import (
    GridMap,
    largest_component,
    load_map,
    load_scenario,
    parse_ascii,
    sample_instance,
)

POCKET = parse_ascii("""
#.###
.....
""")
SWAP_STARTS, SWAP_GOALS = np.array([[1, 0], [1, 4]]), np.array([[1, 4], [1, 0]])


UNREACHED_S = 300.0  # a time limit the tiny searches never reach: they end by exhausting the space


@pytest.fixture(scope="module", autouse=True)
def _compiled():
    warmup()


def brute_force(grid: GridMap, starts, goals, objective: str) -> int | None:
    """Dijkstra over joint configurations (tiny instances only); None if infeasible."""
    free = ~grid.blocked
    h, w = free.shape

    def moves(cell):
        r, c = cell
        out = [cell]
        for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
            if 0 <= r + dr < h and 0 <= c + dc < w and free[r + dr, c + dc]:
                out.append((r + dr, c + dc))
        return out

    start = tuple(map(tuple, np.asarray(starts).tolist()))
    goal = tuple(map(tuple, np.asarray(goals).tolist()))
    best = {start: 0}
    heap = [(0, start)]
    while heap:
        g, conf = heapq.heappop(heap)
        if conf == goal:
            return g
        if g > best[conf]:
            continue
        for nxt in itertools.product(*(moves(c) for c in conf)):
            if len(set(nxt)) < len(nxt):
                continue
            if any(
                nxt[i] == conf[j] and nxt[j] == conf[i] and conf[i] != nxt[i]
                for i in range(len(conf))
                for j in range(i + 1, len(conf))
            ):
                continue
            if objective == "makespan":
                cost = 1
            else:
                cost = sum(not (a == q == b) for a, b, q in zip(conf, nxt, goal, strict=True))
            if g + cost < best.get(nxt, 1 << 30):
                best[nxt] = g + cost
                heapq.heappush(heap, (g + cost, nxt))
    return None


def tiny_instance(seed: int):
    rng = np.random.default_rng(seed)
    h, w = int(rng.integers(2, 4)), int(rng.integers(2, 5))
    grid = GridMap(rng.random((h, w)) < 0.25)
    cells = int(largest_component(grid).sum())
    if cells < 2:
        grid, cells = GridMap(np.zeros((h, w), dtype=bool)), h * w
    n = int(rng.integers(1, min(3, cells - 1) + 1))
    starts, goals = sample_instance(grid, n, rng, swap_fraction=float(rng.uniform()))
    return grid, starts, goals


def test_pocket_swap_is_solved_optimally():
    res = plan_lacam(POCKET, SWAP_STARTS, SWAP_GOALS, time_limit_s=UNREACHED_S, objective="soc")
    assert res.solved and res.info["optimal"] and res.info["objective"] == "sum_of_loss"
    assert validate_solution(POCKET, SWAP_STARTS, SWAP_GOALS, res.paths).ok
    assert res.info["cost"] == 11 == sum_of_costs(res.paths, SWAP_GOALS)
    assert makespan(res.paths, SWAP_GOALS) == 7
    assert res.first_solution_s is not None and res.first_solution_s <= res.wall_s


def test_makespan_objective():
    grid = parse_ascii("""
        #.#
        ...
        ...
    """)
    starts, goals = np.array([[1, 0], [1, 2], [2, 1]]), np.array([[1, 2], [1, 0], [0, 1]])
    optimum = brute_force(grid, starts, goals, "makespan")
    res = plan_lacam(grid, starts, goals, objective="makespan", time_limit_s=UNREACHED_S)
    assert res.solved and res.info["optimal"] and res.makespan == res.info["cost"] == optimum
    assert validate_solution(grid, starts, goals, res.paths).ok


def test_infeasible_instance_is_proven_infeasible():
    grid = parse_ascii("...")  # two agents cannot pass each other in a dead-end corridor
    res = plan_lacam(grid, [[0, 0], [0, 2]], [[0, 2], [0, 0]], time_limit_s=UNREACHED_S)
    assert not res.solved and res.info["reason"] == "proven infeasible"
    assert res.paths.shape == (1, 2, 2)


def test_first_solution_only_and_max_steps():
    res = plan_lacam(POCKET, SWAP_STARTS, SWAP_GOALS, anytime=False, time_limit_s=10.0)
    assert res.solved and not res.info["optimal"] and res.info["cost"] == res.info["first_cost"]
    capped = plan_lacam(POCKET, SWAP_STARTS, SWAP_GOALS, time_limit_s=10.0, max_steps=5)
    assert not capped.solved and "exceeds max_steps" in capped.info["reason"]


def test_time_limit_is_honoured():
    # The clock is the point here, so only its bound is asserted, with room for a busy machine
    # (the limit is checked between slices of work); what is found in 0.4 s depends on the speed.
    grid = GridMap(np.random.default_rng(1).random((24, 24)) < 0.2)
    starts, goals = sample_instance(grid, 60, np.random.default_rng(2))
    t0 = time.perf_counter()
    res = plan_lacam(grid, starts, goals, time_limit_s=0.4, seed=0)
    elapsed = time.perf_counter() - t0
    assert res.wall_s <= elapsed < 0.4 + 5.0
    if res.solved:
        assert validate_solution(grid, starts, goals, res.paths).ok
        assert res.info["cost"] <= res.info["first_cost"]  # the anytime phase never gets worse
    else:
        assert res.info["reason"] == "time limit"


def test_node_limit():
    grid = GridMap(np.zeros((6, 6), dtype=bool))
    starts, goals = sample_instance(grid, 12, np.random.default_rng(0))
    res = plan_lacam(grid, starts, goals, time_limit_s=10.0, max_nodes=3)
    assert not res.solved and res.info["reason"] == "node limit" and res.expanded == 3


def test_network_aware_variant_keeps_the_optimum():
    sinr = np.random.default_rng(0).random(POCKET.shape)
    res = plan_lacam_net(POCKET, SWAP_STARTS, SWAP_GOALS, sinr=sinr, time_limit_s=UNREACHED_S)
    assert res.solved and res.info["optimal"] and res.info["cost"] == 11
    assert res.info["planner"] == "lacam_net"


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), objective=st.sampled_from(["sum_of_loss", "makespan"]))
def test_tiny_random_instances_match_brute_force(seed, objective):
    grid, starts, goals = tiny_instance(seed)
    optimum = brute_force(grid, starts, goals, objective)
    res = plan_lacam(grid, starts, goals, time_limit_s=UNREACHED_S, seed=seed, objective=objective)
    if optimum is None:
        assert not res.solved and res.info["reason"] == "proven infeasible"
        return
    assert res.solved and res.info["optimal"], res.info
    assert validate_solution(grid, starts, goals, res.paths).ok
    achieved = res.makespan if objective == "makespan" else sum_of_loss(res.paths, goals)
    assert achieved == res.info["cost"] == optimum


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1))
def test_random_instances_give_valid_solutions(seed):
    rng = np.random.default_rng(seed)
    h, w = rng.integers(3, 9, size=2)
    grid = GridMap(rng.random((h, w)) < 0.2)
    cells = int(largest_component(grid).sum())
    n = int(rng.integers(1, max(2, min(10, cells // 2)) + 1))
    if cells < n:
        return
    starts, goals = sample_instance(grid, n, rng, swap_fraction=float(rng.uniform()))
    res = plan_lacam(grid, starts, goals, time_limit_s=0.15, seed=seed)
    report = validate_solution(grid, starts, goals, res.paths)
    if res.solved:
        assert report.ok, report.errors
        lower = plan_independent(grid, starts, goals).info["lower_bound_soc"]
        assert sum_of_loss(res.paths, goals) >= lower
    else:
        assert res.paths.shape[0] == 1 and {v.kind for v in report.violations} <= {"goal"}


@pytest.mark.parametrize(
    ("scen", "map_name", "n"),
    [
        ("random-32-32-10-random-1.scen", "random-32-32-10", 64),
        ("even/warehouse-10-20-10-2-1-even-1.scen", "warehouse-10-20-10-2-1", 64),
    ],
)
def test_movingai_instance(movingai_dir, scen, map_name, n):
    grid = load_map(movingai_dir / "maps" / f"{map_name}.map")
    inst = load_scenario(movingai_dir / "scen" / scen).first(n)
    res = plan_lacam(grid, inst.starts, inst.goals, time_limit_s=UNREACHED_S, refine_steps=20)
    assert res.solved and res.info["refine_steps"] == 20
    assert validate_solution(grid, inst.starts, inst.goals, res.paths).ok
    bound = plan_independent(grid, inst.starts, inst.goals).info
    assert res.makespan >= bound["lower_bound_makespan"]
    assert sum_of_costs(res.paths, inst.goals) >= bound["lower_bound_soc"]


@pytest.mark.slow
@pytest.mark.parametrize("n", [8, 16, 32, 64, 128, 256])
@pytest.mark.parametrize(
    "scen",
    [
        "random-32-32-10-random-1.scen",
        "even/warehouse-10-20-10-2-1-even-1.scen",
        "even/warehouse-10-20-10-2-1-even-2.scen",
        "even/warehouse-10-20-10-2-1-even-3.scen",
    ],
)
def test_required_instances_within_30s(movingai_dir, scen, n):
    inst = load_scenario(movingai_dir / "scen" / scen).first(n)
    grid = load_map(movingai_dir / "maps" / inst.map_name)
    res = plan_lacam(grid, inst.starts, inst.goals, time_limit_s=30.0, seed=0, anytime=False)
    assert res.solved and res.first_solution_s < 30.0
    assert validate_solution(grid, inst.starts, inst.goals, res.paths).ok


def test_a_refine_step_budget_gives_the_same_plan_at_any_speed() -> None:
    """``refine_steps`` replaces the clock after the first solution: two runs, one with a
    generous and one with a tight time limit, return the same plan and step count."""
    blocked = np.zeros((6, 6), dtype=bool)
    starts = np.array([[0, 0], [0, 5], [5, 0], [5, 5], [2, 2], [3, 3]])
    goals = starts[[3, 2, 1, 0, 5, 4]]
    a = plan_lacam(blocked, starts, goals, time_limit_s=30.0, refine_steps=50, seed=1)
    b = plan_lacam(blocked, starts, goals, time_limit_s=5.0, refine_steps=50, seed=1)
    assert a.solved and b.solved
    np.testing.assert_array_equal(a.paths, b.paths)
    assert a.info["refine_steps"] == b.info["refine_steps"] == 50
    with pytest.raises(ValueError, match="refine_steps needs anytime=True"):
        plan_lacam(blocked, starts, goals, anytime=False, refine_steps=5)
