"""The layout transforms: their specs hold, their values are the env's own observation
rearranged, and TorchRL's stock multi-agent models read them."""

from __future__ import annotations

import pytest
import torch
from tensordict.nn import TensorDictModule
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import check_env_specs
from torchrl.modules import MultiAgentConvNet, MultiAgentMLP

from panama import keys
from panama.env import EnvConfig, PanamaEnv
from panama.env.layouts import LAYOUTS, channels_last, flat_observation, layout_transform

CFG = EnvConfig(map="random-16-16-10", num_agents=3, max_steps=6, fov_radius=2, waypoints=1,
                map_pool_size=1, seed=0)


def _env(transform=None, batch_size=(2,)):
    env = PanamaEnv(CFG, batch_size=batch_size)
    return env if transform is None else TransformedEnv(env, transform)


@pytest.mark.parametrize("batch_size", [(), (2,)])
def test_flat_layout(batch_size):
    env = _env(flat_observation(), batch_size)
    check_env_specs(env, seed=0)
    obs_keys = set(env.observation_spec[keys.OBSERVATION].keys())
    assert obs_keys == {"flat"}
    ref = _env(batch_size=batch_size).reset(seed=3)
    td = env.reset(seed=3)
    want = torch.cat([ref[keys.SPATIAL].flatten(-3), ref[keys.VECTOR]], -1)
    assert td[keys.FLAT].shape == (*batch_size, 3, 4 * 5 * 5 + 5)
    assert torch.equal(td[keys.FLAT], want)


def test_channels_last_layout():
    env = _env(channels_last())
    check_env_specs(env, seed=0)
    assert set(env.observation_spec[keys.OBSERVATION].keys()) == {"spatial_hwc", "vector"}
    ref, td = _env().reset(seed=3), env.reset(seed=3)
    assert td[keys.SPATIAL_HWC].shape == (2, 3, 5, 5, 4)
    assert torch.equal(td[keys.SPATIAL_HWC], ref[keys.SPATIAL].permute(0, 1, 3, 4, 2))


def test_stock_models_read_each_layout():
    flat_env = _env(flat_observation())
    mlp = MultiAgentMLP(flat_env.observation_spec[keys.FLAT].shape[-1], 5, n_agents=3,
                        centralized=False, share_params=True, depth=1, num_cells=16)
    td = TensorDictModule(mlp, [keys.FLAT], [(keys.AGENTS, "logits")])(flat_env.reset())
    assert td[keys.AGENTS, "logits"].shape == (2, 3, 5)
    # the env's own (*B, N, C, V, V) window is what MultiAgentConvNet expects
    cnn = MultiAgentConvNet(n_agents=3, centralized=False, share_params=True, num_cells=[8],
                            kernel_sizes=3)
    assert cnn(_env().reset()[keys.SPATIAL]).shape[:2] == (2, 3)
    # a CNN that reads (H, W, C) images, as BenchMARL's Cnn does (it permutes to C, H, W)
    hwc = _env(channels_last()).reset()[keys.SPATIAL_HWC]
    assert cnn(hwc.permute(0, 1, 4, 2, 3)).shape[:2] == (2, 3)


def test_layout_registry():
    assert set(LAYOUTS) == {"nested", "flat", "channels_last"}
    assert layout_transform("nested") is None
    with pytest.raises(ValueError, match="unknown observation layout"):
        layout_transform("hwc")
