"""Default site layouts per map family, chosen so that the network matters (docs/wireless.md "Decisions").

All defaults are macro sites *outside* the map (35 m masts, 8° tilt): closer than ~100 m the
vertical pattern sits on its SLA floor and every sector looks alike, so in-map sites give an
interference-limited, almost flat SINR of −3…+2 dB (measured, docs/wireless.md). From 200–600 m
the sector pattern shapes the map and the per-run penetration loss turns walls and shelves into
coverage holes. Distances are measured from the nearest map edge, in metres; docs/wireless.md lists
the blackout share and SINR percentiles each layout gives.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from panama.wireless.config import DeploymentConfig

# (height_m, width_m) of the map -> list of (x_m, y_m) sites.
Layout = Callable[[float, float], list[list[float]]]


def west_north(distance_m: float) -> Layout:
    """Two sites: `distance_m` beyond the west and the north edge, centred on the map."""
    return lambda h, w: [[-distance_m, h / 2.0], [w / 2.0, -distance_m]]


def west_south(distance_m: float) -> Layout:
    """Two sites: `distance_m` beyond the west and the south edge, centred on the map."""
    return lambda h, w: [[-distance_m, h / 2.0], [w / 2.0, h + distance_m]]


def west_north_east(distance_m: float) -> Layout:
    """Three sites: `distance_m` beyond the west, north and east edges, centred on the map."""
    return lambda h, w: [[-distance_m, h / 2.0], [w / 2.0, -distance_m], [w + distance_m, h / 2.0]]


def _generic(h: float, w: float) -> list[list[float]]:
    """Fallback scaled by map size: W+N sites 200 m + 3 map extents away, at most 600 m."""
    return west_north(min(600.0, 200.0 + 3.0 * max(h, w)))(h, w)


# Family (map-name prefix) -> layout. Measured in docs/wireless.md; keep both in sync.
FAMILY_LAYOUTS: dict[str, Layout] = {
    "warehouse": west_north_east(200.0),
    "random": west_north(400.0),
    "room": west_north(200.0),
    "maze": west_north(400.0),
    "empty": west_south(150.0),
    "den": west_north(300.0),
    "generic": _generic,
}


def map_family(name: str) -> str:
    """Family of a map from its name prefix ("warehouse-10-20-10-2-1" -> "warehouse")."""
    base = name.replace("\\", "/").rsplit("/", 1)[-1].lower()
    for family in FAMILY_LAYOUTS:
        if family != "generic" and base.startswith(family):
            return family
    return "generic"


def default_deployment(
    blocked: np.ndarray, name: str = "grid", cell_size_m: float = 1.0
) -> DeploymentConfig:
    """The family default for a map of this name and shape (30/150/270° tri-sector sites)."""
    h, w = np.asarray(blocked).shape
    sites = FAMILY_LAYOUTS[map_family(name)](h * cell_size_m, w * cell_size_m)
    return DeploymentConfig(sites=[[float(x), float(y)] for x, y in sites], cell_size_m=cell_size_m)
