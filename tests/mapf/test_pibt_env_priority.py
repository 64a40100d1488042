"""PIBT ordered by the env's dynamic priorities (``pibt_swap_env``, the demonstrations' expert)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from panama.env.priority import priority_ranks
from panama.mapf.checker import validate_solution
from panama.mapf.pibt_kernels import env_priority_order
from panama.mapf.registry import get_planner
from panama.maps import make_map, sample_instance


@pytest.mark.parametrize("seed", range(20))
def test_order_is_the_envs_priority_rule(seed: int):
    rng = np.random.default_rng(seed)
    n, v = 7, 30
    dist = rng.integers(0, 4, size=(n, v)).astype(np.int32)  # many ties and agents on goals
    q = rng.integers(0, v, size=n).astype(np.int32)
    tiebreak = rng.permutation(n).astype(np.int64)
    order = env_priority_order(q, dist, tiebreak)  # agent ids, highest priority first
    d_now = torch.as_tensor(dist[np.arange(n), q])
    ranks = priority_ranks(d_now, d_now == 0, torch.as_tensor(tiebreak))
    assert order.tolist() == torch.argsort(ranks).tolist()


def test_head_on_pair_on_a_corridor_with_a_pocket_is_solved():
    """Two agents trade ends of a corridor with one side pocket, for either tie-break."""
    grid = np.ones((2, 5), dtype=bool)  # row 0 free corridor, (1, 2) a pocket
    grid[0, :] = False
    grid[1, 2] = False
    starts = np.array([[0, 1], [0, 4]])
    goals = np.array([[0, 4], [0, 0]])  # agent 0: distance 3, agent 1: distance 4
    plan = get_planner("pibt_swap_env")
    for tiebreak in ([0, 1], [1, 0]):  # distances differ, so the tie-break never decides
        res = plan(grid, starts, goals, tiebreak=np.array(tiebreak), max_steps=30)
        assert res.solved
        assert validate_solution(grid, starts, goals, res.paths).ok
        assert any(tuple(c) == (1, 2) for c in res.paths.reshape(-1, 2))  # someone steps aside


@pytest.mark.parametrize("seed", range(6))
def test_plans_never_break_the_rules_on_rooms(seed: int):
    """Dynamic priorities can livelock (unsolved plans are dropped from the demonstrations),
    but no plan ever has a vertex, swap, obstacle or jump violation."""
    grid = make_map("room-32-32-4", seed=seed)
    rng = np.random.default_rng(seed)
    starts, goals = sample_instance(grid, 8, rng, swap_fraction=1.0)
    res = get_planner("pibt_swap_env")(
        grid, starts, goals, tiebreak=rng.permutation(8), max_steps=300, seed=seed
    )
    report = validate_solution(grid, starts, goals, res.paths)
    broken = [v for v in report.violations if v.kind != "goal"]
    assert not broken, [v.message for v in broken[:3]]
    assert res.solved == report.ok
    assert res.info["env_priority"] is True
