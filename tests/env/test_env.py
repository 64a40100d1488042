"""Episode flow, specs, seeding, resets, stages, metrics, render, factory."""

from __future__ import annotations

import functools
import pickle

import numpy as np
import pytest
import torch
from env_helpers import LEFT, RIGHT, STAY, ascii_env, fake_builder, step
from torchrl.envs.utils import check_env_specs

from panama.env import EnvConfig, PanamaEnv, make_env


@pytest.mark.parametrize("batch_size", [(), (3,)])
@pytest.mark.parametrize("network", [False, True])
def test_check_env_specs(batch_size, network):
    cfg = EnvConfig(map="random-16-16-10", num_agents=4, network=network, map_pool_size=2)
    env = PanamaEnv(cfg, batch_size=batch_size, network_builder=fake_builder)
    check_env_specs(env, seed=0)
    keys = set(env.observation_spec.keys(True, True))
    assert (("agents", "info", "sinr_db") in keys) == network
    assert (("episode", "blackout_agent_steps") in keys) == network


def test_group_map_and_shapes():
    env = PanamaEnv(EnvConfig(num_agents=5), batch_size=[2])
    assert env.group_map == {"agents": [f"agent_{i}" for i in range(5)]}
    td = env.reset()
    assert td["agents", "observation", "spatial"].shape == (2, 5, 4, 15, 15)
    assert td["agents", "observation", "vector"].shape == (2, 5, 13)
    assert td["agents", "observation", "spatial"].dtype == torch.float32
    assert env.full_action_spec["agents", "action"].shape == (2, 5)
    assert env.full_done_spec["agents", "terminated"].shape == (2, 5, 1)


def test_termination_when_all_on_goal_and_broadcast():
    env = ascii_env("....", starts=[(0, 0), (0, 3)], goals=[(0, 1), (0, 2)])
    nxt = step(env, [RIGHT, STAY])
    assert not nxt["terminated"].item()
    nxt = step(env, [STAY, LEFT])
    assert nxt["terminated"].item() and nxt["done"].item() and not nxt["truncated"].item()
    assert nxt["agents", "terminated"].all() and nxt["agents", "done"].all()
    ep = nxt["episode"]
    assert ep["success"].item() and ep["makespan"].item() == 2 and ep["length"].item() == 2
    assert ep["sum_of_costs"].item() == 1 + 2  # agent 0 arrived at t=1, agent 1 at t=2
    assert ep["isr"].item() == 1.0


def test_truncation_at_max_steps():
    env = ascii_env("....", starts=[(0, 0)], goals=[(0, 3)], max_steps=3)
    for _ in range(2):
        assert not step(env, [STAY])["done"].item()
    nxt = step(env, [STAY])
    assert nxt["truncated"].item() and not nxt["terminated"].item()
    assert nxt["agents", "truncated"].all() and not nxt["agents", "terminated"].any()
    ep = nxt["episode"]
    assert not ep["success"].item() and ep["makespan"].item() == 3
    assert ep["sum_of_costs"].item() == 3 and ep["isr"].item() == 0.0


def test_sum_of_costs_counts_latest_arrival():
    env = ascii_env("...", starts=[(0, 0)], goals=[(0, 1)], max_steps=10)
    step(env, [RIGHT])  # arrive t=1
    step(env, [RIGHT])  # leave
    nxt = step(env, [LEFT])  # arrive again t=3
    assert nxt["episode", "sum_of_costs"].item() == 3 and nxt["terminated"].item()


def test_partial_reset_only_touches_masked_envs():
    env = PanamaEnv(EnvConfig(num_agents=4, max_steps=50), batch_size=[3], seed=1)
    td = env.reset()
    for _ in range(5):
        td = env.rand_step(td)["next"]
    before = env.state.cell.clone()
    t_before = env.state.t.clone()
    reset_td = td.clone()
    reset_td["_reset"] = torch.tensor([[False], [True], [False]])
    out = env.reset(reset_td)
    assert torch.equal(env.state.cell[[0, 2]], before[[0, 2]])
    assert env.state.t.tolist() == [t_before[0].item(), 0, t_before[2].item()]
    assert out["episode", "length"].squeeze(-1).tolist() == env.state.t.tolist()


def test_rollout_auto_resets_done_envs():
    env = PanamaEnv(EnvConfig(num_agents=2, max_steps=4), batch_size=[2])
    ro = env.rollout(10, break_when_any_done=False)
    lengths = ro["next", "episode", "length"][:, :, 0]
    assert lengths[0].tolist() == [1, 2, 3, 4, 1, 2, 3, 4, 1, 2]


