"""`build_network`: the NetworkView the env sees of D-Net (panama.wireless.interface).

`build_network` is the one way to get D-Net for a grid; `GridNetworkBuilder` binds its config
(and optionally a seed) into the ``(grid, seed)`` builder the env takes.

Only the exposed normalised map and per-position link reports cross this boundary; sites, sectors
and powers stay in the twin. `measure` is called every env step, so it is a single gather from
flat tensors cached per device.
"""

from __future__ import annotations

from dataclasses import dataclass
from weakref import WeakKeyDictionary

import numpy as np
import torch

from panama.wireless.config import WirelessConfig
from panama.wireless.exposure import apply_exposure
from panama.wireless.interface import LinkReport
from panama.wireless.twin import NetworkTwin, get_twin


class WirelessNetwork:
    """NetworkView over a cached NetworkTwin (implements `exposed_map`, `measure`)."""

    def __init__(self, twin: NetworkTwin) -> None:
        self._twin = twin
        self._shape = twin.free.shape
        self._exposed = apply_exposure(twin.sinr_norm, twin.free, twin.cfg.exposure)
        self._flat = {
            "sinr_db": np.ascontiguousarray(twin.sinr_db.ravel(), dtype=np.float32),
            "rate_bps": np.ascontiguousarray(twin.rate_bps.ravel(), dtype=np.float32),
            "blackout": np.ascontiguousarray(twin.blackout.ravel()),
        }
        self._device_cache: dict[torch.device, tuple[torch.Tensor, torch.Tensor, torch.Tensor]] = {}

    def __getstate__(self) -> dict[str, object]:
        """Pickle without the per-device tensors (they may live on a GPU); rebuilt lazily."""
        state = dict(self.__dict__)
        state["_device_cache"] = {}
        return state

    @property
    def shape(self) -> tuple[int, int]:
        return self._shape

    @property
    def twin(self) -> NetworkTwin:
        """D-Net internals (for evaluation and plots); the learner must not read this."""
        return self._twin

    def exposed_map(self) -> np.ndarray:
        """(H, W) float32 read-only normalised SINR in [0, 1] after exposure, 0 on obstacles."""
        return self._exposed

    def _tensors(self, device: torch.device) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        cached = self._device_cache.get(device)
        if cached is None:
            sinr, rate, black = (
                torch.from_numpy(self._flat[k].copy()).to(device)
                for k in ("sinr_db", "rate_bps", "blackout")
            )
            cached = self._device_cache[device] = (sinr, rate, black)
        return cached

    def measure(self, pos: torch.Tensor) -> LinkReport:
        """Link report at (..., 2) int64 in-map (row, col) positions, on `pos.device`.

        SINR/rate/blackout are the twin's true values (not the exposed map): D-Net reports them
        for rewards and metrics; rate is 0 already below −6.934 dB, blackout only below κ.

        Raises:
            ValueError: ``pos`` is not (..., 2) integer (row, col) pairs, or one lies off the
                map (a negative row would otherwise wrap around to the other edge).
        """
        pos = self.check_positions(pos)
        sinr, rate, black = self._tensors(pos.device)
        flat = pos[..., 0] * self._shape[1] + pos[..., 1]
        return LinkReport(sinr[flat], rate[flat], black[flat])

    def check_positions(self, pos: object) -> torch.Tensor:
        """``pos`` as an int64 (..., 2) tensor of on-map (row, col) cells, else a ValueError
        naming the first bad position and the map size (measure is called once per pool map,
        not per step, so the check costs nothing that matters)."""
        t = pos if isinstance(pos, torch.Tensor) else torch.as_tensor(np.asarray(pos))
        h, w = self._shape
        if t.dim() == 0 or t.shape[-1] != 2:
            raise ValueError(f"measure: positions must be (..., 2) (row, col) pairs, got shape "
                             f"{tuple(t.shape)}")
        if t.is_floating_point() or t.is_complex() or t.dtype == torch.bool:
            raise ValueError(f"measure: positions must be integers (row, col), got {t.dtype}")
        t = t.to(torch.int64)
        off = (t[..., 0] < 0) | (t[..., 0] >= h) | (t[..., 1] < 0) | (t[..., 1] >= w)
        if bool(off.any()):
            first = t.reshape(-1, 2)[off.reshape(-1)][0].tolist()
            raise ValueError(f"measure: position (row, col) = {tuple(first)} is off the {h}x{w} "
                             f"map (rows 0..{h - 1}, cols 0..{w - 1}); {int(off.sum())} of "
                             f"{off.numel()} positions are off it")
        return t

    def report_paths(
        self, paths: np.ndarray | torch.Tensor, valid: np.ndarray | torch.Tensor | None = None
    ) -> dict[str, np.ndarray]:
        """Per-step and per-agent link quality along agents' paths (used by evaluation).

        Args:
            paths: (T, N, 2) int (row, col) of each agent at each step.
            valid: optional (T, N) bool, steps to count (e.g. before an agent finished).

        Returns:
            sinr_db, rate_bps (T, N) float32, blackout (T, N) bool; per agent (N,):
            mean_sinr_db (mean of dB values over valid steps, NaN if none), min_sinr_db,
            mean_rate_bps, blackout_steps (int64).
        """
        p = paths.detach().cpu().numpy() if isinstance(paths, torch.Tensor) else np.asarray(paths)
        if p.ndim != 3 or p.shape[-1] != 2:
            raise ValueError(f"paths must have shape (T, N, 2), got {p.shape}")
        p = self.check_positions(p.astype(np.int64)).numpy()
        flat = p[..., 0] * self._shape[1] + p[..., 1]  # (T, N)
        sinr = self._flat["sinr_db"][flat]
        rate = self._flat["rate_bps"][flat]
        black = self._flat["blackout"][flat]
        if valid is None:
            v = np.ones(flat.shape, dtype=bool)
        else:
            v = (
                valid.detach().cpu().numpy()
                if isinstance(valid, torch.Tensor)
                else np.asarray(valid)
            )
            v = v.astype(bool).reshape(flat.shape)
        n_valid = v.sum(axis=0)  # (N,)
        with np.errstate(invalid="ignore", divide="ignore"):
            mean_sinr = np.where(n_valid > 0, np.where(v, sinr, 0.0).sum(0) / n_valid, np.nan)
            mean_rate = np.where(n_valid > 0, np.where(v, rate, 0.0).sum(0) / n_valid, np.nan)
        min_sinr = np.where(n_valid > 0, np.where(v, sinr, np.inf).min(axis=0), np.nan)
        return {
            "sinr_db": sinr,
            "rate_bps": rate,
            "blackout": black,
            "mean_sinr_db": mean_sinr.astype(np.float32),
            "min_sinr_db": min_sinr.astype(np.float32),
            "mean_rate_bps": mean_rate.astype(np.float32),
            "blackout_steps": (black & v).sum(axis=0).astype(np.int64),
        }


