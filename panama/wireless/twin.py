"""NetworkTwin: the per-cell SINR map of one (map, deployment, seed), computed once and cached.

Stages (timed in `NetworkTwin.timings`): geometry, LoS (ray-cast / stochastic / fixed), shadowing,
link budget (path loss + antenna + SINR), link (CQI, rate, normalisation, blackout).
"""

from __future__ import annotations

import math
import numbers
import time
import warnings
from collections.abc import Mapping
from dataclasses import replace
from functools import partial

import numpy as np

from panama.utils.cache import LRUCache, content_hash, one_entry
from panama.wireless.budget import link_budget, site_geometry
from panama.wireless.config import DeploymentConfig, WirelessConfig
from panama.wireless.deployment import default_deployment
from panama.wireless.link import blackout_mask, normalize_sinr, rate_bps
from panama.wireless.pathloss import SCENARIOS, los_probability
from panama.wireless.raycast import los_and_runs
from panama.wireless.shadowing import gaussian_fields, site_fields

# the 32 most recently used twins (a count, not bytes: a twin holds a dozen (H, W) arrays)
_CACHE: LRUCache[tuple[str, str, int], NetworkTwin] = LRUCache(32, sizeof=one_entry)
_WARNED: set[tuple[str, str, float]] = set()  # (scenario, parameter, value) warned about

# Independent random streams of one twin, so changing e.g. the LoS mode keeps the shadowing.
_STREAM_SHADOW_LOS, _STREAM_SHADOW_NLOS, _STREAM_LOS_FIELD = 1, 2, 3


def _as_blocked(grid: object) -> tuple[np.ndarray, str, str | None]:
    """GridMap or (H, W) bool array -> (blocked, name, content hash or None)."""
    blocked = getattr(grid, "blocked", None)
    if blocked is not None:
        return (
            np.asarray(blocked, dtype=bool),
            str(getattr(grid, "name", "grid")),
            getattr(grid, "content_hash", None),
        )
    arr = np.asarray(grid, dtype=bool)
    if arr.ndim != 2 or 0 in arr.shape:
        raise ValueError(
            f"grid must be a GridMap or a non-empty (H, W) bool array, got {arr.shape}"
        )
    return arr, "grid", None


class ValidityWarning(UserWarning):
    """A D-Net parameter lies outside the stated validity of its path-loss model (kept as
    configured). Silence it with ``warnings.filterwarnings("ignore",
    category=panama.wireless.ValidityWarning)``, or on the command line with
    ``python -W "ignore:path-loss scenario"`` (``-W`` cannot name a category outside the
    standard library: it is parsed before site-packages are importable).
    """


# the BS height of WirelessConfig(): the PANAMA design's macro mast, outside UMi's stated 10 m
_DEFAULT_H_BS_M = WirelessConfig.__dataclass_fields__["h_bs_m"].default


def _validity(cfg: WirelessConfig) -> list[tuple[str, float, tuple[float, float], str]]:
    """(label, value, stated range, unit) of every parameter the scenario states a range for."""
    model = SCENARIOS[cfg.pathloss.scenario]
    return [("hBS", cfg.h_bs_m, model.h_bs_range_m, "m"),
            ("hUT (h_ut_m)", cfg.h_ut_m, model.h_ut_range_m, "m"),
            ("fc (fc_hz)", cfg.fc_hz / 1e9, (model.fc_range_hz[0] / 1e9,
                                             model.fc_range_hz[1] / 1e9), "GHz")]


def warn_validity(cfg: WirelessConfig) -> None:
    """Warn once per process and (scenario, parameter, value) when the BS height, the UE height
    or the carrier frequency is outside the scenario's stated validity: every twin built
    after the first stays quiet."""
    name = cfg.pathloss.scenario
    for label, value, (lo, hi), unit in _validity(cfg):
        key = (name, label, value)
        if lo <= value <= hi or key in _WARNED:
            continue
        _WARNED.add(key)
        default = label == "hBS" and value == _DEFAULT_H_BS_M
        why = (f"{value:g} m is the default, the PANAMA design's macro mast, kept for "
               f"fidelity to the design" if default else
               "the configured value is kept, not clamped")
        warnings.warn(
            f"path-loss scenario {name!r} is stated for {label} in [{lo:g}, {hi:g}] {unit}; "
            f"{label.split()[0]} = {value:g} {unit} is outside its validity, so its path loss "
            f"is extrapolated ({why}; docs/wireless.md). Warned once per process; silence it "
            f"with warnings.filterwarnings('ignore', category=panama.wireless.ValidityWarning) "
            f"or python -W 'ignore:path-loss scenario'",
            ValidityWarning,
            stacklevel=3,
        )


