"""CS-PIBT shield around a Q-value policy: it clears a blockage a greedy policy never clears, ranked
by distance it is PIBT(+swap), and its episodes never break the rules."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from panama import keys
from panama.env.conflicts import bumped_targets
from panama.mapf.checker import validate_solution
from panama.mapf.pibt import Workspace, plan_pibt, prepare
from panama.mapf.pibt_kernels import init_agent_priorities, set_new_config, step_agent_priorities
from panama.maps import GridMap, largest_component, parse_ascii, sample_instance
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
    shielded = CSPIBTShield(TowardPlan(5), env, distance_prior=0.0, tie_noise=0.0)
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
    shielded = CSPIBTShield(StayFirst(), env, stall_steps=shield_steps, distance_prior=0.0,
                            tie_noise=0.0)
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


class PibtRanking:
    """Q-values that rank each agent's actions as PIBT(+swap) sorts its candidates: a shadow
    PIBT with the same seed makes the env's move, records it, and hands its orders over."""

    def __init__(self, env, grid, starts, goals, seed: int, swap: bool) -> None:
        self.env, self.swap = env, swap
        self.problem = prepare(grid, starts, goals)
        self.ws = Workspace(env.height * env.width, len(starts), seed)
        self.prio = init_agent_priorities(self.problem.start, self.problem.dist, env.height * env.width)
        self.expected: list[int] = []

    def __call__(self, td):
        p, ws = self.problem, self.ws
        cell = self.env.state.cell[0].numpy().astype(np.int32)  # (N,)
        targets = _action_targets(self.env)  # (1, N, 5)
        order = np.argsort(-self.prio, kind="mergesort")
        ws.aws[0] = 0  # agents PIBT never sorts (pulled by a swap) keep 0
        q_to = np.full(len(cell), -1, dtype=np.int32)
        assert set_new_config(cell, q_to, order, p.kernel_args, ws.arrays, self.swap)
        q = np.zeros((1, len(cell), 5), dtype=np.float32)
        for i in range(len(cell)):
            row = ws.cand[i, : ws.aws[0, i]].tolist()
            row = row[::-1] if ws.aws[2, i] != -1 else row  # PIBT's order before it reversed it
            for a in range(5):
                t = int(targets[0, i, a])
                q[0, i, a] = -row.index(t) if row else -p.dist[i, t]
        self.expected = q_to.tolist()
        self.prio = step_agent_priorities(q_to, self.prio, p.dist)
        td.set(ACTION_VALUE, torch.as_tensor(q))
        td.set(keys.ACTION, torch.zeros(1, len(cell), dtype=torch.int64))
        return td


def _action_targets(env):
    """(B, N, 5) flat target of each action (moves into walls or off the map stay)."""
    s = env.state
    return torch.stack([bumped_targets(s.cell, torch.full_like(s.cell, a), s.free, env.width)
                        for a in range(5)], -1)


POCKET = """
#.###
.....
"""  # agents at the two ends of the bottom row trade places: classic PIBT livelocks here
HAND_BUILT = {
    "pocket": (POCKET, [[1, 0], [1, 4]], [[1, 4], [1, 0]]),
    "corridor pass": (POCKET, [[1, 2], [1, 3], [0, 1]], [[1, 4], [1, 0], [1, 1]]),
    "room of four": ("....\n.#..\n....", [[0, 0], [0, 3], [2, 0], [2, 3]],
                     [[2, 3], [2, 0], [0, 3], [0, 0]]),
}


