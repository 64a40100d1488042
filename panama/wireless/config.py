"""Typed configuration of D-Net, defaults from docs/wireless.md §7.

The dataclasses are plain (not frozen) so Hydra/OmegaConf can merge overrides into them; the twin
never writes into them. Lists rather than tuples for the same reason (OmegaConf has no nested
tuples). `__post_init__` rejects bad values with a ValueError naming the field
(``panama.utils.validate``).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

from panama.utils.validate import require_in, require_int, require_number, require_range
from panama.wireless.link import CQI_THRESHOLDS_DB, KAPPA_DB, RATE_TABLES, SINR_RANGE_DB
from panama.wireless.pathloss import SCENARIOS

LOS_MODES = ("raycast", "all_los", "all_nlos", "stochastic")
EXPOSURE_MODES = ("full", "quantized", "coarse")
SINR_NORM_MODES = ("fixed", "minmax")


def _coerce(value: Any, cls: type) -> Any:
    """Let plain dicts (e.g. from YAML without a schema) stand in for nested configs."""
    return cls(**value) if isinstance(value, Mapping) else value


@dataclass
class DeploymentConfig:
    """Where the cells are: tri-sector sites in metres over the grid.

    Coordinates: cell (row, col) has its centre at x = (col + 0.5)·cell_size_m,
    y = (row + 0.5)·cell_size_m; x grows with the column, y with the row (downward on the usual
    picture). Azimuths and boresights are measured from +x toward +y.

    Attributes:
        sites: (x_m, y_m) of each site; may lie outside the map.
        sector_boresights_deg: boresight azimuth of each sector of every site.
        cell_size_m: edge length of one grid cell.
    """

    # list[Any], not list[list[float]]: OmegaConf rejects YAML ints inside nested float lists.
    sites: list[Any] = field(default_factory=list)
    sector_boresights_deg: list[float] = field(default_factory=lambda: [30.0, 150.0, 270.0])
    cell_size_m: float = 1.0

    def __post_init__(self) -> None:
        owner = "DeploymentConfig"
        if len(self.sites) == 0:
            raise ValueError(f"{owner}.sites must list at least one (x_m, y_m) site, got none")
        for i, site in enumerate(self.sites):
            if isinstance(site, str) or not hasattr(site, "__len__") or len(site) != 2:
                raise ValueError(f"{owner}.sites[{i}] must be (x_m, y_m), got {site!r}")
            for v in site:
                require_number(f"{owner}.sites[{i}]", v)
        if len(self.sector_boresights_deg) == 0:
            raise ValueError(f"{owner}.sector_boresights_deg must list at least one sector")
        for i, b in enumerate(self.sector_boresights_deg):
            require_number(f"{owner}.sector_boresights_deg[{i}]", b)
        require_number(f"{owner}.cell_size_m", self.cell_size_m, positive=True)
        # Canonical floats, so equal layouts give equal cache keys whatever their spelling.
        self.sites = [[float(x), float(y)] for x, y in self.sites]
        self.sector_boresights_deg = [float(b) for b in self.sector_boresights_deg]

    @property
    def num_sites(self) -> int:
        return len(self.sites)

    @property
    def num_sectors(self) -> int:
        return len(self.sites) * len(self.sector_boresights_deg)


@dataclass
class AntennaConfig:
    """3GPP sector pattern (docs/wireless.md §2): paper G_max/φ3dB/θ3dB/tilt, TR 36.814 A_m and SLA_v."""

    g_max_dbi: float = 17.0
    phi3_deg: float = 65.0
    theta3_deg: float = 10.0
    tilt_deg: float = 8.0
    am_db: float = 25.0
    slav_db: float = 20.0

    def __post_init__(self) -> None:
        for name in ("g_max_dbi", "tilt_deg"):
            require_number(f"AntennaConfig.{name}", getattr(self, name))
        for name in ("phi3_deg", "theta3_deg"):
            require_number(f"AntennaConfig.{name}", getattr(self, name), positive=True)
        for name in ("am_db", "slav_db"):
            require_number(f"AntennaConfig.{name}", getattr(self, name), nonneg=True)


@dataclass
class PathlossConfig:
    """Scenario switch (docs/wireless.md) and the few model parameters some scenarios take.

    `d_clutter_m`, `clutter_density`, `clutter_height_m` override the InF LoS-probability defaults
    (sparse 10 m / 0.2 / 2 m, dense 2 m / 0.6 / 6 m) when not None.
    """

    scenario: str = "36873_umi"
    building_h_m: float = 20.0
    street_w_m: float = 20.0
    d_clutter_m: float | None = None
    clutter_density: float | None = None
    clutter_height_m: float | None = None

    def __post_init__(self) -> None:
        require_in("PathlossConfig.scenario", self.scenario, sorted(SCENARIOS))
        for name in ("building_h_m", "street_w_m"):
            require_number(f"PathlossConfig.{name}", getattr(self, name), positive=True)
        for name in ("d_clutter_m", "clutter_height_m"):
            if getattr(self, name) is not None:
                require_number(f"PathlossConfig.{name}", getattr(self, name), positive=True)
        if self.clutter_density is not None:
            require_range("PathlossConfig.clutter_density", self.clutter_density, 0.0, 1.0, "()")

    def model_params(self) -> dict[str, float]:
        """Keyword parameters for `pathloss_db` / `los_probability`."""
        params = {"building_h_m": self.building_h_m, "street_w_m": self.street_w_m}
        for name in ("d_clutter_m", "clutter_density", "clutter_height_m"):
            if getattr(self, name) is not None:
                params[name] = getattr(self, name)
        return params


@dataclass
class ShadowingConfig:
    """Log-normal shadowing: paper σ 10/10 dB and UMa decorrelation 37/50 m (docs/wireless.md §3)."""

    enabled: bool = True
    sigma_los_db: float = 10.0
    sigma_nlos_db: float = 10.0
    dcorr_los_m: float = 37.0
    dcorr_nlos_m: float = 50.0
    inter_site_rho: float = 0.0
    embed_pad: int = 3

    def __post_init__(self) -> None:
        owner = "ShadowingConfig"
        for name in ("sigma_los_db", "sigma_nlos_db"):
            require_number(f"{owner}.{name}", getattr(self, name), nonneg=True)
        for name in ("dcorr_los_m", "dcorr_nlos_m"):
            require_number(f"{owner}.{name}", getattr(self, name), positive=True)
        require_range(f"{owner}.inter_site_rho", self.inter_site_rho, 0.0, 1.0, "[)")
        require_int(f"{owner}.embed_pad", self.embed_pad, 2)


@dataclass
class SinrNormConfig:
    """Normalised SINR: fixed [lo, hi] dB (default −10..30, stationary) or per-map min–max."""

    mode: str = "fixed"
    lo_db: float = SINR_RANGE_DB[0]
    hi_db: float = SINR_RANGE_DB[1]

    def __post_init__(self) -> None:
        require_in("SinrNormConfig.mode", self.mode, SINR_NORM_MODES)
        require_number("SinrNormConfig.lo_db", self.lo_db)
        require_number("SinrNormConfig.hi_db", self.hi_db)
        if not self.hi_db > self.lo_db:
            raise ValueError(
                f"SinrNormConfig.hi_db must exceed lo_db, got lo={self.lo_db}, hi={self.hi_db}"
            )


@dataclass
class ExposureConfig:
    """What the learner may see of the SINR map (see docs/wireless.md): full, k levels, or b×b block means."""

    mode: str = "full"
    levels: int = 8
    block: int = 4

    def __post_init__(self) -> None:
        require_in("ExposureConfig.mode", self.mode, EXPOSURE_MODES)
        require_int("ExposureConfig.levels", self.levels, 2)
        require_int("ExposureConfig.block", self.block, 1)


@dataclass
class WirelessConfig:
    """D-Net parameters (docs/wireless.md §7). `deployment=None` picks the map family's default.

    Attributes (beyond the nested groups):
        penetration_loss_db: extra loss per obstacle run crossed by the ray (ray-cast mode only);
            makes shelves and walls cast coverage holes (docs/wireless.md "Decisions").
        raycast_step_cells: ray-marching step, ≤ 0.25 cell per docs/wireless.md.
        kappa_db: blackout threshold κ, a literal from the paper.
    """

    deployment: DeploymentConfig | None = None
    fc_hz: float = 2.0e9
    bandwidth_hz: float = 10.0e6
    tx_power_dbm: float = 46.0
    h_bs_m: float = 35.0
    h_ut_m: float = 1.5
    nf_ue_db: float = 7.0
    nf_bs_db: float = 5.0
    n0_dbm_hz: float = -174.0
    antenna: AntennaConfig = field(default_factory=AntennaConfig)
    pathloss: PathlossConfig = field(default_factory=PathlossConfig)
    los_mode: str = "raycast"
    obstacle_height_m: float = math.inf
    penetration_loss_db: float = 10.0
    raycast_step_cells: float = 0.25
    shadowing: ShadowingConfig = field(default_factory=ShadowingConfig)
    cqi_table: str = "vienna"
    rate_overhead: float = 0.0
    sinr_norm: SinrNormConfig = field(default_factory=SinrNormConfig)
    kappa_db: float = KAPPA_DB
    exposure: ExposureConfig = field(default_factory=ExposureConfig)

    def __post_init__(self) -> None:
        owner = "WirelessConfig"
        self.deployment = _coerce(self.deployment, DeploymentConfig)
        self.antenna = _coerce(self.antenna, AntennaConfig)
        self.pathloss = _coerce(self.pathloss, PathlossConfig)
        self.shadowing = _coerce(self.shadowing, ShadowingConfig)
        self.sinr_norm = _coerce(self.sinr_norm, SinrNormConfig)
        self.exposure = _coerce(self.exposure, ExposureConfig)
        for name in ("fc_hz", "bandwidth_hz", "h_bs_m", "h_ut_m", "raycast_step_cells"):
            require_number(f"{owner}.{name}", getattr(self, name), positive=True)
        for name in ("tx_power_dbm", "nf_ue_db", "nf_bs_db", "n0_dbm_hz", "kappa_db"):
            require_number(f"{owner}.{name}", getattr(self, name))
        require_number(f"{owner}.penetration_loss_db", self.penetration_loss_db, nonneg=True)
        require_number(
            f"{owner}.obstacle_height_m", self.obstacle_height_m, positive=True, allow_inf=True
        )
        require_in(f"{owner}.los_mode", self.los_mode, LOS_MODES)
        require_in(f"{owner}.cqi_table", self.cqi_table, list(RATE_TABLES))
        require_range(f"{owner}.rate_overhead", self.rate_overhead, 0.0, 1.0, "[)")
        if self.raycast_step_cells > 0.5:
            raise ValueError(
                f"{owner}.raycast_step_cells must be <= 0.5 cell, got {self.raycast_step_cells}"
            )

    def cache_key(self) -> str:
        """Canonical JSON of every value; equal configs give equal keys."""
        return json.dumps(asdict(self), sort_keys=True, default=str)


__all__ = [
    "CQI_THRESHOLDS_DB",
    "EXPOSURE_MODES",
    "LOS_MODES",
    "AntennaConfig",
    "DeploymentConfig",
    "ExposureConfig",
    "PathlossConfig",
    "ShadowingConfig",
    "SinrNormConfig",
    "WirelessConfig",
]
