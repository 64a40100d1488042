"""The env's blackout cost: planned paths, distances and the observation's waypoints detour
around blackout exactly where the coverage-weighted cost says so, and only with the network on."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from env_helpers import FakeNetwork, ascii_env, positions

from panama import keys
from panama.env import EnvConfig

RING = "\n.....\n.###.\n.....\n"  # top left to top right: 4 steps along the top, 8 around
AROUND = [(1, 0), (2, 0), (2, 1), (2, 2), (2, 3), (2, 4), (1, 4), (0, 4)]


class DarkTopRow(FakeNetwork):
    """Normalized SINR 1 everywhere but the top row's three middle cells (0: blackout), with
    FakeNetwork's SINR dB = 40 x - 10 (D-Net's fixed normalization)."""

    def __init__(self, grid, seed: int = 0) -> None:
        self._map = np.where(grid.blocked, 0.0, 1.0).astype(np.float32)
        self._map[0, 1:4] = 0.0


def _env(cost: int, steps: int = 10):
    return ascii_env(RING, [(0, 0)], [(0, 4)], network=True, blackout_cost=cost, max_steps=steps,
                     network_builder=lambda grid, seed: DarkTopRow(grid, seed), waypoints=8)


def _plan(env) -> list[tuple[int, int]]:
    return [divmod(int(c), env.width) for c in env.state.plan[0, 0]]


@pytest.mark.parametrize(("cost", "distance", "plan"), [
    (0, 4, [(0, 1), (0, 2), (0, 3), (0, 4)] + [(0, 4)] * 4),
    (1, 7, [(0, 1), (0, 2), (0, 3), (0, 4)] + [(0, 4)] * 4),  # 1 + 3 x 2 = 7 < 8
    (2, 8, AROUND),  # 1 + 3 x 3 = 10 > 8
])
def test_the_planned_path_and_distance_follow_the_coverage_cost(cost, distance, plan):
    env = _env(cost)
    assert int(env.state.d[0, 0]) == distance and _plan(env) == plan


def test_following_the_waypoints_reaches_the_goal_without_a_blackout_step():
    env = _env(2)
    moves = {(-1, 0): 1, (1, 0): 2, (0, -1): 3, (0, 1): 4}
    td = env.set_state([(0, 0)], [(0, 4)])
    for _ in range(8):
        (r, c), (nr, nc) = positions(env)[0], _plan(env)[0]
        td.set(keys.ACTION, torch.tensor([[moves[(nr - r, nc - c)]]]))
        td = env.step(td)
        if bool(td.get(("next", keys.TERMINATED)).all()):
            break
        td = td.get("next")
    assert positions(env)[0] == (0, 4)
    assert int(td.get(("next", keys.EPISODE, "blackout_agent_steps")).item()) == 0


def test_a_blackout_cost_needs_the_network():
    with pytest.raises(ValueError, match="blackout_cost needs the network on"):
        EnvConfig(blackout_cost=2)
    with pytest.raises(ValueError, match="blackout_cost must be an int >= 0"):
        EnvConfig(network=True, blackout_cost=-1)


def test_the_cost_is_fixed_per_env():
    env = _env(2)
    with pytest.raises(ValueError, match="blackout_cost changes the specs"):
        env.set_stage(blackout_cost=1)
