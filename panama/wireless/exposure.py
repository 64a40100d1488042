"""What D-Net exposes of its SINR map (docs/wireless.md "buffer zone"): full, quantized, coarse."""

from __future__ import annotations

import numpy as np

from panama.wireless.config import ExposureConfig


def quantize(norm_map: np.ndarray, levels: int) -> np.ndarray:
    """Round to `levels` equally spaced values {0, 1/(k−1), …, 1}."""
    k = levels - 1
    return np.round(np.asarray(norm_map, dtype=np.float64) * k) / k


def block_mean(norm_map: np.ndarray, free: np.ndarray, block: int) -> np.ndarray:
    """Mean over the free cells of each b×b block (edge blocks may be partial), per cell."""
    h, w = norm_map.shape
    ph, pw = -h % block, -w % block
    vals = np.pad(np.where(free, norm_map, 0.0), ((0, ph), (0, pw)))
    cnt = np.pad(free.astype(np.float64), ((0, ph), (0, pw)))
    bh, bw = vals.shape[0] // block, vals.shape[1] // block
    s = vals.reshape(bh, block, bw, block).sum(axis=(1, 3))
    c = cnt.reshape(bh, block, bw, block).sum(axis=(1, 3))
    mean = np.divide(s, c, out=np.zeros_like(s), where=c > 0)  # (bh, bw)
    return np.repeat(np.repeat(mean, block, axis=0), block, axis=1)[:h, :w]


def apply_exposure(norm_map: np.ndarray, free: np.ndarray, cfg: ExposureConfig) -> np.ndarray:
    """(H, W) normalised SINR -> (H, W) float32 exposed map in [0, 1], zero on obstacles."""
    norm_map = np.asarray(norm_map, dtype=np.float64)
    free = np.asarray(free, dtype=bool)
    if cfg.mode == "quantized":
        out = quantize(norm_map, cfg.levels)
    elif cfg.mode == "coarse":
        out = block_mean(norm_map, free, cfg.block)
    else:
        out = norm_map
    out = np.where(free, np.clip(out, 0.0, 1.0), 0.0).astype(np.float32)
    out.setflags(write=False)
    return out
