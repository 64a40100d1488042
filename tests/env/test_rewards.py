"""Each reward term with exact values (docs/env.md table, RewardConfig defaults)."""

from __future__ import annotations

import pytest
import torch
from env_helpers import DOWN, LEFT, RIGHT, STAY, UP, ascii_env, fake_builder, step

from panama.env import RewardConfig

BETA, GAMMA = 0.23, 0.99


def terms(nxt):
    return {k: v.squeeze(-1).tolist() for k, v in nxt["agents", "reward_terms"].items()}


def test_time_and_pbrs_exact():
    env = ascii_env(".....", starts=[(0, 1)], goals=[(0, 4)])
    t = terms(step(env, [RIGHT]))  # d 3 -> 2
    assert t["time"] == pytest.approx([-0.01])
    assert t["pbrs"] == pytest.approx([BETA * (3 - GAMMA * 2)])
    t = terms(step(env, [STAY]))  # d 2 -> 2
    assert t["pbrs"] == pytest.approx([BETA * (2 - GAMMA * 2)])
    t = terms(step(env, [LEFT]))  # d 2 -> 3
    assert t["pbrs"] == pytest.approx([BETA * (2 - GAMMA * 3)])
    assert t["collision"] == [0.0] and t["goal"] == [0.0] and t["network"] == [0.0]


def test_goal_only_on_first_arrival():
    env = ascii_env("...", starts=[(0, 0)], goals=[(0, 1)])
    nxt = step(env, [RIGHT])
    assert terms(nxt)["goal"] == [2.0]
    assert terms(step(env, [RIGHT]))["goal"] == [0.0]  # leaves
    assert terms(step(env, [LEFT]))["goal"] == [0.0]  # comes back: no second bonus


def test_collision_on_edge_obstacle_and_conflict():
    env = ascii_env("..#\n...", starts=[(0, 0), (0, 1), (1, 2)], goals=[(1, 0), (1, 1), (1, 2)])
    # agent 0 bumps the edge, agent 1 the obstacle, agent 2 stays (no collision)
    t = terms(step(env, [UP, RIGHT, STAY]))
    assert t["collision"] == [-1.0, -1.0, 0.0]
    env = ascii_env("....", starts=[(0, 0), (0, 1)], goals=[(0, 3), (0, 0)])
    t = terms(step(env, [RIGHT, LEFT]))  # head-on swap: both blocked
    assert t["collision"] == [-1.0, -1.0]


def test_path_conflict_only_against_higher_priority_paths():
    # agent 0 (d=2, rank 0) plans (0,2),(0,3); agent 1 (d=3) steps up onto (0, 2)
    env = ascii_env(".....\n.....", starts=[(0, 1), (1, 2)], goals=[(0, 3), (0, 4)])
    assert env.state.rank[0].tolist() == [0, 1]
    nxt = step(env, [STAY, UP])
    t = terms(nxt)
    assert t["path_conflict"] == [0.0, -1.0]
    assert nxt["agents", "info", "path_conflict"].tolist() == [False, True]
    assert nxt["episode", "path_conflicts"].item() == 1
    # the reverse: the higher-priority agent 0 moving onto agent 1's path is not penalized
    env = ascii_env(".....\n.....", starts=[(0, 0), (1, 1)], goals=[(0, 1), (1, 4)])
    assert env.state.rank[0].tolist() == [0, 1]  # agent 1 plans (1,2),(1,3)
    t = terms(step(env, [DOWN, STAY]))  # agent 0 to (1, 0): not on agent 1's path
    assert t["path_conflict"] == [0.0, 0.0]


def test_total_reward_is_the_sum_of_terms():
    env = ascii_env("...", starts=[(0, 0)], goals=[(0, 1)])
    nxt = step(env, [RIGHT])
    total = sum(v for v in nxt["agents", "reward_terms"].values())
    assert torch.allclose(nxt["agents", "reward"], total)
    assert nxt["agents", "reward"].item() == pytest.approx(2.0 - 0.01 + BETA * 1)


def test_network_term_only_with_network_on():
    text = "...."
    env = ascii_env(text, starts=[(0, 0)], goals=[(0, 3)], network=True,
                    network_builder=fake_builder)
    nxt = step(env, [RIGHT])  # to column 1: normalized SINR 2/4
    assert terms(nxt)["network"] == pytest.approx([-0.4 * (1 - 0.5)])
    assert nxt["agents", "info", "sinr_db"].item() == pytest.approx(40 * 0.5 - 10)
    off = ascii_env(text, starts=[(0, 0)], goals=[(0, 3)])
    assert terms(step(off, [RIGHT]))["network"] == [0.0]


def test_weights_come_from_reward_config():
    cfg = RewardConfig(goal=5.0, time=-0.5, collision=-3.0, pbrs_beta=0.0)
    env = ascii_env("..", starts=[(0, 0)], goals=[(0, 1)], reward=cfg)
    t = terms(step(env, [UP]))
    assert t["collision"] == [-3.0] and t["time"] == [-0.5] and t["pbrs"] == [0.0]
    assert terms(step(env, [RIGHT]))["goal"] == [5.0]


def test_reward_config_checks():
    with pytest.raises(ValueError, match="gamma"):
        RewardConfig(gamma=1.5)
    with pytest.raises(ValueError, match="pbrs_beta"):
        RewardConfig(pbrs_beta=-1.0)
