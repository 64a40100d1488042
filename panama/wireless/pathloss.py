"""Basic path loss and LoS probability of the 3GPP/ITU scenarios in docs/wireless.md §1 and §6.

Every model maps (d2D, hBS, hUT, fc, los) to PL_b in dB; shadowing is added elsewhere. Models are
registered by name in `SCENARIOS` (the `pathloss.scenario` config switch), each with its LoS
probability and the nominal BS height used for the one-time "outside validity" warning.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

C_LIGHT = 3.0e8  # m/s; the 3GPP breakpoint convention used by every test vector (docs/wireless.md)

ArrayLike = np.ndarray | float


def _log(x: np.ndarray) -> np.ndarray:
    return np.log10(x)


def _d3d(d2d: np.ndarray, h_bs: float, h_ut: float) -> np.ndarray:
    return np.sqrt(d2d**2 + (h_bs - h_ut) ** 2)


def breakpoint_m(h_bs: float, h_ut: float, fc_hz: float, h_e: float = 1.0) -> float:
    """Effective-height breakpoint d'BP = 4 (hBS - hE)(hUT - hE) fc / c (38.901 note 1)."""
    return 4.0 * (h_bs - h_e) * (h_ut - h_e) * fc_hz / C_LIGHT


def _two_slope_los(
    d2d: np.ndarray, h_bs: float, h_ut: float, fc_hz: float, a: float, b: float, c_bp: float
) -> np.ndarray:
    """PL1 = a + b log d3D + 20 log fc; PL2 = a + 40 log d3D + 20 log fc - c_bp log(d'BP² + Δh²)."""
    fc = fc_hz / 1e9
    d3d = _d3d(d2d, h_bs, h_ut)
    d_bp = breakpoint_m(h_bs, h_ut, fc_hz)
    pl1 = a + b * _log(d3d) + 20.0 * np.log10(fc)
    pl2 = a + 40.0 * _log(d3d) + 20.0 * np.log10(fc) - c_bp * np.log10(d_bp**2 + (h_bs - h_ut) ** 2)
    return np.where(d2d <= d_bp, pl1, pl2)


# --- TR 38.901 Table 7.4.1-1 ---------------------------------------------------------------------
def _pl_38901_umi(
    d2d: np.ndarray, h_bs: float, h_ut: float, fc_hz: float, los: np.ndarray, **_: float
) -> np.ndarray:
    pl_los = _two_slope_los(d2d, h_bs, h_ut, fc_hz, 32.4, 21.0, 9.5)
    fc = fc_hz / 1e9
    nlos = 22.4 + 35.3 * _log(_d3d(d2d, h_bs, h_ut)) + 21.3 * np.log10(fc) - 0.3 * (h_ut - 1.5)
    return np.where(los, pl_los, np.maximum(pl_los, nlos))


def _pl_38901_uma(
    d2d: np.ndarray, h_bs: float, h_ut: float, fc_hz: float, los: np.ndarray, **_: float
) -> np.ndarray:
    pl_los = _two_slope_los(d2d, h_bs, h_ut, fc_hz, 28.0, 22.0, 9.0)
    fc = fc_hz / 1e9
    nlos = 13.54 + 39.08 * _log(_d3d(d2d, h_bs, h_ut)) + 20.0 * np.log10(fc) - 0.6 * (h_ut - 1.5)
    return np.where(los, pl_los, np.maximum(pl_los, nlos))


# --- TR 36.873 Table 7.2-1 -----------------------------------------------------------------------
def _pl_36873_umi(
    d2d: np.ndarray, h_bs: float, h_ut: float, fc_hz: float, los: np.ndarray, **_: float
) -> np.ndarray:
    pl_los = _two_slope_los(d2d, h_bs, h_ut, fc_hz, 28.0, 22.0, 9.0)
    fc = fc_hz / 1e9
    nlos = 36.7 * _log(_d3d(d2d, h_bs, h_ut)) + 22.7 + 26.0 * np.log10(fc) - 0.3 * (h_ut - 1.5)
    return np.where(los, pl_los, np.maximum(pl_los, nlos))