def _norm_cdf(x: np.ndarray) -> np.ndarray:
    erf = np.frompyfunc(math.erf, 1, 1)
    return 0.5 * (1.0 + np.asarray(erf(x / math.sqrt(2.0)), dtype=np.float64))


class NetworkTwin:
    """Per-cell downlink quality of a tri-sector deployment over a grid map.

    Attributes (H, W arrays, read-only; values on obstacle cells are computed but meaningless):
        sinr_db: float64 SINR of the serving sector.
        sinr_norm: float64 normalised SINR in [0, 1], zero on obstacles.
        serving: int64 serving sector index (len(boresights)·site + sector).
        rate_bps: float64 rate from the CQI table.
        blackout: bool SINR < κ, False on obstacles.
        los: (I, H, W) bool LoS per site; runs: (I, H, W) int32 obstacle runs crossed.
        prx_dbm: (S, H, W) float64 received power per sector.
        free: bool free cells. timings: seconds per stage.
    """

    def __init__(self, grid: object, cfg: WirelessConfig | None = None, seed: int = 0) -> None:
        cfg, seed = check_args(cfg, seed, "NetworkTwin")
        blocked, name, _ = _as_blocked(grid)
        self.cfg = cfg
        self.seed = int(seed)
        self.name = name
        self.deployment: DeploymentConfig = cfg.deployment or default_deployment(blocked, name)
        warn_validity(cfg)
        self.timings: dict[str, float] = {}
        self._compute(blocked)

    def _tick(self, stage: str, t0: float) -> float:
        t1 = time.perf_counter()
        self.timings[stage] = self.timings.get(stage, 0.0) + (t1 - t0)
        return t1

    def _compute(self, blocked: np.ndarray) -> None:
        cfg, dep = self.cfg, self.deployment
        h, w = blocked.shape
        cell = dep.cell_size_m
        n_sites = dep.num_sites
        t = time.perf_counter()
        rows, cols = np.divmod(np.arange(h * w), w)
        ue_xy = np.stack([(cols + 0.5) * cell, (rows + 0.5) * cell], axis=1)  # (P, 2) metres
        d2d, _ = site_geometry(ue_xy, dep)  # (I, P)
        free = ~blocked
        t = self._tick("geometry", t)

        los, runs = self._los(blocked, d2d)  # (I, P) each
        t = self._tick("los", t)

        extra = runs * cfg.penetration_loss_db  # (I, P) dB
        sh = cfg.shadowing
        if sh.enabled:
            pad = sh.embed_pad
            x_los = site_fields(
                n_sites,
                h,
                w,
                cell,
                sh.sigma_los_db,
                sh.dcorr_los_m,
                self._rng(_STREAM_SHADOW_LOS),
                sh.inter_site_rho,
                pad,
            )
            x_nlos = site_fields(
                n_sites,
                h,
                w,
                cell,
                sh.sigma_nlos_db,
                sh.dcorr_nlos_m,
                self._rng(_STREAM_SHADOW_NLOS),
                sh.inter_site_rho,
                pad,
            )
            extra = extra + np.where(los, x_los.reshape(n_sites, -1), x_nlos.reshape(n_sites, -1))
        t = self._tick("shadowing", t)

        lb = link_budget(ue_xy, cfg, dep, los, extra)
        t = self._tick("link_budget", t)

        sinr = lb.sinr_db
        norm = cfg.sinr_norm
        if norm.mode == "fixed":
            s_norm = normalize_sinr(sinr, norm.lo_db, norm.hi_db)
        else:
            f = free.ravel()
            lo, hi = (sinr[f].min(), sinr[f].max()) if f.any() else (0.0, 1.0)
            s_norm = normalize_sinr(sinr, lo, hi if hi > lo else lo + 1.0)
        s_norm = np.where(free.ravel(), s_norm, 0.0)
        rate = rate_bps(sinr, cfg.bandwidth_hz, cfg.cqi_table, cfg.rate_overhead)
        black = blackout_mask(sinr, cfg.kappa_db) & free.ravel()
        self._tick("link", t)

        shape = (h, w)
        self.free = _ro(free)
        self.sinr_db = _ro(sinr.reshape(shape))
        self.sinr_norm = _ro(s_norm.reshape(shape))
        self.serving = _ro(lb.serving.reshape(shape))
        self.rate_bps = _ro(rate.reshape(shape))
        self.blackout = _ro(black.reshape(shape))
        self.los = _ro(los.reshape(n_sites, h, w))
        self.runs = _ro(runs.reshape(n_sites, h, w))
        self.prx_dbm = _ro(lb.prx_dbm.reshape(-1, h, w))

    def _rng(self, stream: int) -> np.random.Generator:
        return np.random.default_rng([self.seed, stream])

    def _los(self, blocked: np.ndarray, d2d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """LoS (I, P) bool and obstacle runs (I, P) int32 for the configured LoS mode."""
        cfg, dep = self.cfg, self.deployment
        n_sites, n_cells = d2d.shape
        runs = np.zeros((n_sites, n_cells), dtype=np.int32)
        if cfg.los_mode == "all_los":
            return np.ones((n_sites, n_cells), dtype=bool), runs
        if cfg.los_mode == "all_nlos":
            return np.zeros((n_sites, n_cells), dtype=bool), runs
        if cfg.los_mode == "stochastic":
            return self._stochastic_los(blocked.shape, d2d), runs
        los = np.zeros((n_sites, n_cells), dtype=bool)
        free_idx = np.flatnonzero(~blocked.ravel())
        targets = np.stack(np.divmod(free_idx, blocked.shape[1]), axis=1)  # (F, 2) row, col
        for i, (x_m, y_m) in enumerate(dep.sites):
            los_i, runs_i = los_and_runs(
                blocked,
                (x_m / dep.cell_size_m, y_m / dep.cell_size_m),
                cfg.h_bs_m,
                cfg.h_ut_m,
                cfg.obstacle_height_m,
                targets,
                cfg.raycast_step_cells,
            )
            los[i, free_idx] = los_i
            runs[i, free_idx] = runs_i
        return los, runs

    def _stochastic_los(self, shape: tuple[int, int], d2d: np.ndarray) -> np.ndarray:
        """38.901 §7.6.3.1 spatial consistency: LoS where Φ(G(x)) < P_LOS(d2D), G a unit field."""
        cfg, dep = self.cfg, self.deployment
        params = cfg.pathloss.model_params()
        scen = SCENARIOS[cfg.pathloss.scenario]
        dcorr = scen.los_dcorr_m
        if "d_clutter_m" in dict(scen.defaults):
            dcorr = {**dict(scen.defaults), **params}["d_clutter_m"] / 2.0
        g = gaussian_fields(
            dep.num_sites,
            shape[0],
            shape[1],
            dep.cell_size_m,
            dcorr,
            self._rng(_STREAM_LOS_FIELD),
            cfg.shadowing.embed_pad,
        )
        p_los = los_probability(cfg.pathloss.scenario, d2d, cfg.h_bs_m, cfg.h_ut_m, **params)
        return _norm_cdf(g.reshape(dep.num_sites, -1)) < p_los

    def summary(self) -> dict[str, float]:
        """Blackout share and SINR percentiles over free cells (what docs/wireless.md quotes)."""
        s = self.sinr_db[self.free]
        p10, p50, p90 = np.percentile(s, [10, 50, 90])
        return {
            "blackout_share": float(self.blackout[self.free].mean()),
            "p10_db": float(p10),
            "p50_db": float(p50),
            "p90_db": float(p90),
            "spread_db": float(p90 - p10),
            "zero_rate_share": float((self.rate_bps[self.free] == 0).mean()),
        }


def _ro(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


def check_args(cfg: object, seed: object, where: str) -> tuple[WirelessConfig, int]:
    """``cfg`` as a WirelessConfig (None: the defaults; a dict: its fields, as YAML gives
    them) and ``seed`` as an int >= 0 (numpy's seed sequences take no negative seed), else a
    ValueError naming ``where``'s argument."""
    if cfg is None:
        cfg = WirelessConfig()
    elif isinstance(cfg, Mapping):
        try:
            cfg = WirelessConfig(**cfg)
        except TypeError as exc:
            raise ValueError(f"{where}: cfg has a key WirelessConfig does not know ({exc})") from None
    elif not isinstance(cfg, WirelessConfig):
        raise ValueError(f"{where}: cfg must be a WirelessConfig, a dict of its fields or None, "
                         f"got {type(cfg).__name__}")
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or int(seed) < 0:
        raise ValueError(f"{where}: seed must be an int >= 0, got {seed!r}")
    return cfg, int(seed)


def get_twin(grid: object, cfg: WirelessConfig | None = None, seed: int = 0) -> NetworkTwin:
    """NetworkTwin cached per (map content hash, config incl. resolved deployment, seed)."""
    cfg, seed = check_args(cfg, seed, "build_network")
    blocked, name, chash = _as_blocked(grid)
    if cfg.deployment is None:
        cfg = replace(cfg, deployment=default_deployment(blocked, name))
    key = (chash or content_hash(blocked), cfg.cache_key(), int(seed))
    return _CACHE.get_or_create(key, partial(_named_twin, grid, cfg, int(seed), name))


def _named_twin(grid: object, cfg: WirelessConfig, seed: int, name: str) -> NetworkTwin:
    twin = NetworkTwin(grid, cfg, seed)
    twin.name = name
    return twin


def clear_cache() -> None:
    """Forget every cached twin (the next ``get_twin`` builds afresh)."""
    _CACHE.clear()
