"""CS-PIBT's joint move: hand-built cases with exact next cells, its invariants, the published
algorithm as a reference, the swap technique, and "greedy + CS-PIBT = PIBT"."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from panama.mapf.checker import validate_solution
from panama.mapf.cs_pibt import (
    check_ranking,
    cs_pibt_grid,
    cs_pibt_step,
    initial_priority,
    update_priority,
)
from panama.mapf.pibt import Workspace, plan_pibt, prepare
from panama.mapf.pibt_kernels import (
    init_agent_priorities,
    set_new_config,
    step_agent_priorities,
)
from panama.maps import GridMap, largest_component, parse_ascii, sample_instance


def _step(cell, ranked, order, cells):
    return cs_pibt_step(np.array(cell), np.array(ranked), np.array(order), cells).tolist()


def test_head_on_without_room_both_stay():
    # 1x2 corridor: agent 0 at cell 0 wants 1, agent 1 at cell 1 wants 0.
    assert _step([0, 1], [[1, 0], [0, 1]], [0, 1], 2) == [0, 1]


def test_a_chain_follows_its_leader():
    # 1x4 corridor, three agents all heading right: following is allowed.
    assert _step([0, 1, 2], [[1, 0], [2, 1], [3, 2]], [0, 1, 2], 4) == [1, 2, 3]


def test_pushed_agent_steps_into_the_side_pocket():
    # cells 0 1 2 on a row, pocket 4 below cell 1. Agent 0 (high priority) at 0 wants 1;
    # agent 1 at 1 wants 0 first (its parent's cell: forbidden), then the pocket.
    ranked = [[1, 0, 0], [0, 4, 1]]
    assert _step([0, 1], ranked, [0, 1], 6) == [1, 4]
    # with agent 1 first, it takes its own first choice only if agent 0 can make room: it can't
    # (agent 0's only other candidate is staying), so agent 1 settles for the pocket.
    assert _step([0, 1], ranked, [1, 0], 6) == [0, 4]


def test_a_rotation_of_four_moves_together():
    # 2x2 block, cells 0 1 / 2 3, everyone turns clockwise: 0->1->3->2->0.
    ranked = [[1, 0], [3, 1], [0, 2], [2, 3]]
    assert _step([0, 1, 2, 3], ranked, [0, 1, 2, 3], 4) == [1, 3, 0, 2]


def test_priority_rules():
    d = np.array([[3, 0, 5]])
    p0 = initial_priority(d, 9, np.array([[0, 1, 2]]))
    assert (np.argsort(-p0[0]) == [2, 0, 1]).all() and (p0 < 1).all()
    p1 = update_priority(p0, d == 0)
    np.testing.assert_allclose(p1, [[p0[0, 0] + 1, p0[0, 1], p0[0, 2] + 1]])


@st.composite
def _instances(draw):
    h, w = draw(st.integers(1, 4)), draw(st.integers(2, 5))
    n = draw(st.integers(1, min(6, h * w)))
    cells = draw(st.permutations(range(h * w)))[:n]
    ranked = []
    for c in cells:
        r, col = divmod(c, w)
        nbrs = [c] + [nr * w + nc for nr, nc in ((r - 1, col), (r + 1, col), (r, col - 1),
                                                  (r, col + 1)) if 0 <= nr < h and 0 <= nc < w]
        nbrs += [c] * (5 - len(nbrs))  # pad like bumped moves do
        ranked.append(draw(st.permutations(nbrs)))
    order = draw(st.permutations(range(n)))
    return h * w, cells, ranked, order


@settings(max_examples=300, deadline=None)
@given(_instances())
def test_joint_move_is_conflict_free_and_follows_preferences(inst):
    num_cells, cells, ranked, order = inst
    nxt = _step(cells, ranked, order, num_cells)
    assert len(set(nxt)) == len(nxt), "vertex conflict"
    for i in range(len(cells)):
        assert nxt[i] in ranked[i] or nxt[i] == cells[i]
        for j in range(len(cells)):
            assert not (i != j and nxt[i] == cells[j] and nxt[j] == cells[i]), "swap"
    top = order[0]
    first = ranked[top][0]
    if first not in cells:  # an empty cell: the highest-priority agent always gets it
        assert nxt[top] == first


def _reference_cs_pibt(cell, ranked, order):
    """The published CS-PIBT written recursively, as in the paper's pseudocode."""
    nxt: dict[int, int] = {}
    reserved: dict[int, int] = {}
    at = {c: i for i, c in enumerate(cell)}

    def pibt(i, parent):
        for v in ranked[i]:
            if v in reserved or (parent is not None and v == cell[parent]):
                continue
            reserved[v], nxt[i] = i, v
            j = at.get(v)
            if j is None or j == i or j in nxt or pibt(j, i):
                return True
        nxt[i], reserved[cell[i]] = cell[i], i  # no candidate left: stay
        return False

    for i in order:
        if i not in nxt:
            pibt(i, None)
    return [nxt[i] for i in range(len(cell))]


