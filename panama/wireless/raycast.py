"""Deterministic LoS on the occupancy grid by vectorised ray marching (docs/wireless.md).

For every target cell the 2-D segment from the BS to the cell centre is clipped to the map box and
sampled at ≤ `step_cells` spacing, all cells at once as a (P, K) array. A sample blocks when it lies
in an obstacle taller than the 3-D ray there, z(t) = hBS + (hUT − hBS)·t. The target's own cell and
the BS's own cell are skipped; cells outside the map count as free. Besides the LoS mask we count
the *obstacle runs* crossed (maximal blocked stretches along the ray), which the twin turns into a
penetration loss. Sampling may miss a corner clipped for less than one step: documented, accepted.
"""

from __future__ import annotations

import numpy as np

# Bound on P·K samples processed at once (memory ~ 20 bytes per sample).
_CHUNK_SAMPLES = 2_000_000


def _clip_entry(
    x0: float, y0: float, x1: np.ndarray, y1: np.ndarray, w: float, h: float
) -> np.ndarray:
    """Smallest t in [0, 1] at which segment (x0,y0)→(x1,y1) is inside [0,w]×[0,h] (Liang–Barsky).

    The targets are inside the box, so only the entry point needs clipping.
    """
    t0 = np.zeros_like(x1)
    for p0, p1, hi in ((x0, x1, w), (y0, y1, h)):
        dp = p1 - p0
        with np.errstate(divide="ignore", invalid="ignore"):
            ta = (0.0 - p0) / dp
            tb = (hi - p0) / dp
        t_in = np.where(dp != 0.0, np.minimum(ta, tb), -np.inf)
        t0 = np.maximum(t0, t_in)
    return np.clip(t0, 0.0, 1.0)


def los_and_runs(
    blocked: np.ndarray,
    bs_xy_cells: tuple[float, float],
    h_bs_m: float,
    h_ut_m: float,
    obstacle_height_m: float = np.inf,
    targets: np.ndarray | None = None,
    step_cells: float = 0.25,
) -> tuple[np.ndarray, np.ndarray]:
    """LoS flags and obstacle-run counts from one BS to target cells.

    Args:
        blocked: (H, W) bool obstacle grid.
        bs_xy_cells: BS position in cell units, x along columns, y along rows (cell (r, c) spans
            [c, c+1) × [r, r+1)).
        h_bs_m, h_ut_m: BS and UE heights; obstacles have height `obstacle_height_m` (inf: any
            obstacle blocks, the 2-D default).
        targets: (P, 2) int (row, col) target cells; default all cells in row-major order.
        step_cells: maximum sample spacing along the ray, in cells.

    Returns:
        los (P,) bool and runs (P,) int32: number of blocking runs crossed.
    """
    blocked = np.asarray(blocked, dtype=bool)
    h, w = blocked.shape
    if targets is None:
        rr, cc = np.divmod(np.arange(h * w), w)
        targets = np.stack([rr, cc], axis=1)
    targets = np.asarray(targets, dtype=np.int64).reshape(-1, 2)
    n = targets.shape[0]
    runs = np.zeros(n, dtype=np.int32)
    if n == 0 or not blocked.any():
        return np.ones(n, dtype=bool), runs

    x0, y0 = float(bs_xy_cells[0]), float(bs_xy_cells[1])
    x1 = targets[:, 1] + 0.5  # (P,)
    y1 = targets[:, 0] + 0.5
    t_in = _clip_entry(x0, y0, x1, y1, float(w), float(h))
    seg_len = (1.0 - t_in) * np.hypot(x1 - x0, y1 - y0)  # in-map length, cells
    k = max(2, int(np.ceil(seg_len.max() / step_cells)) + 1)
    frac = (np.arange(k, dtype=np.float64) + 0.5) / k  # (K,) midpoints in the clipped segment

    flat = blocked.ravel()
    own = targets[:, 0] * w + targets[:, 1]  # (P,) target cell index
    bs_inside = 0.0 <= x0 < w and 0.0 <= y0 < h
    bs_cell = int(y0) * w + int(x0) if bs_inside else -1
    finite = np.isfinite(obstacle_height_m)
    chunk = max(1, _CHUNK_SAMPLES // k)
    for s in range(0, n, chunk):
        e = min(n, s + chunk)
        t = t_in[s:e, None] + (1.0 - t_in[s:e, None]) * frac[None, :]  # (p, K) full-segment t
        xs = x0 + (x1[s:e, None] - x0) * t
        ys = y0 + (y1[s:e, None] - y0) * t
        ci = np.clip(xs.astype(np.int64), 0, w - 1)
        ri = np.clip(ys.astype(np.int64), 0, h - 1)
        idx = ri * w + ci  # (p, K)
        hit = flat[idx] & (idx != own[s:e, None]) & (idx != bs_cell)
        if finite:
            z = h_bs_m + (h_ut_m - h_bs_m) * t
            hit &= obstacle_height_m > z
        starts = hit[:, 0].astype(np.int32) + (hit[:, 1:] & ~hit[:, :-1]).sum(
            axis=1, dtype=np.int32
        )
        runs[s:e] = starts
    return runs == 0, runs
