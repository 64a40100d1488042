"""The Gymnasium adapter steps like any Gymnasium env."""

from __future__ import annotations

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import panama.env.gym  # noqa: E402,F401  (registers the id)
from panama.env import EnvConfig  # noqa: E402


def test_registered_and_steps():
    env = gym.make("panama/Panama-v0", cfg=EnvConfig(num_agents=3, max_steps=5),
                   render_mode="rgb_array")
    obs, info = env.reset(seed=0)
    assert obs["spatial"].shape == (3, 4, 15, 15) and obs["vector"].shape == (3, 13)
    assert env.action_space.shape == (3,)
    assert env.observation_space.contains(obs)
    done = False
    steps = 0
    while not done:
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert isinstance(reward, float)
        assert info["agent_rewards"].shape == (3,)
        assert set(info["reward_terms"]) >= {"goal", "time", "collision", "pbrs"}
        done = terminated or truncated
        steps += 1
    assert steps <= 5 and info["episode"]["length"][0] == steps
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3


def test_reset_seed_is_deterministic():
    env = gym.make("panama/Panama-v0", num_agents=2)
    a, _ = env.reset(seed=3)
    b, _ = env.reset(seed=3)
    assert np.array_equal(a["spatial"], b["spatial"]) and np.array_equal(a["vector"], b["vector"])