def _neighbours(free, w, c):
    r, col = divmod(c, w)
    h = len(free) // w
    out = [nr * w + nc for nr, nc in ((r - 1, col), (r + 1, col), (r, col - 1), (r, col + 1))
           if 0 <= nr < h and 0 <= nc < w and free[nr * w + nc]]
    return out


@st.composite
def _map_instances(draw):
    """A small map with walls, agents on free cells, a random ranking of each agent's own cell
    and free neighbours, padded with the own cell as moves into walls are."""
    h, w = draw(st.integers(1, 5)), draw(st.integers(2, 5))
    free = draw(st.lists(st.booleans(), min_size=h * w, max_size=h * w))
    cells_free = [c for c in range(h * w) if free[c]]
    if not cells_free:
        free[0], cells_free = True, [0]
    n = draw(st.integers(1, min(7, len(cells_free))))
    cells = draw(st.permutations(cells_free))[:n]
    ranked = []
    for c in cells:
        opts = [c, *_neighbours(free, w, c)]
        ranked.append(draw(st.permutations(opts)) + [c] * (5 - len(opts)))
    order = draw(st.permutations(range(n)))
    return h, w, np.array(free), cells, ranked, order


@settings(max_examples=300, deadline=None)
@given(_map_instances())
def test_the_shared_kernel_is_the_published_cs_pibt(inst):
    h, w, free, cells, ranked, order = inst
    expected = _reference_cs_pibt(cells, ranked, order)
    assert _step(cells, ranked, order, h * w) == expected
    prio = np.zeros(len(cells))
    prio[np.array(order)] = -np.arange(len(cells))  # the same order, highest first
    nxt = cs_pibt_grid(np.array([cells]), np.array([ranked]), prio[None], free[None], w)
    assert nxt[0].tolist() == expected


def test_the_ranking_is_checked_before_the_kernel():
    free = np.ones((1, 6), dtype=bool)  # 2 x 3 open
    free[0, 4] = False
    ok = [[[0, 1, 3, 0, 0]]]
    check_ranking(np.array([[0]]), np.array(ok), free, 3)
    for bad, why in (([[[2, 0, 0, 0, 0]]], "not the agent's"),  # two cells away
                     ([[[-1, 0, 0, 0, 0]]], "not the agent's"),  # outside the map
                     ([[[6, 0, 0, 0, 0]]], "not the agent's")):
        with pytest.raises(ValueError, match=why):
            cs_pibt_grid(np.array([[0]]), np.array(bad), np.zeros((1, 1)), free, 3)
    with pytest.raises(ValueError, match="agent 0: candidate 4"):  # a wall
        cs_pibt_grid(np.array([[1]]), np.array([[[4, 1, 1, 1, 1]]]), np.zeros((1, 1)), free, 3)
    with pytest.raises(ValueError, match="agent 0: candidate 3"):  # 2 -> 3 wraps a row
        cs_pibt_grid(np.array([[2]]), np.array([[[3, 2, 2, 2, 2]]]), np.zeros((1, 1)), free, 3)
    with pytest.raises(ValueError, match="needs goal and dist"):
        cs_pibt_grid(np.array([[0]]), np.array(ok), np.zeros((1, 1)), free, 3, swap=True)


POCKET = parse_ascii("""
#.###
.....
""")  # cells: 1 above 6; 5 6 7 8 9 along the bottom row