@pytest.mark.parametrize("swap", [False, True])
@pytest.mark.parametrize("name", list(HAND_BUILT))
def test_ranking_by_distance_makes_the_shield_pibt(name, swap):
    # greedy + CS-PIBT = PIBT: with PIBT's own candidate orders as Q-values, every shielded move
    # is PIBT's (swap=False) or PIBT+swap's (swap=True), and so is the whole episode
    text, starts, goals = HAND_BUILT[name]
    grid = parse_ascii(text)
    for seed in range(2):
        env = ascii_env(text, starts, goals, batch_size=[1], max_steps=30)
        ranking = PibtRanking(env, grid, starts, goals, seed, swap)
        shielded = CSPIBTShield(ranking, env, swap=swap, distance_prior=0.0, tie_noise=0.0)
        td = env.set_state(starts, goals)
        cells = [env.state.cell[0].tolist()]
        for _ in range(30):
            td = env.step(shielded(td))
            cells.append(env.state.cell[0].tolist())
            assert cells[-1] == ranking.expected
            if bool(td.get(("next", keys.TERMINATED)).all()):
                break
            td = td.get("next")
        plan = plan_pibt(grid, starts, goals, seed=seed, max_steps=30, swap=swap)
        w = env.width
        assert [[list(divmod(c, w)) for c in row] for row in cells] == plan.paths.tolist()
        if name == "pocket":
            assert plan.solved == swap  # the swap technique is what gets them past each other


