"""Default deployments per map family make the network matter (docs/wireless.md "Decisions")."""

from __future__ import annotations

import numpy as np
import pytest

from panama.maps import make_map
from panama.wireless import FAMILY_LAYOUTS, WirelessConfig, default_deployment, get_twin, map_family


@pytest.mark.parametrize(
    ("name", "family"),
    [
        ("warehouse-10-20-10-2-1", "warehouse"),
        ("random-32-32-10-s3", "random"),
        ("room-32-32-4", "room"),
        ("empty-32-32", "empty"),
        ("maze-32-32-2-s0", "maze"),
        ("den312d", "den"),
        ("/some/dir/Berlin_1_256.map", "generic"),
        ("grid", "generic"),
    ],
)
def test_family_from_name(name: str, family: str) -> None:
    assert map_family(name) == family


def test_every_family_has_a_layout_outside_the_map() -> None:
    for family in FAMILY_LAYOUTS:
        name = "x" if family == "generic" else f"{family}-32-32"
        dep = default_deployment(np.zeros((32, 48), dtype=bool), name)
        assert dep.num_sites >= 2 and dep.sector_boresights_deg == [30.0, 150.0, 270.0]
        for x, y in dep.sites:
            assert not (0.0 <= x <= 48.0 and 0.0 <= y <= 32.0), (family, x, y)


def test_generic_layout_scales_with_map_size() -> None:
    small = default_deployment(np.zeros((32, 32), dtype=bool), "grid")
    big = default_deployment(np.zeros((300, 300), dtype=bool), "grid")
    assert abs(big.sites[0][0]) > abs(small.sites[0][0])
    half = default_deployment(np.zeros((32, 32), dtype=bool), "grid", cell_size_m=0.5)
    assert half.cell_size_m == 0.5 and half.sites[1][0] == pytest.approx(8.0)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_warehouse_default_blackout_and_spread(seed: int) -> None:
    twin = get_twin(make_map("warehouse-10-20-10-2-1"), WirelessConfig(), seed)
    s = twin.summary()
    assert 0.02 <= s["blackout_share"] <= 0.30, s
    assert s["spread_db"] >= 10.0, s
    assert twin.deployment.num_sites == 3


@pytest.mark.parametrize(
    "name", ["random-32-32-10", "random-32-32-20", "room-32-32-4", "maze-32-32-2"]
)
def test_32x32_defaults_give_spread(name: str) -> None:
    twin = get_twin(make_map(name, seed=0), WirelessConfig(), 0)
    s = twin.summary()
    assert s["spread_db"] >= 10.0, s
    assert s["blackout_share"] <= 0.30, s
