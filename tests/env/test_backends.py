"""The compiled CPU move phase (kernels.py) and the torch ops give identical TensorDicts."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from tensordict import TensorDictBase
from test_properties import random_world
from torchrl.envs.utils import step_mdp

from panama.env import EnvConfig, FixedInstances, PanamaEnv, make_env
from panama.maps import GridMap


def assert_same(x: TensorDictBase, y: TensorDictBase) -> None:
    kx, ky = set(x.keys(True, True)), set(y.keys(True, True))
    assert kx == ky
    diff = [k for k in kx if x[k].dtype != y[k].dtype or not torch.equal(x[k], y[k])]
    assert not diff, f"backends differ on {diff}"


def play_both(make, actions_of, steps: int) -> int:
    """Step a torch-backend and a compiled-backend env side by side; returns the resets done."""
    envs = [make("torch"), make("compiled")]
    assert [e.backend for e in envs] == ["torch", "compiled"]
    tds = [e.reset() for e in envs]
    assert_same(*tds)
    resets = 0
    for t in range(steps):
        action = actions_of(t)
        outs = []
        for env, td in zip(envs, tds, strict=True):
            td["agents", "action"] = action.clone()
            outs.append(env.step(td))
        assert_same(*outs)
        assert torch.equal(envs[0].observer.dynamic, envs[1].observer.dynamic)
        for name in envs[0].state.field_names():
            a, b = getattr(envs[0].state, name), getattr(envs[1].state, name)
            assert a.dtype == b.dtype and torch.equal(a, b), name
        tds = [step_mdp(o) for o in outs]
        if tds[0]["done"].any():
            resets += 1
            tds = [e.reset(td.set("_reset", td["done"].clone()))
                   for e, td in zip(envs, tds, strict=True)]
            assert_same(*tds)
    return resets


@settings(deadline=None, suppress_health_check=[HealthCheck.too_slow], max_examples=40)
@given(st.integers(0, 2**32 - 1), st.integers(1, 3), st.sampled_from([0.5, 2.0]))
def test_backends_identical_on_random_worlds(seed, batch, comm_factor):
    # comm factor 0.5 puts intentions on the pairwise path, 2.0 on the rank layer
    rng, blocked, starts, goals = random_world(seed, max_side=7, max_agents=6)
    grid, n = GridMap(blocked), len(starts)
    cfg = EnvConfig(num_agents=n, fov_radius=2, waypoints=3, comm_steps=2, max_steps=12,
                    comm_range_factor=comm_factor)
    acts = torch.as_tensor(rng.integers(0, 5, size=(30, batch, n)))
    play_both(lambda b: PanamaEnv(cfg, batch_size=[batch], backend=b, seed=0,
                                  generator=FixedInstances(grid, starts, goals)),
              lambda t: acts[t], 30)


@pytest.mark.parametrize(("family", "agents", "batch"),
                         [("empty-8-8", 24, 4), ("random-32-32-10", 64, 2), ("room-32-32-4", 16, 3)])
def test_backends_identical_in_crowds(family, agents, batch):
    # dense crowds: swaps, vertex conflicts, chains and rotations every step; episodes end and reset
    cfg = EnvConfig(map=family, num_agents=agents, max_steps=20, swap_fraction=0.5)
    gen = torch.Generator().manual_seed(7)
    acts = torch.randint(0, 5, (60, batch, agents), generator=gen)
    resets = play_both(lambda b: PanamaEnv(cfg, batch_size=[batch], seed=3, backend=b),
                       lambda t: acts[t], 60)
    assert resets >= 2


def test_backends_identical_with_the_network_on():
    cfg = EnvConfig(map="random-32-32-10", num_agents=8, max_steps=10, network=True,
                    map_pool_size=2)
    acts = torch.as_tensor(np.random.default_rng(0).integers(0, 5, size=(25, 2, 8)))
    play_both(lambda b: PanamaEnv(cfg, batch_size=[2], backend=b, seed=0), lambda t: acts[t], 25)


def test_backend_choice():
    cfg = EnvConfig(map="empty-8-8", num_agents=2)
    assert PanamaEnv(cfg).backend == "compiled"  # the CPU default
    assert PanamaEnv(cfg, backend="torch").backend == "torch"
    assert make_env(cfg, backend="torch").backend == "torch"
    with pytest.raises(ValueError, match="backend must be 'auto', 'torch' or 'compiled'"):
        PanamaEnv(cfg, backend="numba")
    with pytest.raises(ValueError, match="runs on CPU only"):
        PanamaEnv(cfg, device="meta", backend="compiled")


@pytest.mark.parametrize("network", [False, True])
def test_fast_partial_reset_equals_torchrl_merge(network):
    # the partial reset without TorchRL's where-merge gives exactly what the merge gives
    cfg = EnvConfig(map="random-32-32-10", num_agents=6, max_steps=50, network=network,
                    map_pool_size=2)
    envs = [PanamaEnv(cfg, batch_size=[5], seed=11) for _ in range(2)]
    envs[1].fast_partial_reset = False
    tds = [e.reset() for e in envs]
    gen = torch.Generator().manual_seed(0)
    for t in range(12):
        action = torch.randint(0, 5, (5, 6), generator=gen)
        for i, (env, td) in enumerate(zip(envs, tds, strict=True)):
            td["agents", "action"] = action.clone()
            tds[i] = step_mdp(env.step(td), keep_other=True, exclude_action=False)
        if t % 3 == 2:
            mask = torch.zeros(5, 1, dtype=torch.bool)
            mask[[1, 3] if t % 2 else [4]] = True
            tds = [e.reset(td.set("_reset", mask.clone())) for e, td in zip(envs, tds, strict=True)]
            assert "_reset" not in tds[0]
            rows = mask.squeeze(-1)
            assert not tds[0]["agents", "action"][rows].any()  # zero-padded, as TorchRL does
            assert (tds[0]["episode", "length"][rows] == 0).all()
        assert_same(*tds)


def test_partial_reset_through_a_transformed_env():
    # TransformedEnv calls _reset directly: the env must hand it the full batch
    from torchrl.envs import StepCounter, TransformedEnv

    cfg = EnvConfig(map="random-32-32-10", num_agents=4, max_steps=50)
    env = TransformedEnv(PanamaEnv(cfg, batch_size=[3], seed=2), StepCounter())
    td = env.reset()
    td["agents", "action"] = torch.zeros(3, 4, dtype=torch.int64)
    td = step_mdp(env.step(td))
    before = td["agents", "observation", "spatial"].clone()
    mask = torch.tensor([[False], [True], [False]])
    td = env.reset(td.set("_reset", mask))
    assert td["agents", "observation", "spatial"].shape == (3, 4, 4, 15, 15)
    assert torch.equal(td["agents", "observation", "spatial"][[0, 2]], before[[0, 2]])
    assert td["step_count"].squeeze(-1).tolist() == [1, 0, 1]


def test_a_dropped_env_frees_its_tables():
    # the compiled path caches numpy views per env, so dropping the env frees its path tables
    import gc
    import weakref

    env = PanamaEnv(EnvConfig(map="random-32-32-10", num_agents=4), batch_size=[2])
    td = env.reset()
    td["agents", "action"] = torch.ones(2, 4, dtype=torch.int64)
    env.step(td)
    paths = weakref.ref(env.state.paths)
    del env, td
    gc.collect()
    assert paths() is None


@pytest.mark.parametrize("fast", [True, False])
def test_auto_reset_keeps_the_finished_step_intact(fast):
    # step_and_maybe_reset: the reset must not write into the "next" entries of the step that
    # just ended (they are the terminal transition a collector stores)
    cfg = EnvConfig(map="random-32-32-10", num_agents=4, max_steps=3)
    env = PanamaEnv(cfg, batch_size=[3], seed=5)
    env.fast_partial_reset = fast
    td = env.reset()
    gen = torch.Generator().manual_seed(1)
    for t in range(3):
        td["agents", "action"] = torch.randint(0, 5, (3, 4), generator=gen)
        if t == 2:
            env.state.t = torch.tensor([2, 0, 0])  # only env 0 reaches max_steps
        out, td = env.step_and_maybe_reset(td)
    nxt = out["next"]
    assert nxt["done"].squeeze(-1).tolist() == [True, False, False]
    assert nxt["episode", "length"].squeeze(-1).tolist() == [3, 1, 1]
    assert nxt["agents", "done"][0].all() and not nxt["agents", "done"][1:].any()
    assert td["episode", "length"].squeeze(-1).tolist() == [0, 1, 1]  # the new episode
    assert not td["done"].any()
    # the running envs continue from the step's observation; the reset env starts afresh
    spatial = ("agents", "observation", "spatial")
    assert torch.equal(td[spatial][1:], nxt[spatial][1:])
    assert torch.equal(td["agents", "action"][1:], out["agents", "action"][1:])
    assert not td["agents", "action"][0].any()