class RandomQ:
    """Fresh random Q-values every step, from a seeded generator."""

    def __init__(self, seed: int) -> None:
        self.rng = torch.Generator().manual_seed(seed)

    def __call__(self, td):
        n = td.get(keys.VECTOR).shape[-2]
        td.set(ACTION_VALUE, torch.rand(1, n, 5, generator=self.rng))
        td.set(keys.ACTION, torch.zeros(1, n, dtype=torch.int64))
        return td


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), swap=st.booleans(), stall=st.sampled_from([0, 2]))
def test_shielded_episodes_on_random_maps_never_break_the_rules(seed, swap, stall):
    rng = np.random.default_rng(seed)
    h, w = (int(x) for x in rng.integers(3, 8, size=2))
    grid = GridMap(rng.random((h, w)) < 0.25)
    if int(largest_component(grid).sum()) < 2:
        grid = GridMap(np.zeros((h, w), dtype=bool))
    n = int(rng.integers(2, min(8, int(largest_component(grid).sum())) + 1))
    starts, goals = sample_instance(grid, n, rng, swap_fraction=1.0)
    text = "\n".join("".join("#" if b else "." for b in row) for row in grid.blocked)
    env = ascii_env(text, starts, goals, batch_size=[1], max_steps=40)
    shielded = CSPIBTShield(RandomQ(seed), env, stall_steps=stall, swap=swap)
    td = env.set_state(starts, goals)
    cells = [env.state.cell[0].clone()]
    for _ in range(40):
        td = env.step(shielded(td))
        cells.append(env.state.cell[0].clone())
        if bool(td.get(("next", keys.TERMINATED)).all()):
            break
        td = td.get("next")
    flat = torch.stack(cells).numpy()
    paths = np.stack([flat // w, flat % w], axis=-1)
    report = validate_solution(grid, starts, goals, paths)
    assert {v.kind for v in report.violations} <= {"goal"}, report.errors
    assert int(env.state.collisions.sum()) == 0  # executed as the shield decided


def test_swap_must_be_a_bool():
    env = ascii_env(LINE, [[0, 0]], [[0, 5]], batch_size=[1], max_steps=4)
    with pytest.raises(ValueError, match="swap"):
        CSPIBTShield(StayFirst(), env, swap="yes")


class Prefers:
    """Constant Q-values (logits) for every agent."""

    def __init__(self, q: list[float]) -> None:
        self.q = torch.tensor(q)

    def __call__(self, td):
        n = td.get(keys.VECTOR).shape[-2]
        td.set(ACTION_VALUE, self.q.expand(1, n, 5).clone())
        td.set(keys.ACTION, torch.zeros(1, n, dtype=torch.int64))
        return td


def _first_move(q: list[float], prior: float, noise: float = 0.0, seed: int = 0) -> tuple:
    env = ascii_env(LINE, [[0, 0]], [[0, 5]], batch_size=[1], max_steps=4)
    shield = CSPIBTShield(Prefers(q), env, stall_steps=0, distance_prior=prior,
                          tie_noise=noise, seed=seed)
    td = env.set_state([[0, 0]], [[0, 5]], tiebreak=[[0]])
    env.step(shield(td))
    return positions(env)[0]


def test_the_distance_prior_lets_only_a_confident_network_override_a_step_towards_the_goal():
    # softmax([2, 0, 0, 0, 0]) = (0.649, 0.088 x 4): stay leads right by 0.561
    confident = [2.0, 0.0, 0.0, 0.0, 0.0]
    assert _first_move(confident, 0.0) == (0, 0)  # the network alone: it waits
    assert _first_move(confident, 0.5) == (0, 0)  # 0.649 > 0.088 + 0.5: still waits
    assert _first_move(confident, 0.6) == (0, 1)  # 0.088 + 0.6 > 0.649: steps to its goal
    # softmax([0.5, 0, 0, 0, 0]) = (0.292, 0.177 x 4): a gap of 0.115, less than the prior
    assert _first_move([0.5, 0.0, 0.0, 0.0, 0.0], 0.5) == (0, 1)
    assert _first_move(confident, 2.0) == (0, 1)  # a prior above 1: PIBT's ranking


def test_tie_noise_breaks_near_ties_at_random_reproducibly_and_never_a_clear_choice():
    tie = [0.0, 0.0, 0.0, 0.0, 0.0]  # on a line: up/down/left are blocked and mean stay
    moves = {_first_move(tie, 0.0, noise=0.5, seed=s) for s in range(12)}
    assert moves == {(0, 0), (0, 1)}  # both ways out of a tie are taken
    assert all(_first_move(tie, 0.0, 0.5, s) == _first_move(tie, 0.0, 0.5, s) for s in range(4))
    clear = [0.0, 0.0, 0.0, 0.0, 3.0]  # right: 0.83 against 0.04 each, a gap above the noise
    assert {_first_move(clear, 0.0, noise=0.5, seed=s) for s in range(12)} == {(0, 1)}


@pytest.mark.parametrize("kwargs", [{"distance_prior": -0.1}, {"tie_noise": True},
                                    {"distance_prior": "0.5"}])
def test_prior_and_noise_must_be_non_negative_numbers(kwargs):
    env = ascii_env(LINE, [[0, 0]], [[0, 5]], batch_size=[1], max_steps=4)
    name = next(iter(kwargs))
    with pytest.raises(ValueError, match=f"{name} must be a number >= 0"):
        CSPIBTShield(StayFirst(), env, **kwargs)


def test_sinr_weight_trades_a_step_towards_the_goal_for_coverage():
    # one agent at (1, 1) of an open 3x5 room, goal (1, 3): right is the step towards it
    room = "\n.....\n.....\n.....\n"
    sinr = np.zeros((3, 5), dtype=np.float32)
    sinr[0, 1] = 1.0  # the cell above it is the only covered one

    def flat(td):  # the network has no preference: softmax 0.2 for every action
        shape = td.get(keys.VECTOR).shape[:-1]
        td.set(ACTION_VALUE, torch.zeros(*shape, 5))
        td.set(keys.ACTION, torch.zeros(shape, dtype=torch.int64))
        return td

    moves = {}
    for weight in (0.0, 0.5, 2.0):
        env = ascii_env(room, [[1, 1]], [[1, 3]])
        # keys: right 0.2 + 0.5 = 0.7, up 0.2 - 0.5 + weight (its distance grows by one)
        shield = CSPIBTShield(flat, env, stall_steps=0, distance_prior=0.5, tie_noise=0.0,
                              sinr_weight=weight, sinr=sinr)
        td = env.set_state([[1, 1]], [[1, 3]])
        moves[weight] = int(shield(td).get(keys.ACTION).reshape(-1)[0])
    assert moves == {0.0: 4, 0.5: 4, 2.0: 1}  # right, right, up
    with pytest.raises(ValueError, match=r"sinr must be an \(3, 5\) map"):
        CSPIBTShield(flat, env, sinr_weight=1.0, sinr=np.zeros((2, 2)))
    with pytest.raises(ValueError, match="network on"):
        CSPIBTShield(flat, env, sinr_weight=1.0)
    with pytest.raises(ValueError, match="sinr_weight must be a number >= 0"):
        CSPIBTShield(flat, env, sinr_weight=-1.0)


RING = "\n.....\n.###.\n.....\n"  # top left to top right: 4 steps along the top, 8 around


def _ring_episode(cost: int, sinr: np.ndarray, steps: int = 12):
    """One agent (0, 0) -> (0, 4) under a network with no preference; its positions."""
    def flat(td):  # softmax 0.2 for every action: the shield's distances decide
        shape = td.get(keys.VECTOR).shape[:-1]
        td.set(ACTION_VALUE, torch.zeros(*shape, 5))
        td.set(keys.ACTION, torch.zeros(shape, dtype=torch.int64))
        return td

    env = ascii_env(RING, [[0, 0]], [[0, 4]], max_steps=steps)
    shield = CSPIBTShield(flat, env, stall_steps=2, distance_prior=0.5, tie_noise=0.0,
                          sinr=sinr, blackout_cost=cost)
    td = env.set_state([[0, 0]], [[0, 4]])
    path = [positions(env)[0]]
    for _ in range(steps):
        td = env.step(shield(td))
        path.append(positions(env)[0])
        if bool(td.get(("next", keys.TERMINATED)).all()):
            break
        td = td.get("next")
    return path


def test_blackout_cost_detours_around_blackout_where_it_is_cheaper():
    sinr = np.ones((3, 5), dtype=np.float32)
    sinr[0, 1:4] = 0.0  # the top row's middle is in blackout (below kappa's normalized 0.038)
    top = [(0, 0), (0, 1), (0, 2), (0, 3), (0, 4)]
    around = [(0, 0), (1, 0), (2, 0), (2, 1), (2, 2), (2, 3), (2, 4), (1, 4), (0, 4)]
    assert _ring_episode(0, sinr) == top  # shortest path: 3 blackout steps
    assert _ring_episode(1, sinr) == top  # 1 + 3 x 2 = 7 < 8: still the top row
    assert _ring_episode(2, sinr) == around  # 1 + 3 x 3 = 10 > 8: around, never in blackout
    assert _ring_episode(2, np.ones((3, 5), dtype=np.float32)) == top  # nothing to avoid
    env = ascii_env(RING, [[0, 0]], [[0, 4]])
    with pytest.raises(ValueError, match="blackout_cost must be an int >= 0"):
        CSPIBTShield(StayFirst(), env, sinr=sinr, blackout_cost=1.5)
    with pytest.raises(ValueError, match="network on"):
        CSPIBTShield(StayFirst(), env, blackout_cost=1)


def test_a_cheapest_step_out_of_blackout_weighs_the_prior_not_the_cells_cost():
    # The agent stands in blackout at (0, 1) with cost 2: holding it costs 3, so its cheapest
    # step changes the cost-to-go by -3. Divided by that cost the key gains prior x 1 = 0.5,
    # less than a confident network's lead for waiting (softmax [2, 0, 0, 0, 0]: 0.649 against
    # 0.088); undivided it would gain 1.5 and override the network.
    sinr = np.ones((3, 5), dtype=np.float32)
    sinr[0, 1:4] = 0.0
    env = ascii_env(RING, [[0, 1]], [[0, 4]])
    shield = CSPIBTShield(Prefers([2.0, 0.0, 0.0, 0.0, 0.0]), env, stall_steps=0,
                          distance_prior=0.5, tie_noise=0.0, sinr=sinr, blackout_cost=2)
    td = env.set_state([[0, 1]], [[0, 4]])
    assert int(shield(td).get(keys.ACTION).reshape(-1)[0]) == 0  # waits, as with plain distances
    plain = CSPIBTShield(Prefers([2.0, 0.0, 0.0, 0.0, 0.0]), env, stall_steps=0,
                         distance_prior=1.0, tie_noise=0.0, sinr=sinr, blackout_cost=2)
    td = env.set_state([[0, 1]], [[0, 4]])
    assert int(plain(td).get(keys.ACTION).reshape(-1)[0]) != 0  # prior 1: 0.088 + 1 > 0.649
