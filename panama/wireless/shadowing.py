"""Spatially correlated Gaussian fields by circulant embedding (docs/wireless.md §3).

The field has covariance σ²·exp(−‖Δx‖/d_corr) exactly up to the clipping of the (tiny) negative
eigenvalues of the embedding; one complex FFT gives two independent fields (real, imaginary part).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np


def _torus_lags_m(my: int, mx: int, cell_m: float) -> np.ndarray:
    i = np.arange(my)
    j = np.arange(mx)
    di = np.minimum(i, my - i)[:, None]
    dj = np.minimum(j, mx - j)[None, :]
    return cell_m * np.hypot(di, dj)  # (My, Mx)


@lru_cache(maxsize=32)
def embedding_eigenvalues(
    ny: int, nx: int, cell_m: float, dcorr_m: float, pad: int = 3
) -> np.ndarray:
    """Clipped eigenvalues λ ≥ 0 of the circulant embedding, shape (pad·ny, pad·nx), read-only."""
    my, mx = pad * ny, pad * nx
    cov = np.exp(-_torus_lags_m(my, mx, cell_m) / dcorr_m)
    lam = np.maximum(np.fft.fft2(cov).real, 0.0)
    lam.setflags(write=False)
    return lam


def implied_covariance(ny: int, nx: int, cell_m: float, dcorr_m: float, pad: int = 3) -> np.ndarray:
    """Covariance the generator really produces at lags (0..ny-1, 0..nx-1), shape (ny, nx)."""
    lam = embedding_eigenvalues(ny, nx, cell_m, dcorr_m, pad)
    return np.fft.ifft2(lam).real[:ny, :nx]


def gaussian_fields(
    n: int,
    ny: int,
    nx: int,
    cell_m: float,
    dcorr_m: float,
    rng: np.random.Generator,
    pad: int = 3,
) -> np.ndarray:
    """n independent unit-variance fields, shape (n, ny, nx) float64.

    One complex draw gives two fields (its real and imaginary parts), so ⌈n/2⌉ draws make n.
    """
    if n == 0:
        return np.zeros((0, ny, nx))
    pairs = (n + 1) // 2
    lam = embedding_eigenvalues(ny, nx, cell_m, dcorr_m, pad)
    my, mx = lam.shape
    scale = np.sqrt(lam / (my * mx))
    z = rng.standard_normal((pairs, my, mx)) + 1j * rng.standard_normal((pairs, my, mx))
    f = np.fft.fft2(scale * z, axes=(-2, -1))[:, :ny, :nx]
    return np.concatenate([f.real, f.imag], axis=0)[:n]


def site_fields(
    n_sites: int,
    ny: int,
    nx: int,
    cell_m: float,
    sigma_db: float,
    dcorr_m: float,
    rng: np.random.Generator,
    inter_site_rho: float = 0.0,
    pad: int = 3,
) -> np.ndarray:
    """Shadowing per site [dB], shape (I, ny, nx): a_i = σ(√ρ·z_common + √(1−ρ)·z_i)."""
    if sigma_db == 0.0:
        return np.zeros((n_sites, ny, nx))
    extra = 1 if inter_site_rho > 0.0 else 0
    z = gaussian_fields(n_sites + extra, ny, nx, cell_m, dcorr_m, rng, pad)
    fields = z[:n_sites]
    if extra:
        fields = np.sqrt(inter_site_rho) * z[n_sites:] + np.sqrt(1.0 - inter_site_rho) * fields
    return sigma_db * fields
