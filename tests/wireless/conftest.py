"""Small maps and configs shared by the wireless tests."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from panama.wireless import DeploymentConfig, WirelessConfig


@pytest.fixture(autouse=True)
def _quiet_validity_warning():
    """The one-time 35 m "outside UMi validity" warning is tested on its own."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="path-loss scenario")
        yield


@pytest.fixture()
def small_grid() -> np.ndarray:
    """(24, 36) bool with a few walls, seeded."""
    rng = np.random.default_rng(5)
    blocked = rng.random((24, 36)) < 0.12
    blocked[10, 5:30] = True
    blocked[10, 17] = False
    return blocked


@pytest.fixture()
def small_cfg() -> WirelessConfig:
    return WirelessConfig(deployment=DeploymentConfig(sites=[[-150.0, 12.0], [18.0, -150.0]]))
