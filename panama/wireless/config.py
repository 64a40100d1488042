"""Typed configuration of D-Net, defaults from docs/wireless.md §7.

The dataclasses are plain (not frozen) so Hydra/OmegaConf can merge overrides into them; the twin
never writes into them. Lists rather than tuples for the same reason (OmegaConf has no nested
tuples). `__post_init__` rejects bad values with a ValueError naming the field.
"""

from __future__ import annotations

import json
import math
import numbers
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

from panama.wireless.link import CQI_THRESHOLDS_DB, KAPPA_DB, RATE_TABLES
from panama.wireless.pathloss import SCENARIOS

LOS_MODES = ("raycast", "all_los", "all_nlos", "stochastic")
EXPOSURE_MODES = ("full", "quantized", "coarse")
SINR_NORM_MODES = ("fixed", "minmax")


def _check_finite(
    owner: str,
    name: str,
    value: Any,
    *,
    positive: bool = False,
    nonneg: bool = False,
    allow_inf: bool = False,
) -> None:
    where = f"{owner}.{name}"
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{where} must be a number, got {value!r}")
    v = float(value)
    if math.isnan(v) or (math.isinf(v) and not allow_inf):
        raise ValueError(f"{where} must be a finite number, got {value!r}")
    if positive and not v > 0:
        raise ValueError(f"{where} must be > 0, got {value!r}")
    if nonneg and not v >= 0:
        raise ValueError(f"{where} must be >= 0, got {value!r}")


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
                _check_finite(owner, f"sites[{i}]", v)
        if len(self.sector_boresights_deg) == 0:
            raise ValueError(f"{owner}.sector_boresights_deg must list at least one sector")
        for i, b in enumerate(self.sector_boresights_deg):
            _check_finite(owner, f"sector_boresights_deg[{i}]", b)
        _check_finite(owner, "cell_size_m", self.cell_size_m, positive=True)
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
            _check_finite("AntennaConfig", name, getattr(self, name))
        for name in ("phi3_deg", "theta3_deg"):
            _check_finite("AntennaConfig", name, getattr(self, name), positive=True)
        for name in ("am_db", "slav_db"):
            _check_finite("AntennaConfig", name, getattr(self, name), nonneg=True)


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
        if self.scenario not in SCENARIOS:
            raise ValueError(
                f"PathlossConfig.scenario must be one of {sorted(SCENARIOS)}, got {self.scenario!r}"
            )
        for name in ("building_h_m", "street_w_m"):
            _check_finite("PathlossConfig", name, getattr(self, name), positive=True)
        for name in ("d_clutter_m", "clutter_height_m"):
            if getattr(self, name) is not None:
                _check_finite("PathlossConfig", name, getattr(self, name), positive=True)
        rho = self.clutter_density
        if rho is not None and (not isinstance(rho, int | float) or not 0.0 < rho < 1.0):
            raise ValueError(f"PathlossConfig.clutter_density must be in (0, 1), got {rho!r}")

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
            _check_finite(owner, name, getattr(self, name), nonneg=True)
        for name in ("dcorr_los_m", "dcorr_nlos_m"):
            _check_finite(owner, name, getattr(self, name), positive=True)
        _check_finite(owner, "inter_site_rho", self.inter_site_rho)
        if not 0.0 <= self.inter_site_rho < 1.0:
            raise ValueError(f"{owner}.inter_site_rho must be in [0, 1), got {self.inter_site_rho}")
        if not isinstance(self.embed_pad, int) or self.embed_pad < 2:
            raise ValueError(f"{owner}.embed_pad must be an int >= 2, got {self.embed_pad!r}")


@dataclass
class SinrNormConfig:
    """Normalised SINR: fixed [lo, hi] dB (default −10..30, stationary) or per-map min–max."""

    mode: str = "fixed"
    lo_db: float = -10.0
    hi_db: float = 30.0

    def __post_init__(self) -> None:
        if self.mode not in SINR_NORM_MODES:
            raise ValueError(
                f"SinrNormConfig.mode must be one of {SINR_NORM_MODES}, got {self.mode!r}"
            )
        _check_finite("SinrNormConfig", "lo_db", self.lo_db)
        _check_finite("SinrNormConfig", "hi_db", self.hi_db)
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
        if self.mode not in EXPOSURE_MODES:
            raise ValueError(
                f"ExposureConfig.mode must be one of {EXPOSURE_MODES}, got {self.mode!r}"
            )
        if not isinstance(self.levels, int) or self.levels < 2:
            raise ValueError(f"ExposureConfig.levels must be an int >= 2, got {self.levels!r}")
        if not isinstance(self.block, int) or self.block < 1:
            raise ValueError(f"ExposureConfig.block must be an int >= 1, got {self.block!r}")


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
            _check_finite(owner, name, getattr(self, name), positive=True)
        for name in ("tx_power_dbm", "nf_ue_db", "nf_bs_db", "n0_dbm_hz", "kappa_db"):
            _check_finite(owner, name, getattr(self, name))
        _check_finite(owner, "penetration_loss_db", self.penetration_loss_db, nonneg=True)
        _check_finite(
            owner, "obstacle_height_m", self.obstacle_height_m, positive=True, allow_inf=True
        )
        if self.los_mode not in LOS_MODES:
            raise ValueError(f"{owner}.los_mode must be one of {LOS_MODES}, got {self.los_mode!r}")
        if self.cqi_table not in RATE_TABLES:
            raise ValueError(
                f"{owner}.cqi_table must be one of {list(RATE_TABLES)}, got {self.cqi_table!r}"
            )
        _check_finite(owner, "rate_overhead", self.rate_overhead)
        if not 0.0 <= self.rate_overhead < 1.0:
            raise ValueError(f"{owner}.rate_overhead must be in [0, 1), got {self.rate_overhead}")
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