def _distance_ranking(problem, free, cell):
    """Each agent's own cell and free neighbours by distance to its goal (ties by cell)."""
    w = problem.width
    ranked = []
    for i, c in enumerate(cell):
        opts = sorted([c, *_neighbours(free, w, int(c))], key=lambda u: (problem.dist[i, u], u))
        ranked.append(opts + [int(c)] * (5 - len(opts)))
    return np.array(ranked)


def _grid_step(problem, free, cell, ranked, order, swap):
    prio = np.zeros(len(cell))
    prio[np.array(order)] = -np.arange(len(cell))
    dist = np.where(problem.dist > free.size, free.size + 1, problem.dist)
    return cs_pibt_grid(np.array([cell]), ranked[None], prio[None], free[None], problem.width,
                        problem.goal[None], dist[None], swap)[0].tolist()


def test_swap_lets_two_agents_pass_head_on_in_a_corridor():
    # agent 0 at 7 heads for 9, agent 1 at 8 heads for 5, facing each other; 6 branches to the
    # pocket 1 and the end 5. Agent 0 goes first.
    problem = prepare(POCKET, [[1, 2], [1, 3]], [[1, 4], [1, 0]])
    free = ~POCKET.blocked.reshape(-1)
    cell = [7, 8]
    ranked = _distance_ranking(problem, free, cell)
    assert ranked[:, :3].tolist() == [[8, 7, 6], [7, 8, 9]]
    # published: agent 0 pushes agent 1 back into the dead end 9, where they block each other
    assert _grid_step(problem, free, cell, ranked, [0, 1], swap=False) == [8, 9]
    # swap: the pass is required (9 is a dead end) and possible (6 branches): agent 0 steps
    # back to 6 and pulls agent 1 into 7, behind it, towards the branch
    assert _grid_step(problem, free, cell, ranked, [0, 1], swap=True) == [6, 7]
    # agent 1 first: the corridor behind it leads to the branch, no swap is needed
    assert _grid_step(problem, free, cell, ranked, [1, 0], swap=True) == [6, 7]
    assert _grid_step(problem, free, cell, ranked, [1, 0], swap=False) == [6, 7]


def _pibt_rankings(problem, free, ws, cell, before):
    """PIBT's candidate orders of one step: what it sorted (un-reversed where it emulated a
    swap); an agent it never sorted (pulled by a swap) gets its distance ranking."""
    cand, aws = ws.cand, ws.aws
    ranked = _distance_ranking(problem, free, cell)
    for i in range(len(cell)):
        c = aws[0, i]
        if before[i]:  # not prepared this step
            continue
        row = cand[i, :c].tolist()
        if aws[2, i] != -1:
            row = row[::-1]
        ranked[i] = row + [int(cell[i])] * (5 - c)
    return ranked


HAND_BUILT = {
    "pocket swap": (POCKET, [[1, 0], [1, 4]], [[1, 4], [1, 0]]),
    "corridor pass": (POCKET, [[1, 2], [1, 3], [0, 1]], [[1, 4], [1, 0], [1, 1]]),
    "plus crossing": (parse_ascii("#.#\n...\n#.#"), [[1, 0], [1, 1], [0, 1]],
                      [[1, 2], [1, 1], [2, 1]]),
    "room of six": (GridMap(np.zeros((4, 4), dtype=bool)),
                    [[0, 0], [0, 3], [3, 0], [3, 3], [1, 1], [2, 2]],
                    [[3, 3], [3, 0], [0, 3], [0, 0], [2, 2], [1, 1]]),
    "two rows": (parse_ascii(".....\n.#.#."), [[0, 0], [0, 4], [1, 2], [0, 2]],
                 [[0, 4], [0, 0], [0, 2], [1, 0]]),
}


