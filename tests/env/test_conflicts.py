"""Exact transitions of the conflict rules, on the pure functions and through the env."""

from __future__ import annotations

import numpy as np
import torch
from env_helpers import DOWN, LEFT, RIGHT, STAY, UP, ascii_env, positions, step

from panama.env.conflicts import path_conflict, resolve_moves, visible_pairs

OPEN = """
....
....
....
"""


def run(free_text: str, pos, actions, rank):
    """Call resolve_moves for one env; returns new (row, col) list and blocked list."""
    rows = [r for r in free_text.strip().splitlines()]
    _h, w = len(rows), len(rows[0])
    free = torch.tensor([[ch == "." for ch in "".join(rows)]])
    cell = torch.tensor([[r * w + c for r, c in pos]])
    new, blocked = resolve_moves(cell, torch.tensor([actions]), torch.tensor([rank]), free, w)
    return [divmod(int(c), w) for c in new[0]], blocked[0].tolist()


def test_bumps_into_edge_and_obstacle_stay():
    new, blocked = run("..#\n...", [(0, 0), (0, 1)], [UP, RIGHT], [0, 1])
    assert new == [(0, 0), (0, 1)]
    assert blocked == [True, True]


def test_stay_is_not_a_collision():
    new, blocked = run(OPEN, [(0, 0)], [STAY], [0])
    assert new == [(0, 0)] and blocked == [False]


def test_head_on_swap_both_stay():
    new, blocked = run(OPEN, [(0, 0), (0, 1)], [RIGHT, LEFT], [0, 1])
    assert new == [(0, 0), (0, 1)]
    assert blocked == [True, True]


def test_vertex_conflict_higher_priority_moves():
    # both head for (0, 1); agent 1 has the higher priority (rank 0)
    new, blocked = run(OPEN, [(0, 0), (0, 2)], [RIGHT, LEFT], [1, 0])
    assert new == [(0, 0), (0, 1)]
    assert blocked == [True, False]
    new, blocked = run(OPEN, [(0, 0), (0, 2)], [RIGHT, LEFT], [0, 1])
    assert new == [(0, 1), (0, 2)]
    assert blocked == [False, True]


def test_staying_agent_holds_its_cell_against_higher_priority():
    new, blocked = run(OPEN, [(0, 0), (0, 1)], [RIGHT, STAY], [0, 1])
    assert new == [(0, 0), (0, 1)] and blocked == [True, False]


def test_following_is_allowed():
    new, blocked = run(OPEN, [(0, 0), (0, 1), (0, 2)], [RIGHT, RIGHT, RIGHT], [2, 1, 0])
    assert new == [(0, 1), (0, 2), (0, 3)]
    assert blocked == [False, False, False]


def test_three_agent_chain_cascades_when_the_head_is_blocked():
    # head (0, 3) bumps into the map edge; the two followers must stay too
    new, blocked = run(OPEN, [(0, 1), (0, 2), (0, 3)], [RIGHT, RIGHT, RIGHT], [0, 1, 2])
    assert new == [(0, 1), (0, 2), (0, 3)]
    assert blocked == [True, True, True]


def test_chain_cascades_from_a_lost_vertex_conflict():
    # agent 2 loses (0, 3) to agent 3 (higher priority), then agents 1 and 0 behind it stay
    new, blocked = run(OPEN, [(0, 0), (0, 1), (0, 2), (1, 3)], [RIGHT, RIGHT, RIGHT, UP],
                       [1, 2, 3, 0])
    assert new == [(0, 0), (0, 1), (0, 2), (0, 3)]
    assert blocked == [True, True, True, False]


def test_rotation_of_four_agents_in_a_2x2_cycle_all_move():
    pos = [(0, 0), (0, 1), (1, 1), (1, 0)]
    new, blocked = run(OPEN, pos, [RIGHT, DOWN, LEFT, UP], [0, 1, 2, 3])
    assert new == [(0, 1), (1, 1), (1, 0), (0, 0)]
    assert blocked == [False] * 4


def test_rotation_blocked_by_an_outsider_stops_the_whole_cycle():
    # agent 4 (rank 0) takes (0, 1) from the cycle member heading there; the cycle breaks
    pos = [(0, 0), (0, 1), (1, 1), (1, 0), (0, 2)]
    new, blocked = run(OPEN, pos, [RIGHT, DOWN, LEFT, UP, LEFT], [1, 2, 3, 4, 0])
    assert new[4] == (0, 2)  # (0, 1) is occupied by agent 1, who cannot leave ...
    assert new[:4] == pos[:4]  # ... because the cycle is broken: nobody moves
    assert blocked == [True] * 5


