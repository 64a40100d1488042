"""Episode kinds: planted head-on pairs and MovingAI-style uniform instances (uniform_fraction)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from test_backends import play_both

from panama.env import EnvConfig, PanamaEnv, RandomInstances, pool_map_seeds
from panama.maps import make_map, sample_instance
from panama.maps.instances import component_cells

FAMILY = "room-16-16-4"  # doors and walls: the largest component is not every free cell


def _pool(size: int = 3, seed: int = 5):
    return RandomInstances(FAMILY, 6, pool_size=size).build_pool(seed)


def _members(grid, cells: np.ndarray) -> bool:
    comp = {tuple(c) for c in component_cells(grid).tolist()}
    return all(tuple(c) in comp for c in cells.tolist())


def test_uniform_fraction_0_draws_exactly_the_planted_episodes():
    pool = _pool()
    gen = RandomInstances(FAMILY, 6, pool_size=3, swap_fraction=1.0, uniform_fraction=0.0)
    rng, ref = np.random.default_rng(11), np.random.default_rng(11)
    for _ in range(200):
        task = gen.sample(rng, pool)
        i = int(ref.integers(len(pool)))  # the sampler before uniform_fraction existed
        starts, goals = sample_instance(pool[i], 6, ref, 1.0)
        assert task.map_index == i and not task.uniform
        assert np.array_equal(task.starts, starts) and np.array_equal(task.goals, goals)
        assert np.array_equal(task.goals[0::2], task.starts[1::2])
        assert np.array_equal(task.goals[1::2], task.starts[0::2])


def test_uniform_fraction_1_is_sample_instance_without_pairs():
    pool = _pool()
    gen = RandomInstances(FAMILY, 6, pool_size=3, swap_fraction=1.0, uniform_fraction=1.0)
    rng, ref = np.random.default_rng(3), np.random.default_rng(3)
    for _ in range(200):
        task = gen.sample(rng, pool)
        i = int(ref.integers(len(pool)))
        starts, goals = sample_instance(pool[i], 6, ref, swap_fraction=0.0)
        assert task.map_index == i and task.uniform
        assert np.array_equal(task.starts, starts) and np.array_equal(task.goals, goals)
        assert len(np.unique(task.starts, axis=0)) == 6 and len(np.unique(task.goals, axis=0)) == 6
        assert _members(pool[i], task.starts) and _members(pool[i], task.goals)
        assert task.starts.dtype == task.goals.dtype == np.int64


def test_uniform_share_is_binomial_and_the_rest_plant_pairs():
    pool, n = _pool(), 2000
    gen = RandomInstances(FAMILY, 6, pool_size=3, swap_fraction=1.0, uniform_fraction=0.5)
    rng = np.random.default_rng(0)
    tasks = [gen.sample(rng, pool) for _ in range(n)]
    uniform = sum(t.uniform for t in tasks)
    assert abs(uniform - 0.5 * n) <= 5 * math.sqrt(n * 0.5 * 0.5)  # 5 sigma: |x - 1000| <= 111
    for t in tasks:
        if not t.uniform:
            assert np.array_equal(t.goals[0::2], t.starts[1::2])
        assert _members(pool[t.map_index], t.starts) and _members(pool[t.map_index], t.goals)


def _episodes(env: PanamaEnv, seed: int, resets: int = 3) -> list[torch.Tensor]:
    env.set_seed(seed)
    out = []
    for _ in range(resets):
        env.reset()
        s = env.state
        out += [s.cell.clone(), s.goal.clone(), s.map_id.clone()]
    return out


def test_same_seed_same_mixed_episodes():
    cfg = EnvConfig(map=FAMILY, num_agents=6, map_pool_size=3, uniform_fraction=0.5)
    a = _episodes(PanamaEnv(cfg, batch_size=[8], seed=1), seed=7)
    b = _episodes(PanamaEnv(cfg, batch_size=[8], seed=2), seed=7)
    c = _episodes(PanamaEnv(cfg, batch_size=[8], seed=1), seed=8)
    assert all(torch.equal(x, y) for x, y in zip(a, b, strict=True))
    assert not all(torch.equal(x, y) for x, y in zip(a, c, strict=True))


def test_env_with_uniform_fraction_0_keeps_the_planted_pairs():
    env = PanamaEnv(EnvConfig(map=FAMILY, num_agents=6, map_pool_size=3), batch_size=[16])
    env.reset()
    s = env.state
    assert torch.equal(s.goal[:, 0::2], s.cell[:, 1::2])
    assert torch.equal(s.goal[:, 1::2], s.cell[:, 0::2])


def test_set_stage_uniform_fraction_applies_at_the_next_reset():
    env = PanamaEnv(EnvConfig(map=FAMILY, num_agents=6, map_pool_size=3), batch_size=[4], seed=9)
    env.reset()
    env.set_stage(uniform_fraction=1.0)
    env.set_seed(4)
    env.reset()
    # a reset samples every row's task first (then the tie-breaks) from the env's stream
    ref = RandomInstances(FAMILY, 6, pool_size=3, uniform_fraction=1.0)
    rng = np.random.default_rng(4)
    tasks = [ref.sample(rng, env.pool) for _ in range(4)]
    s, w = env.state, env.width
    for row, t in enumerate(tasks):
        assert int(s.map_id[row]) == t.map_index
        assert s.cell[row].tolist() == (t.starts[:, 0] * w + t.starts[:, 1]).tolist()
        assert s.goal[row].tolist() == (t.goals[:, 0] * w + t.goals[:, 1]).tolist()


def test_uniform_episodes_on_both_backends_with_partial_resets():
    cfg = EnvConfig(
        map="random-16-16-10", num_agents=12, max_steps=8, map_pool_size=2, uniform_fraction=0.5
    )
    acts = torch.randint(0, 5, (30, 3, 12), generator=torch.Generator().manual_seed(2))
    resets = play_both(
        lambda b: PanamaEnv(cfg, batch_size=[3], seed=4, backend=b), lambda t: acts[t], 30
    )
    assert resets >= 3


def test_pool_map_seeds_are_the_pool_maps():
    pool = RandomInstances(FAMILY, 2, pool_size=4).build_pool(17)
    seeds = pool_map_seeds(17, 4)
    assert [g.content_hash for g in pool] == [make_map(FAMILY, s).content_hash for s in seeds]
    assert pool_map_seeds(17, 2) == seeds[:2]  # a larger pool extends a smaller one


@pytest.mark.parametrize("bad", [-0.1, 1.5, float("nan"), "half", True])
def test_uniform_fraction_validation(bad):
    with pytest.raises(ValueError, match="uniform_fraction"):
        EnvConfig(uniform_fraction=bad)
    assert EnvConfig().uniform_fraction == 0.0
