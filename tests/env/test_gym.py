"""The Gymnasium adapter steps like any Gymnasium env."""

from __future__ import annotations

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import panama.env.gym  # noqa: E402  (registers the id)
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


def test_pyproject_declares_the_gymnasium_entry_point():
    import importlib
    import tomllib
    from pathlib import Path

    from gymnasium.envs.registration import namespace

    project = tomllib.loads((Path(__file__).parents[2] / "pyproject.toml").read_text())["project"]
    target = project["entry-points"]["gymnasium.envs"]["panama"]
    module, _, attr = target.partition(":")
    register = getattr(importlib.import_module(module), attr)
    # run it the way Gymnasium's plugin loader did (inside the entry point's namespace)
    gym.registry.pop(panama.env.gym.ENV_ID)
    with namespace("panama"):
        register()
    register()  # idempotent
    assert gym.spec("panama/Panama-v0").entry_point == "panama.env.gym:PanamaGymEnv"


def test_module_id_form_needs_no_prior_import(monkeypatch):
    import sys

    # forget the module and its registration, as in a fresh process (restored afterwards)
    original = panama.env.gym
    monkeypatch.setattr(panama.env, "gym", original)  # the import below rebinds it
    monkeypatch.delitem(sys.modules, "panama.env.gym")
    monkeypatch.delitem(gym.registry, original.ENV_ID)
    env = gym.make("panama.env.gym:panama/Panama-v0", num_agents=2, map_pool_size=1)
    obs, _ = env.reset(seed=0)
    assert obs["vector"].shape == (2, 13)
    assert sys.modules["panama.env.gym"] is not original  # Gymnasium imported it anew
