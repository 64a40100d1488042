"""Observation crops (with off-map padding), vector features and intentions."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from env_helpers import (
    RIGHT,
    STAY,
    ascii_env,
    fake_builder,
    reference_observation,
    step,
)

from panama.env import EnvConfig, PanamaEnv
from panama.planning import distance_fields, next_cells

MAP = """
..#..
.....
#....
"""


def test_crop_with_off_map_padding_exact():
    env = ascii_env(MAP, starts=[(0, 0), (2, 4)], goals=[(2, 1), (0, 0 + 1)], fov_radius=2)
    spatial = env._output(step=None)["agents", "observation", "spatial"]
    assert spatial.shape == (2, 4, 5, 5)
    obst = spatial[0, 0].int().tolist()
    # agent 0 at (0, 0): two rows and two columns off the map are blocked
    assert obst == [[1, 1, 1, 1, 1],
                    [1, 1, 1, 1, 1],
                    [1, 1, 0, 0, 1],
                    [1, 1, 0, 0, 0],
                    [1, 1, 1, 0, 0]]
    assert spatial[1, 0].int().tolist() == [[1, 0, 0, 1, 1],
                                            [0, 0, 0, 1, 1],
                                            [0, 0, 0, 1, 1],
                                            [1, 1, 1, 1, 1],
                                            [1, 1, 1, 1, 1]]
    # channel 1 shows the other agent, never the observer itself
    assert spatial[0, 1].sum() == 0 and spatial[1, 1].sum() == 0
    assert spatial[:, 3].abs().sum() == 0  # network off: SINR channel is zero


def test_other_agents_channel():
    env = ascii_env(MAP, starts=[(1, 1), (1, 2)], goals=[(1, 4), (1, 0)], fov_radius=2)
    sp = env._output(step=None)["agents", "observation", "spatial"]
    assert sp[0, 1].nonzero().tolist() == [[2, 3]]
    assert sp[1, 1].nonzero().tolist() == [[2, 1]]


def test_vector_features_exact():
    env = ascii_env(MAP, starts=[(1, 0)], goals=[(1, 3)], waypoints=4, fov_radius=2)
    vec = env._output(step=None)["agents", "observation", "vector"][0]
    s = 1.0 / 5  # 1 / max(H, W)
    # goal offset (0, 3), not on goal, then planned cells (1,1) (1,2) (1,3) (1,3 padded)
    expected = [0, 3 * s, 0.0, 0, s, 0, 2 * s, 0, 3 * s, 0, 3 * s]
    assert vec.shape == (3 + 2 * 4,)
    assert np.allclose(vec.numpy(), expected)
    for _ in range(3):
        step(env, [RIGHT])
    vec = env._output(step=None)["agents", "observation", "vector"][0]
    assert np.allclose(vec.numpy(), [0, 0, 1.0] + [0] * 8)


def test_planned_path_matches_planning_next_cells():
    env = PanamaEnv(EnvConfig(map="random-32-32-10", num_agents=16, waypoints=5), batch_size=[3])
    env.reset()
    s = env.state
    for b in range(3):
        grid = env.pool[int(s.map_id[b])]
        goals = np.stack(np.divmod(s.goal[b].numpy(), env.width), -1)
        pos = np.stack(np.divmod(s.cell[b].numpy(), env.width), -1)
        ref = next_cells(distance_fields(grid, goals), pos, 5)
        got = np.stack(np.divmod(s.plan[b].numpy(), env.width), -1)
        assert np.array_equal(got, ref)


def test_intentions_visible_only_to_lower_priority_agents():
    # corridor: agent 0 (d=1, high priority) plans (0,2)->(0,3); agent 1 (d=3) at (0,0)
    env = ascii_env("....\n....", starts=[(0, 1), (1, 0)], goals=[(0, 2), (1, 3)],
                    fov_radius=2, comm_steps=2)
    assert env.state.rank[0].tolist() == [0, 1]
    sp = env._output(step=None)["agents", "observation", "spatial"]
    # agent 1 at (1, 0) sees agent 0's planned cells (0, 2) and (0, 2) (padded with the goal)
    assert sp[1, 2].nonzero().tolist() == [[1, 4]]
    # agent 0 sees nothing: agent 1 has a lower priority
    assert sp[0, 2].sum() == 0


def test_intentions_respect_comm_range():
    text = "." * 12
    # agent 0 (high priority) at (0, 7) heads left; agent 1 far away at (0, 0)
    starts, goals = [(0, 7), (0, 0)], [(0, 6), (0, 11)]
    near = ascii_env(text, starts, goals, fov_radius=3, comm_steps=1, comm_range_factor=3.0)
    far = ascii_env(text, starts, goals, fov_radius=3, comm_steps=1, comm_range_factor=1.0)
    sp_near = near._output(step=None)["agents", "observation", "spatial"]
    sp_far = far._output(step=None)["agents", "observation", "spatial"]
    assert near.observer.exact_by_rank and not far.observer.exact_by_rank
    # (0, 6) is 6 columns from agent 1: outside its window (r=3) either way
    assert sp_near[1, 2].sum() == 0 and sp_far[1, 2].sum() == 0
    starts = [(0, 4), (0, 0)]
    goals = [(0, 3), (0, 11)]
    near = ascii_env(text, starts, goals, fov_radius=3, comm_steps=1, comm_range_factor=3.0)
    far = ascii_env(text, starts, goals, fov_radius=3, comm_steps=1, comm_range_factor=1.0)
    # (0, 3) is in agent 1's window, but agent 0 (distance 4 > R = 3) is out of range when far
    assert near._output(step=None)["agents", "observation", "spatial"][1, 2].sum() == 1
    assert far._output(step=None)["agents", "observation", "spatial"][1, 2].sum() == 0


@pytest.mark.parametrize("factor", [2.0, 1.0, 0.5])
@pytest.mark.parametrize("network", [False, True])
@pytest.mark.parametrize("reuse", [True, False])
def test_spatial_matches_naive_reference(factor, network, reuse):
    cfg = EnvConfig(map="random-10-12-25", num_agents=12, fov_radius=3, comm_steps=3,
                    comm_range_factor=factor, network=network, map_pool_size=2, max_steps=500)
    env = PanamaEnv(cfg, batch_size=[2], network_builder=fake_builder)
    env.observer._ring.enabled = reuse
    td = env.reset()
    rng = np.random.default_rng(1)
    for t in range(12):
        sp = td["agents", "observation", "spatial"].numpy()
        s = env.state
        for b in range(2):
            m = int(s.map_id[b])
            sinr = (env.links.exposed[m].numpy() if network else np.zeros(env.pool[m].shape))
            ref = reference_observation(env.pool[m].blocked, sinr, s.cell[b].numpy(),
                                        s.plan[b].numpy(), s.rank[b].numpy(), 3, 3,
                                        cfg.comm_range)
            np.testing.assert_allclose(sp[b], ref, err_msg=f"t={t} env={b}")
        td["agents", "action"] = torch.as_tensor(rng.integers(0, 5, size=(2, 12)))
        td = env.step(td)["next"]


def test_stay_keeps_observation():
    env = ascii_env(MAP, starts=[(1, 1)], goals=[(1, 4)], fov_radius=2)
    a = env._output(step=None)["agents", "observation", "spatial"].clone()
    b = step(env, [STAY])["agents", "observation", "spatial"]
    assert torch.equal(a, b)


def test_buffer_ring_reuses_only_unreferenced_buffers():
    from panama.env.observer import BufferRing

    ring = BufferRing(size=4)
    a = ring.take((2, 3), torch.float32, torch.device("cpu"))
    ptr = a.data_ptr()
    b = ring.take((2, 3), torch.float32, torch.device("cpu"))
    assert b.data_ptr() != ptr  # a is still held
    del a
    c = ring.take((2, 3), torch.float32, torch.device("cpu"))
    assert c.data_ptr() == ptr  # a was dropped: reused
    view = c.view(6)
    del c
    assert ring.take((2, 3), torch.float32, torch.device("cpu")).data_ptr() != ptr  # view held
    del view
    arr = ring.take((2, 3), torch.float32, torch.device("cpu")).numpy()
    assert ring.take((2, 3), torch.float32, torch.device("cpu")).data_ptr() != \
        arr.__array_interface__["data"][0]


def test_rollout_observations_are_not_overwritten():
    env = PanamaEnv(EnvConfig(num_agents=4, max_steps=100), batch_size=[2])
    td = env.reset()
    kept = []
    for _ in range(8):
        td = env.rand_step(td)["next"]
        kept.append((td["agents", "observation", "spatial"], td["agents", "observation",
                                                                "spatial"].clone()))
    for live, copy in kept:
        assert torch.equal(live, copy)


def test_cost_to_go_channel_exact():
    # agent 0 at (0, 0) with goal (2, 1): distances 3 at (0, 0), 2 at (0, 1) and (1, 0), 1 at
    # (1, 1) and (2, 2), 0 at the goal; value 0.5 + 0.5 * clip((3 - d) / r, -1, 1) with r = 2
    env = ascii_env(MAP, starts=[(0, 0), (2, 4)], goals=[(2, 1), (0, 1)], fov_radius=2,
                    cost_to_go=True)
    spatial = env._output(step=None)["agents", "observation", "spatial"]
    assert spatial.shape == (2, 5, 5, 5)
    assert spatial[0, 4].tolist() == [[0, 0, 0, 0, 0],
                                      [0, 0, 0, 0, 0],
                                      [0, 0, 0.5, 0.75, 0],  # (0, 2) is an obstacle
                                      [0, 0, 0.75, 1.0, 0.75],
                                      [0, 0, 0, 1.0, 1.0]]  # (2, 0) is an obstacle
    plain = ascii_env(MAP, starts=[(0, 0), (2, 4)], goals=[(2, 1), (0, 1)], fov_radius=2)
    assert torch.equal(spatial[:, :4], plain._output(step=None)["agents", "observation",
                                                                "spatial"])
    assert env.observation_spec["agents", "observation", "spatial"].shape == (2, 5, 5, 5)
    assert EnvConfig(cost_to_go=True).observation_shape.spatial == (5, 15, 15)
