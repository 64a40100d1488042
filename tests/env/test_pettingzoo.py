"""The PettingZoo adapter passes PettingZoo's own API and seed tests and TorchRL's
PettingZooWrapper spec check."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from pettingzoo.test import parallel_api_test, parallel_seed_test
from torchrl.envs.utils import check_env_specs

from panama.env.pettingzoo import PanamaParallelEnv, parallel_env, parallel_env_fn

SMALL = {"map": "random-16-16-10", "num_agents": 3, "max_steps": 8, "fov_radius": 2,
         "waypoints": 1, "map_pool_size": 1}


def test_parallel_api_test():
    parallel_api_test(parallel_env(**SMALL), num_cycles=20)


def test_parallel_seed_test():
    parallel_seed_test(parallel_env_fn(**SMALL), num_cycles=20)


def test_agents_names_spaces_and_episode_end():
    env = parallel_env(**SMALL, render_mode="rgb_array")
    assert isinstance(env, PanamaParallelEnv)
    assert env.possible_agents == ["agent_0", "agent_1", "agent_2"]
    obs, infos = env.reset(seed=1)
    assert env.observation_space("agent_0").contains(obs["agent_0"])
    assert obs["agent_0"]["spatial"].shape == (4, 5, 5) and obs["agent_0"]["vector"].shape == (5,)
    assert set(infos["agent_1"]) >= {"priority", "on_goal", "reward_goal", "episode_length"}
    steps, done = 0, False
    while not done:
        obs, rewards, terms, truncs, infos = env.step({a: 0 for a in env.agents})
        steps += 1
        done = all(terms.values()) or all(truncs.values())
    assert steps <= 8 and env.agents == []
    assert isinstance(rewards["agent_2"], float)
    assert env.render().dtype == np.uint8
    with pytest.raises(RuntimeError, match="reset"):
        env.step({})


def test_unseeded_copies_differ():
    a, _ = parallel_env(**SMALL).reset()
    b, _ = parallel_env(**SMALL).reset()
    assert not all(np.array_equal(a[k]["spatial"], b[k]["spatial"]) for k in a)


@pytest.mark.parametrize("batch", [False, True])
def test_torchrl_pettingzoo_wrapper_check_env_specs(batch):
    from torchrl.envs import PettingZooWrapper, SerialEnv

    from panama import keys

    def make():
        pz = parallel_env(**SMALL)
        # group "agents", as PanamaEnv names it (the wrapper's default groups by name: "agent")
        return PettingZooWrapper(pz, group_map={"agents": pz.possible_agents})

    env = SerialEnv(2, make) if batch else make()
    check_env_specs(env, seed=0)
    td = env.reset()
    assert td[keys.SPATIAL].shape == (*env.batch_size, 3, 4, 5, 5)  # the same keys as PanamaEnv
    if not batch:
        assert env.group_map == {"agents": ["agent_0", "agent_1", "agent_2"]}
    env.close()
