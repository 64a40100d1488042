"""Config defaults (docs/wireless.md §7) and validation of bad values."""

from __future__ import annotations

import math

import pytest

from panama.wireless import (
    AntennaConfig,
    DeploymentConfig,
    ExposureConfig,
    PathlossConfig,
    ShadowingConfig,
    SinrNormConfig,
    WirelessConfig,
)


def test_defaults_match_spec() -> None:
    cfg = WirelessConfig()
    assert (cfg.fc_hz, cfg.bandwidth_hz, cfg.tx_power_dbm) == (2.0e9, 10.0e6, 46.0)
    assert (cfg.h_bs_m, cfg.h_ut_m, cfg.nf_ue_db, cfg.nf_bs_db) == (35.0, 1.5, 7.0, 5.0)
    assert cfg.n0_dbm_hz == -174.0 and cfg.kappa_db == -8.47
    assert cfg.pathloss.scenario == "36873_umi" and cfg.los_mode == "raycast"
    assert math.isinf(cfg.obstacle_height_m) and cfg.penetration_loss_db == 10.0
    a = cfg.antenna
    assert (a.g_max_dbi, a.phi3_deg, a.theta3_deg, a.tilt_deg, a.am_db, a.slav_db) == (
        17.0,
        65.0,
        10.0,
        8.0,
        25.0,
        20.0,
    )
    s = cfg.shadowing
    assert (s.sigma_los_db, s.sigma_nlos_db, s.dcorr_los_m, s.dcorr_nlos_m) == (10, 10, 37, 50)
    assert (s.inter_site_rho, s.embed_pad) == (0.0, 3)
    assert cfg.cqi_table == "vienna" and cfg.rate_overhead == 0.0
    assert (cfg.sinr_norm.mode, cfg.sinr_norm.lo_db, cfg.sinr_norm.hi_db) == ("fixed", -10, 30)
    assert cfg.exposure.mode == "full" and cfg.deployment is None
    assert DeploymentConfig(sites=[[0, 0]]).sector_boresights_deg == [30.0, 150.0, 270.0]


@pytest.mark.parametrize(
    ("build", "field", "what"),
    [
        (lambda: DeploymentConfig(sites=[]), "DeploymentConfig.sites", "at least one"),
        (lambda: DeploymentConfig(sites=[[1.0, 2.0, 3.0]]), r"DeploymentConfig.sites\[0\]", "x_m"),
        (lambda: DeploymentConfig(sites=[5.0]), r"DeploymentConfig.sites\[0\]", "x_m"),
        (lambda: DeploymentConfig(sites=[["a", 0.0]]), r"sites\[0\]", "number"),
        (lambda: DeploymentConfig(sites=[[float("nan"), 0.0]]), r"sites\[0\]", "finite"),
        (lambda: DeploymentConfig(sites=[[0, 0]], cell_size_m=0.0), "cell_size_m", "> 0"),
        (lambda: DeploymentConfig(sites=[[0, 0]], sector_boresights_deg=[]), "boresights", "one"),
        (lambda: WirelessConfig(h_bs_m=-35.0), "WirelessConfig.h_bs_m", "> 0"),
        (lambda: WirelessConfig(h_ut_m=-1.0), "WirelessConfig.h_ut_m", "> 0"),
        (lambda: WirelessConfig(tx_power_dbm=float("nan")), "tx_power_dbm", "finite"),
        (lambda: WirelessConfig(bandwidth_hz=0.0), "bandwidth_hz", "> 0"),
        (lambda: WirelessConfig(fc_hz=float("inf")), "fc_hz", "finite"),
        (lambda: WirelessConfig(penetration_loss_db=-1.0), "penetration_loss_db", ">= 0"),
        (lambda: WirelessConfig(obstacle_height_m=float("nan")), "obstacle_height_m", "finite"),
        (lambda: WirelessConfig(los_mode="magic"), "WirelessConfig.los_mode", "raycast"),
        (lambda: WirelessConfig(cqi_table="x"), "WirelessConfig.cqi_table", "vienna"),
        (lambda: WirelessConfig(rate_overhead=1.0), "rate_overhead", r"\[0, 1\)"),
        (lambda: WirelessConfig(raycast_step_cells=1.0), "raycast_step_cells", "0.5"),
        (lambda: PathlossConfig(scenario="umi"), "PathlossConfig.scenario", "36873_umi"),
        (lambda: PathlossConfig(clutter_density=1.5), "clutter_density", r"\(0, 1\)"),
        (lambda: AntennaConfig(phi3_deg=0.0), "AntennaConfig.phi3_deg", "> 0"),
        (lambda: AntennaConfig(am_db=-3.0), "AntennaConfig.am_db", ">= 0"),
        (lambda: ShadowingConfig(sigma_los_db=-1.0), "sigma_los_db", ">= 0"),
        (lambda: ShadowingConfig(dcorr_nlos_m=0.0), "dcorr_nlos_m", "> 0"),
        (lambda: ShadowingConfig(inter_site_rho=1.0), "inter_site_rho", r"\[0, 1\)"),
        (lambda: ShadowingConfig(embed_pad=1), "embed_pad", ">= 2"),
        (lambda: SinrNormConfig(lo_db=5.0, hi_db=5.0), "hi_db", "exceed"),
        (lambda: SinrNormConfig(mode="auto"), "SinrNormConfig.mode", "fixed"),
        (lambda: ExposureConfig(mode="blur"), "ExposureConfig.mode", "quantized"),
        (lambda: ExposureConfig(levels=1), "ExposureConfig.levels", ">= 2"),
        (lambda: ExposureConfig(block=0), "ExposureConfig.block", ">= 1"),
        (lambda: WirelessConfig(pathloss={"scenario": "bad"}), "PathlossConfig.scenario", "one of"),
    ],
)
def test_bad_values_raise_naming_the_field(build, field: str, what: str) -> None:
    with pytest.raises(ValueError, match=f"{field}.*{what}"):
        build()