def test_vacated_cell_taken_by_winner_only():
    # agent 0 leaves (1, 1); agents 1 and 2 both want it, rank decides
    new, blocked = run(OPEN, [(1, 1), (0, 1), (1, 0)], [RIGHT, DOWN, RIGHT], [2, 1, 0])
    assert new == [(1, 2), (0, 1), (1, 1)]
    assert blocked == [False, True, False]


def test_batch_envs_are_independent():
    free = torch.ones(2, 12, dtype=torch.bool)
    cell = torch.tensor([[0, 1], [0, 2]])
    act = torch.tensor([[RIGHT, LEFT], [RIGHT, LEFT]])
    rank = torch.tensor([[0, 1], [1, 0]])
    new, blocked = resolve_moves(cell, act, rank, free, 4)
    assert new.tolist() == [[0, 1], [0, 1]]  # swap in env 0; vertex conflict in env 1
    assert blocked.tolist() == [[True, True], [True, False]]


# ----------------------------------------------------------------------- through the env
def test_env_swap_and_priority_from_distances():
    # agent 0 at (0,0)->goal (0,3): d=3; agent 1 at (0,2)->goal (0,1)... both want (0,1)
    env = ascii_env("....", starts=[(0, 0), (0, 2)], goals=[(0, 3), (0, 1)])
    assert env.state.rank[0].tolist() == [1, 0]  # agent 1 is closer (d=1)
    step(env, [RIGHT, LEFT])
    assert positions(env) == [(0, 0), (0, 1)]


def test_env_goal_camping_agent_is_demoted():
    # agent 0 stands on its goal (distance 0) and steps up; agent 1 (distance 2) wants the same
    # cell. Without the demotion agent 0 would win; with it agent 1 has the higher priority.
    env = ascii_env("...\n...", starts=[(1, 1), (0, 0)], goals=[(1, 1), (0, 2)],
                    tiebreak=[0, 1])
    assert env.state.rank[0].tolist() == [1, 0]
    nxt = step(env, [UP, RIGHT])
    assert positions(env) == [(1, 1), (0, 1)]
    assert nxt["agents", "info", "collided"].tolist() == [True, False]


def test_env_agents_on_goal_ordered_by_tiebreak_and_following_off_goal():
    env = ascii_env("...", starts=[(0, 0), (0, 1)], goals=[(0, 2), (0, 1)], tiebreak=[1, 0])
    # agent 1 is on its goal: lowest although it wins ties
    assert env.state.rank[0].tolist() == [0, 1]
    step(env, [RIGHT, RIGHT])  # agent 1 steps off its goal, agent 0 follows into it
    assert positions(env) == [(0, 1), (0, 2)]
    # now both are at distance 1 from their goals: the tie-break favours agent 1
    assert env.state.rank[0].tolist() == [1, 0]


def test_env_invariants_after_many_random_steps():
    env = ascii_env("....\n.#..\n....", starts=[(0, 0), (0, 3), (2, 0), (2, 3), (1, 2)],
                    goals=[(2, 3), (2, 0), (0, 3), (0, 0), (0, 1)])
    rng = np.random.default_rng(0)
    for _ in range(200):
        step(env, rng.integers(0, 5, size=5))
        cells = env.state.cell[0].tolist()
        assert len(set(cells)) == 5
        assert all(env.state.free[0, c] for c in cells)


def test_path_conflict_pairwise_and_by_rank_on_a_hand_built_row():
    # one row of 5 cells; agents at 0, 1, 4 with ranks 0, 1, 2 (agent 0 first)
    cell, rank = torch.tensor([[0, 1, 4]]), torch.tensor([[0, 1, 2]])
    plan = torch.tensor([[[1, 2], [2, 3], [3, 2]]])  # (1, 3, m=2) communicated cells
    new_cell = torch.tensor([[1, 2, 3]])
    # agent 0 ends on its own path only; agent 1 on agent 0's; agent 2 on agent 1's
    assert path_conflict(cell, new_cell, plan, rank, 5, 4).tolist() == [[False, True, True]]
    # at range 1 agent 2 (cell 4) hears nobody; agent 1 still hears agent 0 next to it
    assert visible_pairs(cell, rank, 5, 1)[0, 2].tolist() == [False, False, False]
    assert path_conflict(cell, new_cell, plan, rank, 5, 1).tolist() == [[False, True, False]]
    # the same rule from the smallest rank covering each new cell (cells 1, 2, 3: 0, 0, 1)
    heard = torch.tensor([[0.0, 0.0, 1.0]])
    assert path_conflict(cell, new_cell, plan, rank, 5, 4, heard).tolist() == [[False, True, True]]
