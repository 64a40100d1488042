"""Hand-built envs on tiny ASCII maps, and a slow reference of the conflict rules."""

from __future__ import annotations

import numpy as np

from panama.env import EnvConfig, FixedInstances, PanamaEnv
from panama.maps import ACTION_DELTAS, parse_ascii

STAY, UP, DOWN, LEFT, RIGHT = range(5)


def ascii_env(text: str, starts, goals, tiebreak=None, batch_size=(), network_builder=None,
              backend="auto", reward_fn=None, **cfg) -> PanamaEnv:
    """A PanamaEnv on an ASCII map with fixed starts/goals; ``set_state`` applied with
    ``tiebreak`` (default: lower agent id wins ties)."""
    grid = parse_ascii(text)
    starts, goals = np.asarray(starts), np.asarray(goals)
    cfg.setdefault("fov_radius", 2)
    cfg.setdefault("comm_steps", 2)
    cfg.setdefault("waypoints", 2)
    config = EnvConfig(num_agents=len(starts), **cfg)
    env = PanamaEnv(config, batch_size=batch_size, generator=FixedInstances(grid, starts, goals),
                    network_builder=network_builder, backend=backend, reward_fn=reward_fn)
    env.reset()
    env.set_state(starts, goals, tiebreak=tiebreak)
    return env


def step(env: PanamaEnv, actions):
    """Step with per-agent actions (*B, N); returns the "next" TensorDict."""
    import torch
    from tensordict import TensorDict

    bs = env.batch_size
    act = torch.as_tensor(np.asarray(actions), dtype=torch.int64).reshape(*bs, env.num_agents)
    td = TensorDict({"agents": TensorDict({"action": act}, batch_size=(*bs, env.num_agents))},
                    batch_size=bs)
    return env.step(td)["next"]


def positions(env: PanamaEnv, row: int = 0) -> list[tuple[int, int]]:
    w = env.width
    return [divmod(int(c), w) for c in env.state.cell[row]]


def reference_moves(blocked: np.ndarray, pos: np.ndarray, actions: np.ndarray,
                    rank: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Slow, obviously-correct version of the conflict rules for one env.

    pos (N, 2), actions (N,), rank (N,) -> new pos (N, 2), blocked (N,) bool.
    """
    h, w = blocked.shape
    n = len(pos)
    cur = [tuple(p) for p in pos.tolist()]
    tgt = []
    for i in range(n):
        r, c = cur[i][0] + ACTION_DELTAS[actions[i]][0], cur[i][1] + ACTION_DELTAS[actions[i]][1]
        ok = 0 <= r < h and 0 <= c < w and not blocked[r, c]
        tgt.append((int(r), int(c)) if ok else cur[i])
    moving = [tgt[i] != cur[i] for i in range(n)]
    where = {cur[i]: i for i in range(n)}
    for i in range(n):  # swaps
        j = where.get(tgt[i])
        if moving[i] and j is not None and j != i and tgt[j] == cur[i]:
            moving[i] = False
    for i in range(n):
        if not moving[i]:
            tgt[i] = cur[i]
    changed = True
    while changed:
        changed = False
        for i in range(n):
            if not moving[i]:
                continue
            rivals = [j for j in range(n) if j != i and tgt[j] == tgt[i]]
            lose = any((not moving[j]) or rank[j] < rank[i] for j in rivals)
            if lose:
                moving[i], tgt[i], changed = False, cur[i], True
    new = np.array(tgt, dtype=np.int64).reshape(n, 2)
    blocked_move = np.array([actions[i] != 0 and not moving[i] for i in range(n)])
    return new, blocked_move


class FakeNetwork:
    """A NetworkView with a known map: normalized SINR = (col + 1) / W on free cells,
    SINR dB = 40 * x - 10, rate = 1e6 * x, blackout where SINR < -8.47 dB."""

    def __init__(self, grid, seed: int = 0) -> None:
        h, w = grid.shape
        x = np.broadcast_to((np.arange(w, dtype=np.float32) + 1) / w, (h, w)).copy()
        x[grid.blocked] = 0.0
        self._map = x

    def exposed_map(self) -> np.ndarray:
        return self._map

    def measure(self, pos):
        import torch

        from panama.wireless.interface import LinkReport

        x = torch.as_tensor(self._map)[pos[..., 0], pos[..., 1]]
        sinr = 40.0 * x - 10.0
        return LinkReport(sinr.float(), (1e6 * x).float(), sinr < -8.47)


def fake_builder(grid, seed):
    return FakeNetwork(grid, seed)


def reference_observation(blocked, sinr, cells, plan, rank, r, m, comm_range):
    """Naive (N, 4, V, V) spatial observation for one env (flat cells, W from blocked)."""
    h, w = blocked.shape
    n = len(cells)
    v = 2 * r + 1
    pos = [divmod(int(c), w) for c in cells]
    out = np.zeros((n, 4, v, v), dtype=np.float32)
    for i, (pr, pc) in enumerate(pos):
        heard = set()
        for j, (qr, qc) in enumerate(pos):
            if rank[j] < rank[i] and max(abs(qr - pr), abs(qc - pc)) <= comm_range:
                heard.update(divmod(int(c), w) for c in plan[j][:m])
        for dy in range(v):
            for dx in range(v):
                y, x = pr - r + dy, pc - r + dx
                inside = 0 <= y < h and 0 <= x < w
                out[i, 0, dy, dx] = 1.0 if (not inside or blocked[y, x]) else 0.0
                out[i, 1, dy, dx] = 1.0 if (y, x) in pos and (y, x) != (pr, pc) else 0.0
                out[i, 2, dy, dx] = 1.0 if (y, x) in heard else 0.0
                out[i, 3, dy, dx] = sinr[y, x] if inside and not blocked[y, x] else 0.0
    return out
