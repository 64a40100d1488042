"""D-Net seen from the evaluation: the SINR map policies may use, and link metrics on paths.

D-Net is built once per (map, wireless seed) and process, with the map family's default
deployment (``WirelessConfig()``). When ``panama.wireless`` cannot build a network (module
missing, bad map), the metrics are NaN and a warning is logged once per map.
"""

from __future__ import annotations

import functools
import logging

import numpy as np

from panama.evaluation.types import LinkStats
from panama.mapf.checker import agent_costs
from panama.maps import GridMap

log = logging.getLogger(__name__)


@functools.lru_cache(maxsize=16)
def network_for(grid: GridMap, seed: int = 0):  # -> NetworkView | None
    """D-Net for ``grid`` with its default deployment, or None (logged) when unavailable."""
    try:
        from panama.wireless import build_network

        return build_network(grid, None, seed)  # None: the family's default deployment
    except Exception as exc:  # any failure here must not stop an evaluation run
        log.warning(
            "no D-Net for map %s (%s: %s); SINR columns will be NaN",
            grid.name,
            type(exc).__name__,
            exc,
        )
        return None


def sinr_map(grid: GridMap, seed: int = 0) -> np.ndarray | None:
    """(H, W) float32 normalized SINR in [0, 1] (what network-aware policies see), or None."""
    net = network_for(grid, seed)
    return None if net is None else np.asarray(net.exposed_map(), dtype=np.float32)


def link_stats(
    grid: GridMap, paths: np.ndarray, seed: int = 0, goals: np.ndarray | None = None
) -> LinkStats:
    """SINR statistics and blackout agent-steps along ``paths`` (T+1, N, 2).

    With ``goals`` (N, 2), agent i counts at steps t <= its cost (until it arrives at its goal
    for good), so agents idling on their goal while others finish do not dilute the numbers.
    """
    net = network_for(grid, seed)
    h, w = grid.shape
    inside = (paths[..., 0] >= 0) & (paths[..., 0] < h) & (paths[..., 1] >= 0) & (paths[..., 1] < w)
    if net is None or paths.ndim != 3 or paths.size == 0 or not inside.all():
        return LinkStats()  # no network, or a broken solution the checker already rejects
    mask = np.ones(paths.shape[:2], dtype=bool)  # (T+1, N)
    if goals is not None:
        costs = agent_costs(paths, goals)  # (N,)
        mask = np.arange(paths.shape[0])[:, None] <= costs[None, :]
    if hasattr(net, "report_paths"):
        report = net.report_paths(paths, mask)
        sinr, blackout = np.asarray(report["sinr_db"]), np.asarray(report["blackout"])
    else:  # any other NetworkView: its per-position link report
        import torch

        rep = net.measure(torch.as_tensor(np.ascontiguousarray(paths), dtype=torch.int64))
        sinr, blackout = rep.sinr_db.cpu().numpy(), rep.blackout.cpu().numpy()
    sinr = sinr.astype(np.float64)[mask]
    return LinkStats(float(sinr.mean()), float(sinr.min()), float(blackout[mask].sum()))


def sinr_db_map(grid: GridMap, seed: int = 0) -> np.ndarray | None:
    """(H, W) float32 SINR [dB] of every cell (NaN on obstacles) for plots, or None."""
    net = network_for(grid, seed)
    if net is None:
        return None
    cells = np.argwhere(np.ones(grid.shape, dtype=bool)).reshape(*grid.shape, 2)
    if hasattr(net, "report_paths"):
        db = np.asarray(net.report_paths(cells)["sinr_db"], dtype=np.float32)
    else:
        import torch

        db = net.measure(torch.as_tensor(cells)).sinr_db.cpu().numpy().astype(np.float32)
    return np.where(grid.free, db, np.nan).astype(np.float32)


def kappa_db() -> float:
    """D-Net's blackout threshold (dB); the paper's -8.47 when panama.wireless is absent."""
    try:
        from panama.wireless import KAPPA_DB

        return float(KAPPA_DB)
    except ImportError:
        return -8.47


__all__ = ["kappa_db", "link_stats", "network_for", "sinr_db_map", "sinr_map"]
