"""NetworkTwin: LoS modes, shadowing, penetration loss, normalisation, warnings."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from panama.wireless import (
    DeploymentConfig,
    NetworkTwin,
    PathlossConfig,
    ShadowingConfig,
    SinrNormConfig,
    WirelessConfig,
    link_budget,
    los_probability,
)
from panama.wireless import twin as twin_mod

NO_SHADOW = ShadowingConfig(enabled=False)


def _cell_centres(shape: tuple[int, int], cell: float) -> np.ndarray:
    rows, cols = np.divmod(np.arange(shape[0] * shape[1]), shape[1])
    return np.stack([(cols + 0.5) * cell, (rows + 0.5) * cell], axis=1)


def test_twin_matches_link_budget_at_cell_centres(small_grid) -> None:
    dep = DeploymentConfig(sites=[[-30.0, 10.0], [40.0, 60.0]], cell_size_m=2.0)
    cfg = WirelessConfig(deployment=dep, shadowing=NO_SHADOW, los_mode="all_los")
    twin = NetworkTwin(small_grid, cfg, seed=0)
    lb = link_budget(_cell_centres(small_grid.shape, 2.0), cfg, dep, True)
    np.testing.assert_allclose(twin.sinr_db.ravel(), lb.sinr_db)
    np.testing.assert_array_equal(twin.serving.ravel(), lb.serving)
    assert twin.prx_dbm.shape == (6, *small_grid.shape)
    assert set(twin.timings) == {"geometry", "los", "shadowing", "link_budget", "link"}


def test_outputs_shapes_and_masks(small_grid, small_cfg) -> None:
    twin = NetworkTwin(small_grid, small_cfg, seed=0)
    free = ~small_grid
    for arr in (twin.sinr_db, twin.sinr_norm, twin.serving, twin.rate_bps, twin.blackout):
        assert arr.shape == small_grid.shape and not arr.flags.writeable
    assert (twin.sinr_norm[small_grid] == 0).all() and not twin.blackout[small_grid].any()
    np.testing.assert_array_equal(twin.blackout[free], twin.sinr_db[free] < -8.47)
    assert twin.serving.max() < 6 and twin.los.shape == (2, *small_grid.shape)
    s = twin.summary()
    assert 0.0 <= s["blackout_share"] <= s["zero_rate_share"] <= 1.0
    assert s["p10_db"] <= s["p50_db"] <= s["p90_db"]


def test_penetration_loss_per_run(small_grid) -> None:
    dep = DeploymentConfig(sites=[[-150.0, 12.0]])
    base = dict(deployment=dep, shadowing=NO_SHADOW)
    no_pen = NetworkTwin(small_grid, WirelessConfig(**base, penetration_loss_db=0.0), 0)
    pen = NetworkTwin(small_grid, WirelessConfig(**base, penetration_loss_db=7.0), 0)
    free = ~small_grid
    drop = (no_pen.prx_dbm - pen.prx_dbm)[:, free]  # (3, F), same for all sectors of the site
    np.testing.assert_allclose(drop, 7.0 * pen.runs[0][free][None, :].repeat(3, 0), atol=1e-9)
    assert pen.runs[0][free].max() >= 1


def test_los_modes(small_grid, small_cfg) -> None:
    ray = NetworkTwin(small_grid, small_cfg, seed=0)
    assert not ray.los[:, ~small_grid].all()  # walls cast shadows
    cfg = WirelessConfig(deployment=small_cfg.deployment, los_mode="all_los")
    assert NetworkTwin(small_grid, cfg, seed=0).los.all()
    cfg = WirelessConfig(deployment=small_cfg.deployment, los_mode="all_nlos")
    assert not NetworkTwin(small_grid, cfg, seed=0).los.any()


def test_stochastic_los_follows_probability() -> None:
    """Spatially consistent LoS: per-distance LoS share over seeds tracks P_LOS(d2D)."""
    grid = np.zeros((40, 40), dtype=bool)
    dep = DeploymentConfig(sites=[[-20.0, 20.0]], cell_size_m=3.0)
    cfg = WirelessConfig(
        deployment=dep,
        los_mode="stochastic",
        h_bs_m=10.0,
        pathloss=PathlossConfig(scenario="38901_umi"),
        shadowing=NO_SHADOW,
    )
    los = np.stack([NetworkTwin(grid, cfg, seed=s).los[0] for s in range(40)])  # (40, 40, 40)
    xy = _cell_centres(grid.shape, 3.0)
    d2d = np.hypot(xy[:, 0] + 20.0, xy[:, 1] - 20.0).reshape(40, 40)
    for lo, hi in ((20.0, 40.0), (40.0, 70.0), (70.0, 110.0)):
        band = (d2d >= lo) & (d2d < hi)
        share = los[:, band].mean()
        expected = los_probability("38901_umi", d2d[band], 10.0, 1.5).mean()
        assert abs(share - expected) < 0.1, (lo, share, expected)
    # Spatial consistency: neighbours agree far more often than independent draws would.
    agree = (los[:, :, 1:] == los[:, :, :-1]).mean()
    assert agree > 0.85
    np.testing.assert_array_equal(NetworkTwin(grid, cfg, seed=2).los[0], los[2])


def test_shadowing_depends_on_seed_and_los_state(small_grid, small_cfg) -> None:
    a = NetworkTwin(small_grid, small_cfg, seed=0)
    b = NetworkTwin(small_grid, small_cfg, seed=0)
    c = NetworkTwin(small_grid, small_cfg, seed=1)
    np.testing.assert_array_equal(a.sinr_db, b.sinr_db)
    assert not np.allclose(a.prx_dbm, c.prx_dbm)
    # Co-sited sectors share the site's shadowing: their Prx differences are pure antenna gain.
    off = WirelessConfig(deployment=small_cfg.deployment, shadowing=NO_SHADOW)
    d = NetworkTwin(small_grid, off, seed=0)
    diff_a = a.prx_dbm[0] - a.prx_dbm[1]
    np.testing.assert_allclose(diff_a, d.prx_dbm[0] - d.prx_dbm[1], atol=1e-9)


def test_minmax_normalisation(small_grid, small_cfg) -> None:
    cfg = WirelessConfig(deployment=small_cfg.deployment, sinr_norm=SinrNormConfig(mode="minmax"))
    twin = NetworkTwin(small_grid, cfg, seed=0)
    free = ~small_grid
    assert twin.sinr_norm[free].min() == pytest.approx(0.0)
    assert twin.sinr_norm[free].max() == pytest.approx(1.0)


def test_validity_warning_once(small_grid, small_cfg) -> None:
    twin_mod._WARNED.clear()
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        NetworkTwin(small_grid, small_cfg, seed=0)
        NetworkTwin(small_grid, small_cfg, seed=1)
    msgs = [str(w.message) for w in rec if "outside its validity" in str(w.message)]
    assert len(msgs) == 1 and "36873_umi" in msgs[0] and "35 m" in msgs[0]
    uma = WirelessConfig(deployment=small_cfg.deployment, pathloss=PathlossConfig("36873_uma"))
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        NetworkTwin(small_grid, uma, seed=0)  # 36.873 UMa covers 10–150 m
    assert not [w for w in rec if "outside its validity" in str(w.message)]


def test_validity_warning_says_why_and_can_be_silenced(small_grid, small_cfg) -> None:
    from panama.wireless import ValidityWarning

    assert issubclass(ValidityWarning, UserWarning)
    twin_mod._WARNED.clear()
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        NetworkTwin(small_grid, small_cfg, seed=0)
        NetworkTwin(small_grid, small_cfg, seed=3)  # another build: no second warning
    [w] = [w for w in rec if w.category is ValidityWarning]
    msg = str(w.message)
    assert "[10, 10] m" in msg and "extrapolated" in msg
    assert "the PANAMA design's macro mast" in msg  # why the default is 35 m
    assert "once per process" in msg and "category=panama.wireless.ValidityWarning" in msg
    assert msg.startswith("path-loss scenario")  # what python -W "ignore:path-loss scenario" matches
    # a user's own height outside the range says it is kept as configured
    twin_mod._WARNED.clear()
    own = WirelessConfig(deployment=small_cfg.deployment, h_bs_m=20.0)
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        NetworkTwin(small_grid, own, seed=0)
    assert "kept, not clamped" in str(rec[0].message)
    # under -W error the category filter keeps a build alive
    twin_mod._WARNED.clear()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", category=ValidityWarning)
        NetworkTwin(small_grid, small_cfg, seed=0)


def test_every_scenario_runs(small_grid, small_cfg) -> None:
    for name in (
        "36873_uma",
        "38901_umi",
        "38901_uma",
        "38901_inf_sl",
        "38901_inf_dl",
        "38901_inf_sh",
        "38901_inf_dh",
    ):
        for mode in ("raycast", "stochastic"):
            cfg = WirelessConfig(
                deployment=small_cfg.deployment,
                los_mode=mode,
                pathloss=PathlossConfig(scenario=name),
            )
            twin = NetworkTwin(small_grid, cfg, seed=0)
            assert np.isfinite(twin.sinr_db).all(), (name, mode)


def test_bad_grid() -> None:
    with pytest.raises(ValueError, match="grid"):
        NetworkTwin(np.zeros(5, dtype=bool), WirelessConfig(deployment={"sites": [[0, 0]]}))
