"""Tiny ASCII maps for tests and examples: '.' free, '#' (or '@') blocked."""

from __future__ import annotations

import numpy as np

from panama.maps.errors import MapFormatError
from panama.maps.grid import GridMap


def parse_ascii(text: str, name: str = "ascii") -> GridMap:
    """Parse a rectangular ASCII drawing; blank leading/trailing lines and indentation are ignored."""
    rows = [line.strip() for line in text.strip("\n").splitlines()]
    rows = [r for r in rows if r]
    if not rows:
        raise MapFormatError(name, None, "empty ASCII map")
    width = len(rows[0])
    blocked = np.zeros((len(rows), width), dtype=bool)
    for r, row in enumerate(rows):
        if len(row) != width:
            raise MapFormatError(name, r + 1, f"row has {len(row)} cells, expected {width}")
        for c, ch in enumerate(row):
            if ch in "#@":
                blocked[r, c] = True
            elif ch != ".":
                raise MapFormatError(
                    name, r + 1, f"unknown cell {ch!r} at column {c}; use '.' or '#'"
                )
    return GridMap(blocked, name=name)