def _m2135_nlos(
    d3d: np.ndarray, h_bs: float, fc: float, h: float, w: float, hut_term: float
) -> np.ndarray:
    return (
        161.04
        - 7.1 * np.log10(w)
        + 7.5 * np.log10(h)
        - (24.37 - 3.7 * (h / h_bs) ** 2) * np.log10(h_bs)
        + (43.42 - 3.1 * np.log10(h_bs)) * (_log(d3d) - 3.0)
        + 20.0 * np.log10(fc)
        - hut_term
    )


def _pl_36873_uma(
    d2d: np.ndarray,
    h_bs: float,
    h_ut: float,
    fc_hz: float,
    los: np.ndarray,
    building_h_m: float = 20.0,
    street_w_m: float = 20.0,
    **_: float,
) -> np.ndarray:
    pl_los = _two_slope_los(d2d, h_bs, h_ut, fc_hz, 28.0, 22.0, 9.0)
    # 36.873 fixes the M.2135 hUT term at hUT = 1.5 m and adds -0.6 (hUT - 1.5) instead.
    const = 3.2 * np.log10(17.625) ** 2 - 4.97
    nlos = _m2135_nlos(
        _d3d(d2d, h_bs, h_ut), h_bs, fc_hz / 1e9, building_h_m, street_w_m, const
    ) - 0.6 * (h_ut - 1.5)
    return np.where(los, pl_los, np.maximum(pl_los, nlos))


# --- ITU-R M.2135 SMa (docs/wireless.md, the scenario the paper's macro numbers match) --------------
def _pl_m2135_sma(
    d2d: np.ndarray,
    h_bs: float,
    h_ut: float,
    fc_hz: float,
    los: np.ndarray,
    building_h_m: float = 10.0,
    street_w_m: float = 20.0,
    **_: float,
) -> np.ndarray:
    fc = fc_hz / 1e9
    h = building_h_m
    d3d = _d3d(d2d, h_bs, h_ut)
    d_bp = 2.0 * np.pi * h_bs * h_ut * fc_hz / C_LIGHT

    def pl1(d: np.ndarray | float) -> np.ndarray:
        return (
            20.0 * np.log10(40.0 * np.pi * d * fc / 3.0)
            + min(0.03 * h**1.72, 10.0) * np.log10(d)
            - min(0.044 * h**1.72, 14.77)
            + 0.002 * np.log10(h) * d
        )

    pl_los = np.where(
        d3d <= d_bp, pl1(d3d), pl1(d_bp) + 40.0 * np.log10(np.maximum(d3d, d_bp) / d_bp)
    )
    hut_term = 3.2 * np.log10(11.75 * h_ut) ** 2 - 4.97
    nlos = _m2135_nlos(d3d, h_bs, fc, h, street_w_m, hut_term)
    return np.where(los, pl_los, nlos)


# --- TR 38.901 InF (§6.2) and InH-Office (§6.3); these use d3D only ---------------------------
def _inf_los(d3d: np.ndarray, fc: float) -> np.ndarray:
    return 31.84 + 21.50 * _log(d3d) + 19.00 * np.log10(fc)


def _inf_sl(d3d: np.ndarray, fc: float) -> np.ndarray:
    return 33.0 + 25.5 * _log(d3d) + 20.0 * np.log10(fc)


def _make_inf(kind: str) -> Callable[..., np.ndarray]:
    def pl(
        d2d: np.ndarray, h_bs: float, h_ut: float, fc_hz: float, los: np.ndarray, **_: float
    ) -> np.ndarray:
        fc = fc_hz / 1e9
        d3d = _d3d(d2d, h_bs, h_ut)
        p_los = _inf_los(d3d, fc)
        if kind == "sl":
            nlos = np.maximum(p_los, _inf_sl(d3d, fc))
        elif kind == "dl":
            dl = 18.6 + 35.7 * _log(d3d) + 20.0 * np.log10(fc)
            nlos = np.maximum(np.maximum(p_los, _inf_sl(d3d, fc)), dl)
        elif kind == "sh":
            nlos = np.maximum(p_los, 32.4 + 23.0 * _log(d3d) + 20.0 * np.log10(fc))
        else:  # dh
            nlos = np.maximum(p_los, 33.63 + 21.9 * _log(d3d) + 20.0 * np.log10(fc))
        return np.where(los, p_los, nlos)

    return pl


