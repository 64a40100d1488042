"""CS-PIBT's joint move: hand-built cases with exact next cells, and its invariants."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from panama.mapf.cs_pibt import cs_pibt_step, initial_priority, update_priority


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
