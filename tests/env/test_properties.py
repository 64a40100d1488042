"""Property tests: the vectorized rules equal a slow reference; invariants hold on random play."""

from __future__ import annotations

import numpy as np
import torch
from env_helpers import reference_moves
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from panama.env import EnvConfig, FixedInstances, PanamaEnv
from panama.env.conflicts import resolve_moves
from panama.env.priority import priority_ranks
from panama.maps import ACTION_DELTAS, GridMap

SETTINGS = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow])


def random_world(seed: int, max_side: int = 6, max_agents: int = 8):
    rng = np.random.default_rng(seed)
    h, w = rng.integers(1, max_side + 1, size=2)
    blocked = rng.random((h, w)) < rng.uniform(0.0, 0.4)
    free = np.argwhere(~blocked)
    if len(free) == 0:
        blocked[0, 0] = False
        free = np.argwhere(~blocked)
    n = int(rng.integers(1, min(max_agents, len(free)) + 1))
    pos = free[rng.choice(len(free), n, replace=False)]
    goals = free[rng.choice(len(free), n, replace=False)]
    return rng, blocked, pos.astype(np.int64), goals.astype(np.int64)


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.integers(1, 8))
def test_resolve_moves_matches_reference(seed, envs):
    rng = np.random.default_rng(seed)
    worlds = []
    h = w = 5
    for b in range(envs):
        _, blocked, pos, _ = random_world(seed + b, max_side=5)
        full = np.ones((h, w), dtype=bool)
        full[: blocked.shape[0], : blocked.shape[1]] = blocked
        worlds.append((full, pos))
    n = min(len(p) for _, p in worlds)
    cells = torch.tensor(np.stack([p[:n, 0] * w + p[:n, 1] for _, p in worlds]))
    actions = rng.integers(0, 5, size=(envs, n))
    ranks = np.stack([rng.permutation(n) for _ in range(envs)])
    free = torch.tensor(np.stack([~f.reshape(-1) for f, _ in worlds]))
    new, blocked = resolve_moves(cells, torch.tensor(actions), torch.tensor(ranks), free, w)
    for b, (full, pos) in enumerate(worlds):
        ref_pos, ref_blocked = reference_moves(full, pos[:n], actions[b], ranks[b])
        assert new[b].tolist() == (ref_pos[:, 0] * w + ref_pos[:, 1]).tolist()
        assert blocked[b].tolist() == ref_blocked.tolist()


@SETTINGS
@given(st.integers(0, 2**32 - 1))
def test_priority_ranks_properties(seed):
    rng = np.random.default_rng(seed)
    b, n = 3, int(rng.integers(1, 10))
    dist = torch.tensor(rng.integers(0, 6, size=(b, n)))
    on_goal = dist == 0
    tb = torch.tensor(np.stack([rng.permutation(n) for _ in range(b)]))
    rank = priority_ranks(dist, on_goal, tb)
    for e in range(b):
        assert sorted(rank[e].tolist()) == list(range(n))
        order = rank[e].argsort().tolist()  # highest first
        key = [(bool(on_goal[e, i]), int(dist[e, i]), int(tb[e, i])) for i in order]
        assert key == sorted(key)


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.integers(1, 3))
def test_env_invariants_on_random_play(seed, batch):
    rng, blocked, starts, goals = random_world(seed, max_side=7, max_agents=6)
    grid = GridMap(blocked)
    n = len(starts)
    cfg = EnvConfig(num_agents=n, fov_radius=2, waypoints=3, comm_steps=2, max_steps=15,
                    comm_range_factor=float(rng.choice([0.5, 2.0])))
    env = PanamaEnv(cfg, batch_size=[batch], generator=FixedInstances(grid, starts, goals))
    td = env.reset()
    w = grid.width
    deltas = ACTION_DELTAS[:, 0] * w + ACTION_DELTAS[:, 1]
    for _ in range(15):
        before = env.state.cell.clone()
        actions = rng.integers(0, 5, size=(batch, n))
        td["agents", "action"] = torch.as_tensor(actions)
        nxt = env.step(td)["next"]
        s = env.state
        for e in range(batch):
            cells = s.cell[e].tolist()
            assert len(set(cells)) == n  # no two agents share a cell
            assert not blocked.reshape(-1)[cells].any()  # nobody on an obstacle
            moved = s.cell[e] != before[e]
            expect = before[e] + torch.as_tensor(deltas[actions[e]])
            assert torch.equal(s.cell[e][moved], expect[moved])  # moves follow the action
            collided = nxt["agents", "info", "collided"][e]
            assert torch.equal(collided, torch.as_tensor(actions[e] != 0) & ~moved)
            assert sorted(s.rank[e].tolist()) == list(range(n))
            goal_ranks = s.rank[e][s.on_goal[e]]
            if 0 < len(goal_ranks) < n:  # agents on their goal rank below everyone else
                assert goal_ranks.min() > s.rank[e][~s.on_goal[e]].max()
        total = sum(nxt["agents", "reward_terms"].values())
        assert torch.allclose(nxt["agents", "reward"], total)
        assert torch.equal(nxt["terminated"].squeeze(-1), s.on_goal.all(-1))
        spatial = nxt["agents", "observation", "spatial"]
        assert spatial.min() >= 0 and spatial.max() <= 1
        td = nxt
        if nxt["done"].any():
            td = env.reset(nxt.set("_reset", nxt["done"].clone()))
