"""3GPP sector antenna pattern (docs/wireless.md §2) and the BS-to-cell angles it is evaluated at."""

from __future__ import annotations

import numpy as np


def wrap180(angle_deg: np.ndarray | float) -> np.ndarray:
    """Wrap angles to [-180, 180)."""
    return (np.asarray(angle_deg, dtype=np.float64) + 180.0) % 360.0 - 180.0


def antenna_gain_dbi(
    phi_deg: np.ndarray | float,
    theta_deg: np.ndarray | float,
    g_max_dbi: float = 17.0,
    phi3_deg: float = 65.0,
    theta3_deg: float = 10.0,
    tilt_deg: float = 8.0,
    am_db: float = 25.0,
    slav_db: float = 20.0,
) -> np.ndarray:
    """G(φ, θ) = G_max − min(−[A_H(φ) + A_V(θ)], A_m) [dBi].

    Args:
        phi_deg: azimuth off boresight [deg] (wrapped to ±180 here).
        theta_deg: depression angle below the horizon seen from the BS [deg]; the tilt is
            positive downward, so the main beam sits at θ = tilt.
    """
    phi = wrap180(phi_deg)
    theta = np.asarray(theta_deg, dtype=np.float64)
    a_h = -np.minimum(12.0 * (phi / phi3_deg) ** 2, am_db)
    a_v = -np.minimum(12.0 * ((theta - tilt_deg) / theta3_deg) ** 2, slav_db)
    return g_max_dbi - np.minimum(-(a_h + a_v), am_db)


def azimuth_deg(dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
    """Azimuth of (dx, dy) measured from +x toward +y [deg] (see docs/wireless.md for axes)."""
    return np.degrees(np.arctan2(dy, dx))


def depression_deg(d2d_m: np.ndarray, h_bs_m: float, h_ut_m: float) -> np.ndarray:
    """θ = atan2(hBS − hUT, d2D): positive below the horizon."""
    return np.degrees(np.arctan2(h_bs_m - h_ut_m, np.asarray(d2d_m, dtype=np.float64)))
