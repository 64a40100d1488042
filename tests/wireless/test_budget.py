"""End-to-end link budget against docs/wireless.md (two tri-sector sites, no shadowing)."""

from __future__ import annotations

import numpy as np
import pytest

from panama.wireless import (
    DeploymentConfig,
    PathlossConfig,
    WirelessConfig,
    cqi_from_sinr,
    link_budget,
    rate_bps,
)

SITES = DeploymentConfig(sites=[[0.0, 0.0], [300.0, 0.0]])
UE = np.array([[150.0, 0.0], [100.0, 50.0], [50.0, 20.0], [250.0, 60.0], [150.0, 150.0]])


def _budget(scenario: str, los: bool):
    cfg = WirelessConfig(deployment=SITES, pathloss=PathlossConfig(scenario=scenario))
    return link_budget(UE, cfg, SITES, los)


def test_36873_umi_all_los() -> None:
    lb = _budget("36873_umi", True)
    np.testing.assert_allclose(lb.sinr_db, [-0.174, 2.334, 2.831, 6.907, -0.065], atol=1e-3)
    np.testing.assert_array_equal(cqi_from_sinr(lb.sinr_db), [4, 5, 6, 8, 4])
    np.testing.assert_allclose(
        rate_bps(lb.sinr_db[:4], 10e6) / 1e6, [6.016, 8.770, 11.758, 19.141], atol=1e-9
    )
    # Serving sector index = 3·site + sector.
    assert lb.serving[1] == 4 and lb.serving[2] == 4 and lb.serving[3] == 0
    assert lb.prx_dbm[4, 1] == pytest.approx(-22.96, abs=0.005)
    np.testing.assert_allclose(
        lb.prx_dbm[:, 1], [-25.57, -41.50, -41.50, -47.06, -22.96, -47.06], atol=0.005
    )
    assert (lb.sinr_db >= -8.47).all()  # none in blackout


def test_38901_umi_all_los() -> None:
    lb = _budget("38901_umi", True)
    np.testing.assert_allclose(lb.sinr_db[1:4], [2.584, 3.420, 7.373], atol=1e-3)


def test_36873_umi_all_nlos() -> None:
    lb = _budget("36873_umi", False)
    assert lb.serving[1] == 0
    np.testing.assert_allclose(lb.sinr_db[1:3], [0.797, -0.374], atol=1e-3)


def test_extra_loss_shifts_serving_site() -> None:
    cfg = WirelessConfig(deployment=SITES)
    extra = np.zeros((2, len(UE)))
    extra[1, 1] = 30.0  # bury site 1 for UE (100, 50)
    lb = link_budget(UE, cfg, SITES, True, extra)
    assert lb.serving[1] // 3 == 0
    base = link_budget(UE, cfg, SITES, True)
    np.testing.assert_allclose(lb.prx_dbm[3:, 1], base.prx_dbm[3:, 1] - 30.0)


def test_sinr_never_above_snr() -> None:
    cfg = WirelessConfig(deployment=SITES)
    lb = link_budget(UE, cfg, SITES, True)
    snr = lb.prx_dbm[lb.serving, np.arange(len(UE))] - (-97.0)
    assert (lb.sinr_db <= snr + 1e-9).all()
