"""Noise, CQI, rate, normalisation and blackout against docs/wireless.md–§10.6."""

from __future__ import annotations

import numpy as np
import pytest

from panama.wireless import (
    KAPPA_DB,
    blackout_mask,
    cqi_from_sinr,
    noise_dbm,
    normalize_sinr,
    rate_bps,
    spectral_efficiency,
)
from panama.wireless.link import CQI_SE, CQI_THRESHOLDS_DB


@pytest.mark.parametrize(
    ("bandwidth", "nf", "expected"),
    [(10e6, 7.0, -97.000), (10e6, 5.0, -99.000), (9e6, 7.0, -97.458), (180e3, 7.0, -114.447)],
)
def test_noise(bandwidth: float, nf: float, expected: float) -> None:
    exact = -174.0 + 10.0 * np.log10(bandwidth) + nf
    assert noise_dbm(bandwidth, nf) == pytest.approx(exact, abs=1e-9)
    assert noise_dbm(bandwidth, nf) == pytest.approx(expected, abs=5e-4)


@pytest.mark.parametrize("table", ["vienna", "community"])
def test_cqi_thresholds_exact(table: str) -> None:
    thr = CQI_THRESHOLDS_DB[table]
    assert thr.shape == (15,)
    np.testing.assert_array_equal(cqi_from_sinr(thr, table), np.arange(1, 16))
    np.testing.assert_array_equal(cqi_from_sinr(np.nextafter(thr, -np.inf), table), np.arange(15))


def test_cqi_threshold_values() -> None:
    assert cqi_from_sinr(-6.934) == 1
    assert cqi_from_sinr(-6.9341) == 0
    assert cqi_from_sinr(19.83) == 15
    assert cqi_from_sinr(-6.7, "community") == 1
    assert cqi_from_sinr(22.7, "community") == 15
    assert CQI_THRESHOLDS_DB["vienna"][5] == 2.697


# SINR, CQI vienna, SE, R [Mb/s], CQI community, R community, 36.942-A R, ŝ (docs/wireless.md)
TABLE = [
    (-12.0, 0, 0.0, 0.0, 0, 0.0, 0.0, 0.0),
    (-8.47, 0, 0.0, 0.0, 0, 0.0, 1.151, 0.0382),
    (-7.0, 0, 0.0, 0.0, 0, 0.0, 1.575, 0.0750),
    (-6.9, 1, 0.1523, 1.523, 0, 0.0, 1.608, 0.0775),
    (-5.0, 2, 0.2344, 2.344, 1, 1.523, 2.378, 0.1250),
    (0.0, 4, 0.6016, 6.016, 3, 3.770, 6.000, 0.2500),
    (5.0, 7, 1.4766, 14.766, 6, 11.758, 12.344, 0.3750),
    (10.0, 9, 2.4063, 24.063, 8, 19.141, 20.757, 0.5000),
    (15.0, 12, 3.9023, 39.023, 11, 33.223, 30.167, 0.6250),
    (20.0, 15, 5.5547, 55.547, 13, 45.234, 39.949, 0.7500),
    (25.0, 15, 5.5547, 55.547, 15, 55.547, 44.000, 0.8750),
]


@pytest.mark.parametrize(("sinr", "cqi", "se", "r", "cqi_c", "r_c", "r_sh", "s_hat"), TABLE)
def test_sinr_to_rate_table(
    sinr: float, cqi: int, se: float, r: float, cqi_c: int, r_c: float, r_sh: float, s_hat: float
) -> None:
    assert cqi_from_sinr(sinr, "vienna") == cqi
    assert cqi_from_sinr(sinr, "community") == cqi_c
    assert spectral_efficiency(sinr, "vienna") == pytest.approx(se, abs=1e-12)
    assert rate_bps(sinr, 10e6) / 1e6 == pytest.approx(r, abs=1e-9)
    assert rate_bps(sinr, 10e6, "community") / 1e6 == pytest.approx(r_c, abs=1e-9)
    assert rate_bps(sinr, 10e6, "shannon_36942") / 1e6 == pytest.approx(r_sh, abs=5e-4)
    assert float(normalize_sinr(sinr)) == pytest.approx(s_hat, abs=5e-5)


def test_rate_overhead_and_se_table() -> None:
    assert CQI_SE.shape == (16,)
    assert rate_bps(10.0, 10e6, overhead=0.25) == pytest.approx(0.75 * 24.063e6)
    assert rate_bps(-10.5, 10e6, "shannon_36942") == 0.0


def test_normalize_clips() -> None:
    np.testing.assert_allclose(normalize_sinr([-40.0, -10.0, 30.0, 55.0]), [0.0, 0.0, 1.0, 1.0])
    assert float(normalize_sinr(0.0, lo_db=-20.0, hi_db=20.0)) == 0.5


def test_blackout_threshold_is_literal_and_strict() -> None:
    assert KAPPA_DB == -8.47
    sinr = np.array([-8.5, -8.47, -8.0, -6.935])
    np.testing.assert_array_equal(blackout_mask(sinr), [True, False, False, False])
    # [κ, −6.934) has zero rate but is not blackout.
    assert (rate_bps(sinr[1:], 10e6) == 0.0).all()


def test_unknown_table() -> None:
    with pytest.raises(ValueError, match="CQI table"):
        cqi_from_sinr(0.0, "nope")
    with pytest.raises(ValueError, match="rate table"):
        rate_bps(0.0, 10e6, "nope")