def _trajectory(env, seed, steps=30):
    env.set_seed(seed)
    td = env.reset()
    rng = np.random.default_rng(123)
    cells, rewards = [], []
    for _ in range(steps):
        td["agents", "action"] = torch.as_tensor(rng.integers(0, 5, size=(2, 6)))
        nxt = env.step(td)["next"]
        cells.append(env.state.cell.clone())
        rewards.append(nxt["agents", "reward"].clone())
        td = nxt
        if nxt["done"].any():
            td = env.reset(nxt.set("_reset", nxt["done"].clone()))
    return torch.stack(cells), torch.stack(rewards)


def test_same_seed_same_actions_same_trajectory():
    cfg = EnvConfig(map="random-16-16-10", num_agents=6, max_steps=12, map_pool_size=3)
    a = _trajectory(PanamaEnv(cfg, batch_size=[2], seed=5), seed=7)
    b = _trajectory(PanamaEnv(cfg, batch_size=[2], seed=99), seed=7)
    c = _trajectory(PanamaEnv(cfg, batch_size=[2], seed=5), seed=8)
    assert torch.equal(a[0], b[0]) and torch.equal(a[1], b[1])
    assert not torch.equal(a[0], c[0])


def test_pool_is_seeded_and_sized():
    cfg = EnvConfig(map="random-16-16-10", num_agents=2, map_pool_size=3)
    e1, e2 = PanamaEnv(cfg, seed=1), PanamaEnv(cfg, seed=1)
    assert len(e1.pool) == 3
    assert [g.content_hash for g in e1.pool] == [g.content_hash for g in e2.pool]
    e2.set_seed(2)
    assert [g.content_hash for g in e1.pool] != [g.content_hash for g in e2.pool]


def test_swap_fraction_plants_swapped_pairs():
    env = PanamaEnv(EnvConfig(num_agents=6, swap_fraction=1.0), batch_size=[2])
    env.reset()
    s = env.state
    assert torch.equal(s.cell[:, 0::2], s.goal[:, 1::2])
    assert torch.equal(s.cell[:, 1::2], s.goal[:, 0::2])


def test_explicit_starts_and_goals_from_config():
    cfg = EnvConfig(map="empty-8-8", num_agents=2, starts=[[0, 0], [7, 7]], goals=[[7, 7], [0, 0]])
    env = PanamaEnv(cfg, batch_size=[2])
    env.reset()
    assert env.state.cell.tolist() == [[0, 63], [0, 63]]
    with pytest.raises(ValueError, match="together"):
        EnvConfig(starts=[[0, 0]])


def test_scenario_first_n_agents(movingai_dir):
    from panama.maps import load_scenario

    scen_path = movingai_dir / "scen" / "random-32-32-10-random-1.scen"
    cfg = EnvConfig(map=str(movingai_dir / "maps" / "random-32-32-10.map"),
                    scenario=str(scen_path), num_agents=10)
    env = PanamaEnv(cfg)
    env.reset()
    scen = load_scenario(scen_path).first(10)
    w = env.width
    assert env.state.cell[0].tolist() == (scen.starts[:, 0] * w + scen.starts[:, 1]).tolist()
    assert env.state.goal[0].tolist() == (scen.goals[:, 0] * w + scen.goals[:, 1]).tolist()


def test_set_stage_max_steps_and_map_change():
    env = PanamaEnv(EnvConfig(num_agents=2, max_steps=100), batch_size=[2])
    td = env.reset()
    assert env.set_stage(2).max_steps == 2 and env.max_steps == 2
    td = env.rand_step(td)["next"]
    assert env.rand_step(td)["next", "truncated"].all()
    with pytest.raises(ValueError, match="new PanamaEnv"):
        env.set_stage(num_agents=3)
    env.set_stage(map="room-32-32-4", max_steps=100)
    td = env.reset()
    assert env.pool[0].name.startswith("room") or env.pool[0].shape == (32, 32)
    assert env.rand_step(td)["next", "truncated"].sum() == 0


def test_set_stage_map_change_truncates_running_episodes():
    env = PanamaEnv(EnvConfig(num_agents=2, max_steps=100), batch_size=[2])
    td = env.reset()
    old = [g.content_hash for g in env.pool]
    env.set_stage(map="random-32-32-20")
    nxt = env.rand_step(td)["next"]
    assert nxt["done"].all()
    env.reset()
    assert [g.content_hash for g in env.pool] != old


