"""Seeding follows TorchRL's and Gymnasium's conventions: unseeded copies differ, a seed replays
exactly, and batched / vector envs hand each worker its own stream."""

from __future__ import annotations

import functools

import numpy as np
import pytest
import torch
from torchrl.envs import ParallelEnv, SerialEnv

from panama import keys
from panama.env import EnvConfig, PanamaEnv, make_env

# small and cheap: one 16x16 pool map per env, 3 agents, a 5x5 window
CFG = EnvConfig(map="random-16-16-10", num_agents=3, max_steps=12, fov_radius=2, waypoints=1,
                map_pool_size=1)


def _obs(td) -> torch.Tensor:
    """(..., N * (C*V*V + D)) every agent's observation, flattened per env."""
    spatial, vector = td[keys.SPATIAL], td[keys.VECTOR]
    return torch.cat([spatial.flatten(-4), vector.flatten(-2)], -1)


def _trajectory(env, steps: int = 10) -> torch.Tensor:
    """Observations at t = 0..steps under fixed actions (all "right")."""
    td = env.reset()
    out = [_obs(td)]
    for _ in range(steps):
        td[keys.ACTION] = torch.full(env.full_action_spec[keys.ACTION].shape, 4)
        td = env.step(td)["next"]
        out.append(_obs(td))
    return torch.stack(out)


def test_config_seed_defaults_to_none_and_is_checked():
    assert EnvConfig().seed is None
    with pytest.raises(ValueError, match=r"EnvConfig\.seed"):
        EnvConfig(seed=-1)


def test_unseeded_copies_differ_and_report_their_seed():
    a, b = PanamaEnv(CFG), PanamaEnv(CFG)
    assert a.seed != b.seed
    assert not torch.equal(_trajectory(a), _trajectory(b))
    # the drawn seed replays the env exactly
    replay = PanamaEnv(CFG, seed=a.seed)
    assert replay.seed == a.seed
    assert torch.equal(_trajectory(replay), _trajectory(PanamaEnv(CFG, seed=a.seed)))


def test_set_seed_and_reset_seed_reproduce_exactly():
    a, b = PanamaEnv(CFG), PanamaEnv(CFG)
    a.set_seed(11)
    b.set_seed(11)
    assert a.seed == b.seed == 11
    ta = _trajectory(a)
    assert torch.equal(ta, _trajectory(b))
    c = PanamaEnv(CFG)
    first = _obs(c.reset(seed=11))  # Gymnasium style, through TorchRL's reset kwargs
    assert c.seed == 11 and torch.equal(first, ta[0])
    a.set_seed(12)
    assert not torch.equal(_trajectory(a), ta)


def test_a_seeded_config_is_the_default_of_every_copy():
    cfg = EnvConfig(**{**CFG.__dict__, "seed": 5})
    a, b = PanamaEnv(cfg), PanamaEnv(cfg)
    assert a.seed == b.seed == 5 and torch.equal(_trajectory(a), _trajectory(b))


def test_serial_env_workers_get_distinct_streams():
    factory = functools.partial(make_env, CFG)
    unseeded = SerialEnv(2, factory)
    t = _trajectory(unseeded)  # (T, 2, ...)
    assert not torch.equal(t[:, 0], t[:, 1])
    runs = []
    for _ in range(2):
        env = SerialEnv(2, factory)
        env.set_seed(3)
        runs.append(_trajectory(env))
        env.close()
    unseeded.close()
    assert torch.equal(runs[0], runs[1])  # set_seed(s) reproduces
    assert not torch.equal(runs[0][:, 0], runs[0][:, 1])  # and workers still differ


def test_parallel_env_workers_get_distinct_streams():
    factory = functools.partial(make_env, CFG)
    env = ParallelEnv(2, factory, mp_start_method="fork")
    try:
        first = _obs(env.reset())
        assert not torch.equal(first[0], first[1])  # unseeded workers differ
        env.set_seed(3)
        seeded = _obs(env.reset())
    finally:
        env.close()
    serial = SerialEnv(2, factory)
    serial.set_seed(3)
    assert torch.equal(seeded, _obs(serial.reset()))  # the same seed chain as SerialEnv
    serial.close()
    assert not torch.equal(seeded[0], seeded[1])


def test_gymnasium_vector_envs_get_distinct_streams():
    gym = pytest.importorskip("gymnasium")
    import panama.env.gym  # noqa: F401  (registers the id)

    def obs(vec_obs):  # (2, everything) one row per sub-env
        return np.concatenate([vec_obs["spatial"].reshape(2, -1),
                               vec_obs["vector"].reshape(2, -1)], 1)

    vec = gym.make_vec("panama/Panama-v0", num_envs=2, vectorization_mode="sync", cfg=CFG)
    first, _ = vec.reset()  # seed=None: fresh entropy per sub-env
    assert not np.array_equal(obs(first)[0], obs(first)[1])
    seeded, _ = vec.reset(seed=5)  # sub-envs get 5 and 6
    again = gym.make_vec("panama/Panama-v0", num_envs=2, vectorization_mode="sync", cfg=CFG)
    replay, _ = again.reset(seed=5)
    assert np.array_equal(obs(seeded), obs(replay))
    assert not np.array_equal(obs(seeded)[0], obs(seeded)[1])
    vec.close()
    again.close()
