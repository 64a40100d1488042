"""D-Net: the wireless digital twin (docs/wireless.md). numpy inside; torch only at `measure()`.

Example:
    >>> net = build_network(make_map("warehouse-10-20-10-2-1"), WirelessConfig(), seed=0)
    >>> net.exposed_map()  # (H, W) float32 normalised SINR, 0 on obstacles
    >>> net.measure(pos)  # pos (..., 2) int64 (row, col) -> LinkReport on pos.device
"""

from panama.wireless.antenna import antenna_gain_dbi
from panama.wireless.budget import LinkBudget, link_budget
from panama.wireless.config import (
    AntennaConfig,
    DeploymentConfig,
    ExposureConfig,
    PathlossConfig,
    ShadowingConfig,
    SinrNormConfig,
    WirelessConfig,
)
from panama.wireless.deployment import FAMILY_LAYOUTS, default_deployment, map_family
from panama.wireless.exposure import apply_exposure
from panama.wireless.interface import LinkReport, NetworkView, NullNetwork
from panama.wireless.link import (
    KAPPA_DB,
    blackout_from_normalized,
    blackout_mask,
    cqi_from_sinr,
    noise_dbm,
    normalize_sinr,
    rate_bps,
    spectral_efficiency,
)
from panama.wireless.network import GridNetworkBuilder, WirelessNetwork, build_network
from panama.wireless.pathloss import SCENARIOS, los_probability, pathloss_db
from panama.wireless.raycast import los_and_runs
from panama.wireless.shadowing import gaussian_fields, implied_covariance
from panama.wireless.twin import NetworkTwin, ValidityWarning, get_twin

__all__ = [
    "FAMILY_LAYOUTS",
    "KAPPA_DB",
    "SCENARIOS",
    "AntennaConfig",
    "DeploymentConfig",
    "ExposureConfig",
    "GridNetworkBuilder",
    "LinkBudget",
    "LinkReport",
    "NetworkTwin",
    "NetworkView",
    "NullNetwork",
    "PathlossConfig",
    "ShadowingConfig",
    "SinrNormConfig",
    "ValidityWarning",
    "WirelessConfig",
    "WirelessNetwork",
    "antenna_gain_dbi",
    "apply_exposure",
    "blackout_from_normalized",
    "blackout_mask",
    "build_network",
    "cqi_from_sinr",
    "default_deployment",
    "gaussian_fields",
    "get_twin",
    "implied_covariance",
    "link_budget",
    "los_and_runs",
    "los_probability",
    "map_family",
    "noise_dbm",
    "normalize_sinr",
    "pathloss_db",
    "rate_bps",
    "spectral_efficiency",
]
