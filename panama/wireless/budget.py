"""Received power per sector, serving sector and SINR for a set of UE points (docs/wireless.md §4).

Pure numpy over (sites, sectors, points); the twin feeds it the grid's cell centres, the tests feed
it the hand-picked points of docs/wireless.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from panama.wireless.antenna import antenna_gain_dbi, azimuth_deg, depression_deg
from panama.wireless.config import DeploymentConfig, WirelessConfig
from panama.wireless.link import noise_dbm
from panama.wireless.pathloss import pathloss_db


@dataclass(frozen=True)
class LinkBudget:
    """Link budget at P points; sector index s = len(boresights)·site + sector."""

    d2d_m: np.ndarray  # (I, P) float64 horizontal distance to each site
    pathloss_db: np.ndarray  # (I, P) float64 basic path loss PL_b
    prx_dbm: np.ndarray  # (S, P) float64 received power per sector, incl. gain and losses
    serving: np.ndarray  # (P,) int64 strongest sector
    sinr_db: np.ndarray  # (P,) float64 full-buffer downlink SINR


def site_geometry(
    ue_xy_m: np.ndarray, deployment: DeploymentConfig
) -> tuple[np.ndarray, np.ndarray]:
    """(P, 2) UE points [m] -> d2D (I, P) [m] and azimuth (I, P) [deg] from each site."""
    sites = np.asarray(deployment.sites, dtype=np.float64).reshape(-1, 2)  # (I, 2)
    dx = ue_xy_m[None, :, 0] - sites[:, None, 0]
    dy = ue_xy_m[None, :, 1] - sites[:, None, 1]
    return np.hypot(dx, dy), azimuth_deg(dx, dy)


def link_budget(
    ue_xy_m: np.ndarray,
    cfg: WirelessConfig,
    deployment: DeploymentConfig,
    los: np.ndarray | bool,
    extra_loss_db: np.ndarray | float = 0.0,
) -> LinkBudget:
    """Prx = P_tx + G(φ, θ) − PL_b − extra; serving = argmax Prx; SINR in mW with full buffer.

    Args:
        ue_xy_m: (P, 2) UE positions (x, y) in metres.
        los: (I, P) bool (or a scalar) LoS state per site and point.
        extra_loss_db: (I, P) shadowing + penetration loss in dB (positive = more loss).
    """
    ue_xy_m = np.asarray(ue_xy_m, dtype=np.float64).reshape(-1, 2)
    d2d, az = site_geometry(ue_xy_m, deployment)  # (I, P)
    los = np.broadcast_to(np.asarray(los, dtype=bool), d2d.shape)
    pl = pathloss_db(
        cfg.pathloss.scenario,
        d2d,
        cfg.h_bs_m,
        cfg.h_ut_m,
        cfg.fc_hz,
        los,
        **cfg.pathloss.model_params(),
    )
    theta = depression_deg(d2d, cfg.h_bs_m, cfg.h_ut_m)  # (I, P)
    boresights = np.asarray(deployment.sector_boresights_deg, dtype=np.float64)  # (B,)
    a = cfg.antenna
    gain = antenna_gain_dbi(
        az[:, None, :] - boresights[None, :, None],
        theta[:, None, :],
        a.g_max_dbi,
        a.phi3_deg,
        a.theta3_deg,
        a.tilt_deg,
        a.am_db,
        a.slav_db,
    )  # (I, B, P)
    site_loss = pl + np.broadcast_to(np.asarray(extra_loss_db, dtype=np.float64), d2d.shape)
    prx = (cfg.tx_power_dbm + gain - site_loss[:, None, :]).reshape(-1, d2d.shape[1])  # (S, P)
    serving, sinr = sinr_from_prx(prx, noise_dbm(cfg.bandwidth_hz, cfg.nf_ue_db, cfg.n0_dbm_hz))
    return LinkBudget(d2d, pl, prx, serving, sinr)


def sinr_from_prx(prx_dbm: np.ndarray, noise_dbm_value: float) -> tuple[np.ndarray, np.ndarray]:
    """(S, P) sector powers -> serving (P,) and SINR (P,) [dB]; every other sector interferes."""
    serving = np.argmax(prx_dbm, axis=0)
    p_serv = np.take_along_axis(prx_dbm, serving[None, :], axis=0)[0]
    # Interference relative to the serving power keeps the sum well conditioned.
    rel = 10.0 ** ((prx_dbm - p_serv[None, :]) / 10.0)  # (S, P)
    np.put_along_axis(rel, serving[None, :], 0.0, axis=0)
    interf_rel = rel.sum(axis=0) + 10.0 ** ((noise_dbm_value - p_serv) / 10.0)
    return serving, -10.0 * np.log10(interf_rel)