def _cells(configs, grid):
    """(T+1, N) flat cells -> (T+1, N, 2) int64 (row, col)."""
    w = grid.shape[1]
    return np.stack([configs // w, configs % w], axis=-1).astype(np.int64)


def _identity_episode(grid, starts, goals, seed, swap, steps=40):
    """Run PIBT(+swap) step by step; at every step the CS-PIBT kernel, given PIBT's own
    candidate orders and priorities, must make PIBT's move. Returns the configurations."""
    problem = prepare(grid, starts, goals)
    free = ~grid.blocked.reshape(-1) if isinstance(grid, GridMap) else ~grid.reshape(-1)
    ws = Workspace(free.size, problem.num_agents, seed)
    prio = init_agent_priorities(problem.start, problem.dist, free.size)
    configs = [problem.start.copy()]
    for _ in range(steps):
        cell = configs[-1]
        if (cell == problem.goal).all():
            break
        order = np.argsort(-prio, kind="mergesort")
        ws.aws[0] = 0
        q_to = np.full(len(cell), -1, dtype=np.int32)
        assert set_new_config(cell, q_to, order, problem.kernel_args, ws.arrays, swap)
        ranked = _pibt_rankings(problem, free, ws, cell, ws.aws[0] == 0)
        assert _grid_step(problem, free, cell.tolist(), ranked, order.tolist(), swap) == \
            q_to.tolist()
        configs.append(q_to)
        prio = step_agent_priorities(q_to, prio, problem.dist)
    return np.array(configs)


@pytest.mark.parametrize("swap", [False, True])
@pytest.mark.parametrize("name", list(HAND_BUILT))
def test_greedy_by_distance_plus_cs_pibt_is_pibt(name, swap):
    grid, starts, goals = HAND_BUILT[name]
    for seed in range(3):
        configs = _identity_episode(grid, starts, goals, seed, swap)
        planned = plan_pibt(grid, starts, goals, seed=seed, max_steps=40, swap=swap)
        np.testing.assert_array_equal(_cells(configs, grid), planned.paths)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), swap=st.booleans())
def test_greedy_by_distance_plus_cs_pibt_is_pibt_on_random_maps(seed, swap):
    grid, starts, goals = _random_instance(seed)
    _identity_episode(grid, starts, goals, seed, swap, steps=30)


def _random_instance(seed):
    rng = np.random.default_rng(seed)
    h, w = (int(x) for x in rng.integers(2, 8, size=2))
    grid = GridMap(rng.random((h, w)) < rng.uniform(0.0, 0.35))
    cells = int(largest_component(grid).sum())
    if cells == 0:
        grid, cells = GridMap(np.zeros((h, w), dtype=bool)), h * w
    n = int(rng.integers(1, min(10, cells) + 1))
    starts, goals = sample_instance(grid, n, rng, swap_fraction=float(rng.uniform()))
    return grid, starts, goals


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), swap=st.booleans(), greedy=st.floats(0.0, 1.0))
def test_whole_episodes_with_random_rankings_never_break_the_rules(seed, swap, greedy):
    # each step each agent ranks by distance with probability `greedy` (ties at random), else
    # at random: the swap technique fires on the first and the kernel meets arbitrary orders
    grid, starts, goals = _random_instance(seed)
    rng = np.random.default_rng(seed + 1)
    problem = prepare(grid, starts, goals)
    free = ~grid.blocked.reshape(-1)
    dist = np.where(problem.dist > free.size, free.size + 1, problem.dist)
    n = problem.num_agents
    cell = problem.start.astype(np.int64)
    prio = initial_priority(dist[np.arange(n), cell], free.size, np.arange(n))
    configs = [cell]
    for _ in range(40):
        ranked = []
        for i, c in enumerate(cell.tolist()):
            opts = [c, *_neighbours(free, problem.width, c)]
            keys = rng.random(len(opts)) + (dist[i, opts] if rng.random() < greedy else 0)
            ranked.append([opts[k] for k in np.argsort(keys)] + [c] * (5 - len(opts)))
        ranked_arr = np.array(ranked)
        cell = cs_pibt_grid(cell[None], ranked_arr[None], prio[None], free[None], problem.width,
                            problem.goal[None], dist[None], swap)[0]
        for i in range(n):
            assert cell[i] in ranked_arr[i]
        configs.append(cell)
        prio = update_priority(prio, cell == problem.goal)
    paths = _cells(np.array(configs), grid)
    report = validate_solution(grid, starts, goals, paths)
    assert {v.kind for v in report.violations} <= {"goal"}, report.errors
