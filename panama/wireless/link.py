"""Noise, SINR→CQI→rate, normalised SINR and blackout (docs/wireless.md §4 and §5)."""

from __future__ import annotations

import numpy as np

# κ from the PANAMA paper, kept literal (no standard table gives it, docs/wireless.md). With the Vienna
# table the rate is already 0 below −6.934 dB, so cells in [−8.47, −6.934) dB have zero rate but
# are *not* blackout: the paper defines the two separately.
KAPPA_DB = -8.47

# The fixed SINR range [dB] that normalised SINR maps onto [0, 1] (SinrNormConfig's default) and
# that every SINR picture is coloured over, so one colour means one SINR in every figure.
SINR_RANGE_DB = (-10.0, 30.0)

# TS 36.213 Table 7.2.3-1 spectral efficiency per CQI 0..15 [b/s/Hz].
CQI_SE = np.array(
    [0.0, 0.1523, 0.2344, 0.3770, 0.6016, 0.8770, 1.1758, 1.4766,
     1.9141, 2.4063, 2.7305, 3.3223, 3.9023, 4.5234, 5.1152, 5.5547]
)  # fmt: skip

# Lowest SINR [dB] for CQI 1..15 (CQI = number of thresholds ≤ SINR).
CQI_THRESHOLDS_DB: dict[str, np.ndarray] = {
    "vienna": np.array(
        [-6.934, -5.147, -3.180, -1.254, 0.761, 2.697, 4.697, 6.528,
         8.576, 10.37, 12.30, 14.18, 15.89, 17.82, 19.83]
    ),
    "community": np.array(
        [-6.7, -4.7, -2.3, 0.2, 2.4, 4.3, 5.9, 8.1, 10.3, 11.7, 14.1, 16.3, 18.7, 21.0, 22.7]
    ),
}  # fmt: skip

# TR 36.942 Annex A attenuated/truncated Shannon bound, downlink (recalled in docs/wireless.md §4).
SHANNON_ALPHA = 0.6
SHANNON_SINR_MIN_DB = -10.0
SHANNON_SE_MAX = 4.4

RATE_TABLES = (*CQI_THRESHOLDS_DB, "shannon_36942")


def noise_dbm(bandwidth_hz: float, noise_figure_db: float, n0_dbm_hz: float = -174.0) -> float:
    """Thermal noise N = n0 + 10 log10(B) + NF [dBm]."""
    return n0_dbm_hz + 10.0 * np.log10(bandwidth_hz) + noise_figure_db


def cqi_from_sinr(sinr_db: np.ndarray | float, table: str = "vienna") -> np.ndarray:
    """CQI 0..15 = number of table thresholds ≤ SINR (so SINR = −6.934 gives CQI 1)."""
    if table not in CQI_THRESHOLDS_DB:
        raise ValueError(
            f"unknown CQI table {table!r}; expected one of {sorted(CQI_THRESHOLDS_DB)}"
        )
    return np.searchsorted(CQI_THRESHOLDS_DB[table], np.asarray(sinr_db), side="right")


def spectral_efficiency(sinr_db: np.ndarray | float, table: str = "vienna") -> np.ndarray:
    """SE [b/s/Hz] from a CQI table, or the 36.942 Annex-A Shannon fit ("shannon_36942")."""
    sinr = np.asarray(sinr_db, dtype=np.float64)
    if table == "shannon_36942":
        se = SHANNON_ALPHA * np.log2(1.0 + 10.0 ** (sinr / 10.0))
        return np.where(sinr < SHANNON_SINR_MIN_DB, 0.0, np.minimum(se, SHANNON_SE_MAX))
    if table not in CQI_THRESHOLDS_DB:
        raise ValueError(f"unknown rate table {table!r}; expected one of {list(RATE_TABLES)}")
    return CQI_SE[cqi_from_sinr(sinr, table)]


def rate_bps(
    sinr_db: np.ndarray | float,
    bandwidth_hz: float,
    table: str = "vienna",
    overhead: float = 0.0,
) -> np.ndarray:
    """R = B · SE(SINR) · (1 − overhead) [b/s]."""
    return bandwidth_hz * (1.0 - overhead) * spectral_efficiency(sinr_db, table)


def normalize_sinr(
    sinr_db: np.ndarray, lo_db: float = SINR_RANGE_DB[0], hi_db: float = SINR_RANGE_DB[1]
) -> np.ndarray:
    """ŝ = clip((SINR − lo) / (hi − lo), 0, 1): a fixed range keeps observations stationary."""
    return np.clip((np.asarray(sinr_db, dtype=np.float64) - lo_db) / (hi_db - lo_db), 0.0, 1.0)


def blackout_mask(sinr_db: np.ndarray, kappa_db: float = KAPPA_DB) -> np.ndarray:
    """Blackout = SINR < κ (strict)."""
    return np.asarray(sinr_db) < kappa_db


def blackout_from_normalized(
    norm_map: np.ndarray, lo_db: float = SINR_RANGE_DB[0], hi_db: float = SINR_RANGE_DB[1],
    kappa_db: float = KAPPA_DB,
) -> np.ndarray:
    """Blackout cells of a normalized SINR map over the fixed [lo, hi] dB range (what planners
    and the shield are given): ŝ below κ's normalized value. Exact wherever κ lies inside the
    range (the map keeps SINR's order there); a min-max normalized map has no fixed κ."""
    if not lo_db < kappa_db < hi_db:
        raise ValueError(f"kappa {kappa_db} dB lies outside the normalized range [{lo_db}, {hi_db}] dB")
    level = np.float32((kappa_db - lo_db) / (hi_db - lo_db))
    return np.asarray(norm_map, dtype=np.float32) < level
