"""CS-PIBT shield around a Q-value policy: it clears a blockage a greedy policy never clears."""

from __future__ import annotations

import sys
from pathlib import Path

import torch

from panama.env import keys
from panama.models.policy import ACTION_VALUE
from panama.models.shield import CSPIBTShield

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "env"))
from env_helpers import ascii_env, positions

CORRIDOR = """
.....
##.##
"""  # a row of five cells with one side pocket below the middle


class TowardPlan:
    """Q = 1 for the action toward the first planned cell (offsets scaled by 1/side), 0 for the others (ties: stay first)."""

    def __init__(self, side: int) -> None:
        self.side = side

    def __call__(self, td):
        off = torch.round(td.get(keys.VECTOR)[..., 3:5] * self.side).long()  # (*B, N, 2)
        best = torch.zeros(off.shape[:-1], dtype=torch.int64)
        best[off[..., 0] == -1], best[off[..., 0] == 1] = 1, 2
        best[off[..., 1] == -1], best[off[..., 1] == 1] = 3, 4
        q = torch.nn.functional.one_hot(best, 5).float()
        td.set(ACTION_VALUE, q)
        td.set(keys.ACTION, best)
        return td


STARTS, GOALS = [[0, 0], [0, 2]], [[0, 4], [0, 2]]  # agent 1 rests on its goal, in the way


def _run(env, policy, steps):
    td = env.set_state(STARTS, GOALS, tiebreak=[[0, 1]])
    for t in range(steps):
        td = env.step(policy(td))
        if bool(td.get(("next", keys.TERMINATED)).all()):
            return t + 1
        td = td.get("next")
    return None


def test_greedy_blocks_forever_and_the_shield_pushes_the_sitter_aside():
    raw = ascii_env(CORRIDOR, STARTS, GOALS, batch_size=[1], max_steps=40)
    assert _run(raw, TowardPlan(5), 30) is None  # agent 1 holds its goal, agent 0 waits
    env = ascii_env(CORRIDOR, STARTS, GOALS, batch_size=[1], max_steps=40)
    shielded = CSPIBTShield(TowardPlan(5), env)
    # t1: 0 -> (0,1). t2: 0 pushes 1 into the pocket (1,2) and takes (0,2). t3: 0 -> (0,3),
    # 1 follows it back onto its goal. t4: 0 reaches (0,4): done.
    assert _run(env, shielded, 30) == 4
    assert positions(env) == [(0, 4), (0, 2)]
    assert int(env.state.collisions.sum()) == 0  # its moves never need the env's conflict rule


class StayFirst:
    """Q ranks stay first, then up, down, left, right: a learned ranking that never progresses."""

    def __call__(self, td):
        n = td.get(keys.VECTOR).shape[-2]
        q = torch.tensor([1.0, 0.5, 0.4, 0.3, 0.2]).expand(1, n, 5).clone()
        td.set(ACTION_VALUE, q)
        td.set(keys.ACTION, torch.zeros(1, n, dtype=torch.int64))
        return td


LINE = """
......
"""


def _lone_agent(shield_steps: int, steps: int):
    env = ascii_env(LINE, [[0, 0]], [[0, 5]], batch_size=[1], max_steps=40)
    shielded = CSPIBTShield(StayFirst(), env, stall_steps=shield_steps)
    td = env.set_state([[0, 0]], [[0, 5]], tiebreak=[[0]])
    for t in range(steps):
        td = env.step(shielded(td))
        if bool(td.get(("next", keys.TERMINATED)).all()):
            return t + 1
        td = td.get("next")
    return None


def test_a_stalled_agent_ranks_by_distance_until_it_gets_closer():
    # published CS-PIBT follows the ranking: the agent stays for ever
    assert _lone_agent(0, 30) is None
    # stall_steps=2: it stays twice, then one step by distance (a new closest approach resets
    # its count), so one move every third step: moves at t = 1, 4, 7, 10, 13, on its goal at 14
    assert _lone_agent(2, 30) == 14
    assert _lone_agent(1, 30) == 9  # stall_steps=1: moves at t = 0, 2, 4, 6, 8
