"""The one "D-Net for this grid" builder: build_network, bound into the env's (grid, seed) form."""

from __future__ import annotations

import pickle

from panama.env.network import default_builder
from panama.maps import GridMap
from panama.wireless import GridNetworkBuilder, WirelessConfig, build_network


def test_builder_calls_build_network_with_its_config_and_seed(small_grid, small_cfg):
    grid = GridMap(small_grid)
    own = GridNetworkBuilder(small_cfg)
    assert own(grid, 3) is build_network(grid, small_cfg, 3)  # one cached network per key
    fixed = GridNetworkBuilder(small_cfg, seed=7)
    assert fixed(grid, 3) is build_network(grid, small_cfg, 7)  # the fixed seed wins
    assert GridNetworkBuilder()(grid, 2) is build_network(grid, WirelessConfig(), 2)


def test_cache_keys_tell_configs_and_fixed_seeds_apart(small_cfg):
    default = WirelessConfig().cache_key()
    assert GridNetworkBuilder().cache_key == default
    assert default_builder(None).cache_key == default  # the env's default is the same builder
    assert GridNetworkBuilder(small_cfg).cache_key == small_cfg.cache_key() != default
    assert GridNetworkBuilder(seed=1).cache_key != GridNetworkBuilder(seed=2).cache_key
    assert GridNetworkBuilder(seed=1).cache_key != default


def test_builder_pickles(small_cfg):
    back = pickle.loads(pickle.dumps(GridNetworkBuilder(small_cfg, seed=4)))
    assert back.seed == 4 and back.cache_key == GridNetworkBuilder(small_cfg, seed=4).cache_key