def test_make_env_is_picklable_partial():
    factory = functools.partial(make_env, EnvConfig(num_agents=3), batch_size=[2], seed=4)
    env = pickle.loads(pickle.dumps(factory))()
    assert env.batch_size == (2,) and env.num_agents == 3


def test_render_frame():
    env = ascii_env("...\n.#.", starts=[(0, 0)], goals=[(1, 2)])
    img = env.render(scale=6)
    assert img.shape == (12, 18, 3) and img.dtype == np.uint8
    assert (img[6:12, 6:12] == [40, 40, 48]).all()  # the obstacle cell
    net = ascii_env("...\n.#.", starts=[(0, 0)], goals=[(1, 2)], network=True,
                    network_builder=fake_builder)
    assert not np.array_equal(net.render(scale=6), img)


def test_network_metrics_from_fake_view():
    env = ascii_env("....", starts=[(0, 0)], goals=[(0, 3)], network=True,
                    network_builder=fake_builder, max_steps=5)
    sinr = []
    for _ in range(3):
        nxt = step(env, [RIGHT])
        sinr.append(nxt["agents", "info", "sinr_db"].item())
    assert sinr == pytest.approx([10.0, 20.0, 30.0])  # columns 1..3: x = 2/4, 3/4, 4/4
    ep = nxt["episode"]
    assert ep["mean_sinr_db"].item() == pytest.approx(20.0)
    assert ep["min_sinr_db"].item() == pytest.approx(10.0)
    assert ep["blackout_agent_steps"].item() == 0
    sp = nxt["agents", "observation", "spatial"]
    assert sp[0, 3, 2, 2].item() == pytest.approx(1.0)  # own cell, column 3


def test_import_does_not_pull_heavy_modules():
    import subprocess
    import sys

    code = ("import sys, panama.env; bad = [m for m in ('matplotlib', 'hydra', 'wandb', "
            "'gymnasium', 'panama.wireless.config') if m in sys.modules]; print(bad)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_config_validation():
    with pytest.raises(ValueError, match="num_agents"):
        EnvConfig(num_agents=0)
    with pytest.raises(ValueError, match="swap_fraction"):
        EnvConfig(swap_fraction=1.5)
    with pytest.raises(ValueError, match="fov_radius"):
        EnvConfig(fov_radius=0)
    assert EnvConfig().view_size == 15 and EnvConfig().vector_size == 13


def test_real_dnet_network_on():
    pytest.importorskip("panama.wireless")
    from panama.wireless import build_network  # noqa: F401

    cfg = EnvConfig(map="random-16-16-10", num_agents=3, network=True, map_pool_size=1)
    env = PanamaEnv(cfg, batch_size=[2])
    check_env_specs(env, seed=0)
    exposed = env.links.exposed
    assert exposed.shape == (1, 16, 16) and exposed.min() >= 0 and exposed.max() <= 1
    td = env.rollout(3)
    assert td["next", "agents", "info", "sinr_db"].shape == (2, 3, 3)


def test_network_builds_warn_about_validity_once_per_process():
    import warnings

    from panama.wireless import ValidityWarning, twin

    twin._WARNED.clear()
    cfg = EnvConfig(map="random-16-16-10", num_agents=2, network=True, map_pool_size=2)
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        PanamaEnv(cfg, seed=0)
        PanamaEnv(cfg, seed=1)
    assert len([w for w in rec if w.category is ValidityWarning]) == 1


def test_config_is_an_omegaconf_structured_config():
    omegaconf = pytest.importorskip("omegaconf")
    base = omegaconf.OmegaConf.structured(EnvConfig)
    merged = omegaconf.OmegaConf.merge(base, {"num_agents": 4, "reward": {"goal": 3.0},
                                              "map": "room-32-32-4"})
    cfg = omegaconf.OmegaConf.to_object(merged)
    assert isinstance(cfg, EnvConfig) and cfg.num_agents == 4 and cfg.reward.goal == 3.0
    with pytest.raises(ValueError, match="wireless"):
        EnvConfig(wireless=3)


def test_torchrl_collector_runs_with_partial_resets():
    from torchrl.collectors import Collector

    factory = functools.partial(make_env, EnvConfig(num_agents=3, max_steps=5), batch_size=[4])
    collector = Collector(factory, policy=None, frames_per_batch=48, total_frames=96)
    batches = list(collector)
    collector.shutdown()
    assert len(batches) == 2 and batches[0].batch_size == (4, 12)
    lengths = batches[0]["next", "episode", "length"][..., 0]
    assert lengths.max() == 5 and (lengths[:, 5] == 1).all()  # auto-reset after truncation