def _pl_38901_inh(
    d2d: np.ndarray, h_bs: float, h_ut: float, fc_hz: float, los: np.ndarray, **_: float
) -> np.ndarray:
    fc = fc_hz / 1e9
    d3d = _d3d(d2d, h_bs, h_ut)
    p_los = 32.4 + 17.3 * _log(d3d) + 20.0 * np.log10(fc)
    nlos = 17.3 + 38.3 * _log(d3d) + 24.9 * np.log10(fc)
    return np.where(los, p_los, np.maximum(p_los, nlos))


# --- LoS probability (38.901 Table 7.4.2-1, 36.873 Table 7.2-2, M.2135) -----------------------
def _plos_umi(d2d: np.ndarray, h_bs: float, h_ut: float, **_: float) -> np.ndarray:
    d = np.maximum(d2d, 1e-9)
    p = 18.0 / d + np.exp(-d / 36.0) * (1.0 - 18.0 / d)
    return np.where(d2d <= 18.0, 1.0, p)


def _plos_uma(d2d: np.ndarray, h_bs: float, h_ut: float, **_: float) -> np.ndarray:
    d = np.maximum(d2d, 1e-9)
    c = 0.0 if h_ut <= 13.0 else ((h_ut - 13.0) / 10.0) ** 1.5
    p = (18.0 / d + np.exp(-d / 63.0) * (1.0 - 18.0 / d)) * (
        1.0 + c * 1.25 * (d / 100.0) ** 3 * np.exp(-d / 150.0)
    )
    return np.where(d2d <= 18.0, 1.0, p)


def _plos_sma(d2d: np.ndarray, h_bs: float, h_ut: float, **_: float) -> np.ndarray:
    return np.where(d2d <= 10.0, 1.0, np.exp(-(d2d - 10.0) / 200.0))


def _make_plos_inf(high_bs: bool) -> Callable[..., np.ndarray]:
    def plos(
        d2d: np.ndarray,
        h_bs: float,
        h_ut: float,
        d_clutter_m: float = 10.0,
        clutter_density: float = 0.2,
        clutter_height_m: float = 2.0,
        **_: float,
    ) -> np.ndarray:
        k = -d_clutter_m / np.log(1.0 - clutter_density)
        if high_bs:
            k = k * (h_bs - h_ut) / (clutter_height_m - h_ut)
        return np.exp(-np.asarray(d2d, dtype=np.float64) / k)

    return plos


def _plos_inh(d2d: np.ndarray, h_bs: float, h_ut: float, **_: float) -> np.ndarray:
    d = np.asarray(d2d, dtype=np.float64)
    mid = np.exp(-(d - 5.0) / 70.0)
    far = 0.54 * np.exp(-(d - 49.0) / 211.7)
    return np.where(d <= 5.0, 1.0, np.where(d <= 49.0, mid, far))


@dataclass(frozen=True)
class PathLossScenario:
    """One path-loss scenario: its model, LoS probability and stated validity.

    The validity ranges are what D-Net warns outside of (``twin.warn_validity``): hBS, hUT and
    the carrier frequency. TR 36.873 and ITU-R M.2135 state 2-6 GHz, TR 38.901 0.5-100 GHz; the
    outdoor models state hUT 1.5-22.5 m (ground to eighth floor). The indoor models state no UE
    range: InF uses its BS range (antennas below the clutter top) and InH 1-3 m (below the
    ceiling-mounted BS).
    """

    pathloss: Callable[..., np.ndarray]
    los_probability: Callable[..., np.ndarray]
    nominal_h_bs_m: float | None  # BS height the scenario is defined for (None: a range)
    h_bs_range_m: tuple[float, float]  # stated validity of hBS
    los_dcorr_m: float  # correlation distance of the spatially consistent LoS field (§6.1)
    defaults: tuple[tuple[str, float], ...] = ()  # extra model parameters (InF clutter)
    h_ut_range_m: tuple[float, float] = (1.5, 22.5)  # validity of hUT
    fc_range_hz: tuple[float, float] = (0.5e9, 100e9)  # validity of the carrier frequency