_NETWORKS: WeakKeyDictionary[NetworkTwin, WirelessNetwork] = WeakKeyDictionary()


def build_network(
    grid: object, cfg: WirelessConfig | None = None, seed: int = 0
) -> WirelessNetwork:
    """D-Net for this grid: the NetworkView of a map (GridMap or (H, W) bool array).

    The one builder every layer calls (the env's pool maps, evaluation's SINR maps and link
    metrics, the plot CLI). ``cfg=None`` is ``WirelessConfig()``: the map family's default
    deployment. Cached per (map content, config, seed), so callers never keep their own copy.
    """
    twin = get_twin(grid, cfg, seed)
    net = _NETWORKS.get(twin)
    if net is None:
        net = _NETWORKS[twin] = WirelessNetwork(twin)
    return net


@dataclass(frozen=True, eq=False)
class GridNetworkBuilder:
    """``builder(grid, seed) -> build_network(grid, cfg, seed)``, as the env takes it.

    A picklable object rather than a closure, so an env built with it can go to a worker
    process. ``cache_key`` lets the env keep the link tables it derives per (map, key, seed).

    Attributes:
        cfg: D-Net parameters; None = ``WirelessConfig()``.
        seed: a fixed network seed that replaces the env's per-pool-map seed (the evaluation
            measures every policy on the network of its ``wireless_seed``); None = the env's.
    """

    cfg: WirelessConfig | None = None
    seed: int | None = None

    def __call__(self, grid: object, seed: int = 0) -> WirelessNetwork:
        return build_network(grid, self.cfg, seed if self.seed is None else self.seed)

    @property
    def cache_key(self) -> str:
        """The config's canonical key, plus the fixed seed when there is one."""
        key = (self.cfg if self.cfg is not None else WirelessConfig()).cache_key()
        return key if self.seed is None else f"{key}|seed={self.seed}"