def test_nested_dicts_are_coerced() -> None:
    cfg = WirelessConfig(
        deployment={"sites": [[0, 0], [10, 5]]},
        antenna={"tilt_deg": 12.0},
        exposure={"mode": "coarse", "block": 2},
    )
    assert isinstance(cfg.deployment, DeploymentConfig) and cfg.deployment.num_sectors == 6
    assert cfg.antenna.tilt_deg == 12.0 and cfg.exposure.block == 2


def test_cache_key_is_value_based() -> None:
    a = WirelessConfig(deployment=DeploymentConfig(sites=[[0.0, 1.0]]))
    b = WirelessConfig(deployment=DeploymentConfig(sites=[(0.0, 1.0)]))
    c = WirelessConfig(deployment=DeploymentConfig(sites=[[0.0, 2.0]]))
    assert a.cache_key() != c.cache_key()
    assert a.cache_key() == b.cache_key()
    assert DeploymentConfig(sites=[(0, 1)]).sites == [[0.0, 1.0]]
    assert WirelessConfig().cache_key() == WirelessConfig().cache_key()
    assert isinstance(b.cache_key(), str)


def test_omegaconf_structured_roundtrip() -> None:
    omegaconf = pytest.importorskip("omegaconf")
    base = omegaconf.OmegaConf.structured(WirelessConfig)
    merged = omegaconf.OmegaConf.merge(
        base, {"deployment": {"sites": [[-200.0, 31.5], [80.5, -200.0]]}, "los_mode": "all_los"}
    )
    cfg = omegaconf.OmegaConf.to_object(merged)
    assert isinstance(cfg, WirelessConfig) and cfg.deployment.num_sites == 2
    yaml = omegaconf.OmegaConf.create("deployment:\n  sites: [[-200, 31], [80.5, -200]]\n")
    cfg = omegaconf.OmegaConf.to_object(omegaconf.OmegaConf.merge(base, yaml))
    assert cfg.deployment.sites == [[-200.0, 31.0], [80.5, -200.0]]
    bad = omegaconf.OmegaConf.merge(base, {"pathloss": {"scenario": "x"}})
    with pytest.raises(ValueError, match=r"PathlossConfig\.scenario"):
        omegaconf.OmegaConf.to_object(bad)
