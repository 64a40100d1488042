"""Sector antenna pattern against docs/wireless.md (exact to 1e-9)."""

from __future__ import annotations

import numpy as np
import pytest

from panama.wireless import antenna_gain_dbi
from panama.wireless.antenna import depression_deg, wrap180

# (φ, θ_dep) -> (G with A_m = 25, G with A_m = 20); G_max 17, 65°, 10°, tilt 8°, SLA_v 20.
TABLE = [
    (0.0, 8.0, 17.000, 17.000),
    (32.5, 8.0, 14.000, 14.000),
    (65.0, 8.0, 5.000, 5.000),
    (0.0, 13.0, 14.000, 14.000),
    (0.0, 3.0, 14.000, 14.000),
    (0.0, 0.0, 9.320, 9.320),
    (32.5, 13.0, 11.000, 11.000),
    (90.0, 8.0, 17.0 - 12.0 * (90.0 / 65.0) ** 2, -3.000),
    (180.0, 8.0, -8.000, -3.000),
    (180.0, 40.0, -8.000, -3.000),
    (60.0, 20.0, -8.000, -3.000),
]


@pytest.mark.parametrize(("phi", "theta", "g25", "g20"), TABLE)
def test_gain_table(phi: float, theta: float, g25: float, g20: float) -> None:
    assert float(antenna_gain_dbi(phi, theta)) == pytest.approx(g25, abs=1e-9)
    assert float(antenna_gain_dbi(phi, theta, am_db=20.0)) == pytest.approx(g20, abs=1e-9)


def test_gain_table_printed_values() -> None:
    """The 3-decimal values of the table: 90° off boresight is −6.006 dBi, θ = 0 is 9.320."""
    assert float(antenna_gain_dbi(90.0, 8.0)) == pytest.approx(-6.006, abs=5e-4)
    assert float(antenna_gain_dbi(0.0, 0.0)) == pytest.approx(17.0 - 12.0 * 0.64, abs=1e-9)


def test_depression_angles_and_boresight_gain() -> None:
    d = np.array([10.0, 50.0, 100.0, 238.37, 300.0])
    theta = depression_deg(d, 35.0, 1.5)
    np.testing.assert_allclose(theta, [73.379, 33.822, 18.521, 8.000, 6.372], atol=1e-3)
    d4 = np.array([10.0, 50.0, 100.0, 300.0])
    g = antenna_gain_dbi(0.0, depression_deg(d4, 35.0, 1.5))
    np.testing.assert_allclose(g, [-3.000, -3.000, 3.717, 16.682], atol=1e-3)
    # Main beam meets the ground at 33.5 / tan 8° = 238.37 m.
    assert float(
        antenna_gain_dbi(0.0, depression_deg(33.5 / np.tan(np.radians(8.0)), 35.0, 1.5))
    ) == pytest.approx(17.0, abs=1e-9)


@pytest.mark.parametrize(
    ("phi", "theta_zenith", "expected"),
    [
        (0.0, 90.0, 8.000),
        (30.0, 90.0, 8.0 - 12.0 * (30.0 / 65.0) ** 2),
        (65.0, 100.0, 8.0 - 12.0 - 12.0 * (10.0 / 65.0) ** 2),
        (120.0, 60.0, -22.000),
        (180.0, 170.0, -22.000),
    ],
)
def test_ns3_element_cross_check(phi: float, theta_zenith: float, expected: float) -> None:
    """38.901 element (65°/65°, A_m = SLA_v = 30, 8 dBi, no tilt); θ_dep = θ_zenith − 90."""
    g = antenna_gain_dbi(
        phi,
        theta_zenith - 90.0,
        g_max_dbi=8.0,
        phi3_deg=65.0,
        theta3_deg=65.0,
        tilt_deg=0.0,
        am_db=30.0,
        slav_db=30.0,
    )
    assert float(g) == pytest.approx(expected, abs=1e-9)


def test_ns3_printed_values() -> None:
    kw = dict(g_max_dbi=8.0, phi3_deg=65.0, theta3_deg=65.0, tilt_deg=0.0, am_db=30.0, slav_db=30.0)
    assert float(antenna_gain_dbi(30.0, 0.0, **kw)) == pytest.approx(5.444, abs=5e-4)
    assert float(antenna_gain_dbi(65.0, 10.0, **kw)) == pytest.approx(-4.284, abs=5e-4)


def test_azimuth_wraps() -> None:
    np.testing.assert_allclose(wrap180([190.0, -190.0, 360.0, 179.0]), [-170.0, 170.0, 0.0, 179.0])
    assert float(antenna_gain_dbi(400.0, 8.0)) == pytest.approx(float(antenna_gain_dbi(40.0, 8.0)))
    assert float(antenna_gain_dbi(-32.5, 8.0)) == pytest.approx(14.0, abs=1e-9)