_SPARSE = (("d_clutter_m", 10.0), ("clutter_density", 0.2), ("clutter_height_m", 2.0))
_DENSE = (("d_clutter_m", 2.0), ("clutter_density", 0.6), ("clutter_height_m", 6.0))

_GHZ_2_6 = (2.0e9, 6.0e9)
_INF_UT = (1.0, 10.0)

SCENARIOS: dict[str, PathLossScenario] = {
    "36873_umi": PathLossScenario(_pl_36873_umi, _plos_umi, 10.0, (10.0, 10.0), 50.0,
                                  fc_range_hz=_GHZ_2_6),
    "36873_uma": PathLossScenario(_pl_36873_uma, _plos_uma, None, (10.0, 150.0), 50.0,
                                  fc_range_hz=_GHZ_2_6),
    "38901_umi": PathLossScenario(_pl_38901_umi, _plos_umi, 10.0, (10.0, 10.0), 50.0),
    "38901_uma": PathLossScenario(_pl_38901_uma, _plos_uma, 25.0, (25.0, 25.0), 50.0),
    "38901_inf_sl": PathLossScenario(
        _make_inf("sl"), _make_plos_inf(False), None, (1.0, 10.0), 5.0, _SPARSE, _INF_UT
    ),
    "38901_inf_dl": PathLossScenario(
        _make_inf("dl"), _make_plos_inf(False), None, (1.0, 10.0), 1.0, _DENSE, _INF_UT
    ),
    "38901_inf_sh": PathLossScenario(
        _make_inf("sh"), _make_plos_inf(True), None, (1.0, 10.0), 5.0, _SPARSE, _INF_UT
    ),
    "38901_inf_dh": PathLossScenario(
        _make_inf("dh"), _make_plos_inf(True), None, (1.0, 10.0), 1.0, _DENSE, _INF_UT
    ),
    "38901_inh": PathLossScenario(_pl_38901_inh, _plos_inh, 3.0, (3.0, 3.0), 10.0,
                                  h_ut_range_m=(1.0, 3.0)),
    "m2135_sma": PathLossScenario(_pl_m2135_sma, _plos_sma, 35.0, (35.0, 35.0), 50.0,
                                  h_ut_range_m=(1.0, 10.0), fc_range_hz=_GHZ_2_6),
}


def _scenario(name: str) -> PathLossScenario:
    try:
        return SCENARIOS[name]
    except KeyError:
        raise ValueError(
            f"unknown path-loss scenario {name!r}; expected one of {sorted(SCENARIOS)}"
        ) from None


def pathloss_db(
    scenario: str,
    d2d_m: ArrayLike,
    h_bs_m: float,
    h_ut_m: float,
    fc_hz: float,
    los: ArrayLike,
    **params: float,
) -> np.ndarray:
    """Basic path loss PL_b [dB] (no shadowing), broadcast over `d2d_m` and `los`.

    Args:
        scenario: a key of `SCENARIOS`, e.g. "36873_umi".
        d2d_m: horizontal BS-UE distance [m], any shape.
        h_bs_m, h_ut_m: antenna heights [m].
        fc_hz: carrier frequency [Hz].
        los: LoS state, bool, broadcastable to `d2d_m`.
        params: model parameters (UMa/SMa `building_h_m`, `street_w_m`).
    """
    model = _scenario(scenario)
    d2d = np.asarray(d2d_m, dtype=np.float64)
    los_arr = np.asarray(los, dtype=bool)
    return np.asarray(
        model.pathloss(d2d, float(h_bs_m), float(h_ut_m), float(fc_hz), los_arr, **params)
    )


def los_probability(
    scenario: str, d2d_m: ArrayLike, h_bs_m: float, h_ut_m: float, **params: float
) -> np.ndarray:
    """P_LOS(d2D); InF also takes `d_clutter_m`, `clutter_density`, `clutter_height_m`."""
    model = _scenario(scenario)
    kw = dict(model.defaults)
    kw.update(params)
    d2d = np.asarray(d2d_m, dtype=np.float64)
    return np.asarray(
        model.los_probability(d2d, float(h_bs_m), float(h_ut_m), **kw), dtype=np.float64
    )
