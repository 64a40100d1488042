"""Correlated shadowing by circulant embedding (docs/wireless.md §3 and §8)."""

from __future__ import annotations

import numpy as np
import pytest

from panama.wireless.shadowing import (
    _torus_lags_m,
    gaussian_fields,
    implied_covariance,
    site_fields,
)


@pytest.mark.parametrize(("dcorr", "pad", "bound"), [(37.0, 3, 0.0005), (50.0, 3, 0.0021)])
def test_implied_covariance_warehouse_grid(dcorr: float, pad: int, bound: float) -> None:
    """161×63 map, 1 m cells: the embedding's covariance matches exp(−r/d) at lags 1–160 cells."""
    ny, nx = 63, 161
    cov = implied_covariance(ny, nx, 1.0, dcorr, pad)
    i, j = np.meshgrid(np.arange(ny), np.arange(nx), indexing="ij")
    err = np.abs(cov - np.exp(-np.hypot(i, j) / dcorr))
    assert err[0, 1:161].max() <= 0.01  # lags 1..160 along the long axis
    assert err.max() <= 0.01
    assert err.max() <= bound  # the spec's quoted error for p = 3
    assert cov[0, 0] == pytest.approx(1.0, abs=0.01)


def test_embedding_negative_eigenvalues_are_tiny() -> None:
    my, mx = 3 * 63, 3 * 161
    for dcorr in (37.0, 50.0):
        lam = np.fft.fft2(np.exp(-_torus_lags_m(my, mx, 1.0) / dcorr)).real
        assert lam.min() >= -0.003 * lam.max()


def _lag_corr(a: np.ndarray, b: np.ndarray) -> float:
    return float((a * b).mean() / np.sqrt((a * a).mean() * (b * b).mean()))


@pytest.mark.parametrize("dcorr", [5.0, 8.0])
def test_statistics_of_300_fields(dcorr: float) -> None:
    """300 seeded fields: lag correlation within ±0.05 of exp(−r/d), variance within ±10%.

    d is a few cells so that a 40×40 grid holds many correlation lengths (at d = 37 m the ensemble
    of 300 nearly constant fields is too small for a ±10% variance check, docs/wireless.md §3).
    """
    sigma, n = 10.0, 40
    rng = np.random.default_rng(1234)
    f = sigma * gaussian_fields(300, n, n, 1.0, dcorr, rng)  # (300, 40, 40)
    assert f.shape == (300, n, n)
    var = (f**2).mean(axis=0)  # ensemble variance per cell (true mean is 0)
    assert abs(var.mean() / sigma**2 - 1.0) <= 0.10
    for lag in (1, 3, 8, 16):
        expected = np.exp(-lag / dcorr)
        assert abs(_lag_corr(f[:, :, :-lag], f[:, :, lag:]) - expected) <= 0.05, lag
        assert abs(_lag_corr(f[:, :-lag, :], f[:, lag:, :]) - expected) <= 0.05, lag
    r_diag = _lag_corr(f[:, :-6, :-6], f[:, 6:, 6:])
    assert abs(r_diag - np.exp(-np.hypot(6, 6) / dcorr)) <= 0.05


def test_real_and_imaginary_fields_independent() -> None:
    rng = np.random.default_rng(7)
    f = gaussian_fields(300, 20, 20, 1.0, 10.0, rng)
    # Pairs (k, k + 150) come from the same FFT (real, imaginary part).
    c = (f[:150] * f[150:]).mean()
    assert abs(c) <= 0.05


def test_site_fields_scale_and_inter_site_correlation() -> None:
    rng = np.random.default_rng(3)
    draws = np.stack(
        [site_fields(2, 16, 16, 1.0, 6.0, 20.0, rng, inter_site_rho=0.5) for _ in range(200)]
    )  # (200, 2, 16, 16)
    corr = (draws[:, 0] * draws[:, 1]).mean() / 36.0
    assert abs(corr - 0.5) <= 0.06
    assert abs((draws**2).mean() / 36.0 - 1.0) <= 0.1
    assert np.all(site_fields(3, 4, 5, 1.0, 0.0, 10.0, rng) == 0.0)


def test_seeded_fields_reproducible() -> None:
    a = gaussian_fields(3, 10, 12, 1.0, 5.0, np.random.default_rng(11))
    b = gaussian_fields(3, 10, 12, 1.0, 5.0, np.random.default_rng(11))
    np.testing.assert_array_equal(a, b)
