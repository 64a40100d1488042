"""``make_map(name, seed)``: map families by MovingAI-style name, or a ``.map`` path."""

from __future__ import annotations

import functools
import re
from collections.abc import Callable
from pathlib import Path

from panama.maps.generators import empty_map, maze_map, random_map, room_map, warehouse_map
from panama.maps.grid import GridMap
from panama.maps.layouts import braided_maze_map, city_map, small_warehouse_map
from panama.maps.movingai import load_map

_Builder = Callable[[re.Match[str], int], GridMap]

# Each family is a name pattern and a builder; numbers in the name are the generator's parameters.
_FAMILIES: dict[str, tuple[re.Pattern[str], _Builder]] = {
    "random": (
        re.compile(r"random-(\d+)-(\d+)-(\d+(?:\.\d+)?)"),
        lambda m, s: random_map(int(m[1]), int(m[2]), float(m[3]), seed=s),
    ),
    "room": (
        re.compile(r"room-(\d+)-(\d+)-(\d+)"),
        lambda m, s: room_map(int(m[1]), int(m[2]), int(m[3]), seed=s),
    ),
    "warehouse": (
        re.compile(r"warehouse-(\d+)-(\d+)-(\d+)-(\d+)-(\d+)"),
        lambda m, s: warehouse_map(int(m[1]), int(m[2]), int(m[3]), int(m[4]), int(m[5])),
    ),
    "empty": (re.compile(r"empty-(\d+)-(\d+)"), lambda m, s: empty_map(int(m[1]), int(m[2]))),
    "maze": (
        re.compile(r"maze-(\d+)-(\d+)-(\d+)"),
        lambda m, s: maze_map(int(m[1]), int(m[2]), int(m[3]), seed=s),
    ),
    "braided-maze": (
        re.compile(r"maze-(\d+)-(\d+)-(\d+)-(\d+(?:\.\d+)?)"),
        lambda m, s: braided_maze_map(int(m[1]), int(m[2]), int(m[3]), float(m[4]), seed=s),
    ),
    "city": (
        re.compile(r"city-(\d+)-(\d+)"),
        lambda m, s: city_map(int(m[1]), int(m[2]), seed=s),
    ),
    "small-warehouse": (
        re.compile(r"warehouse-(\d+)-(\d+)-(\d+)-(\d+)-(\d+)-m"),
        lambda m, s: small_warehouse_map(int(m[1]), int(m[2]), int(m[3]), int(m[4]), int(m[5])),
    ),
}

MAP_FAMILIES = (
    "random-32-32-10",
    "random-32-32-20",
    "room-32-32-4",
    "warehouse-10-20-10-2-1",
    "empty-32-32",
    "maze-32-32-2",
)


def make_map(name: str | Path, seed: int = 0) -> GridMap:
    """Build a map by family name (e.g. ``"room-32-32-4"``, seeded) or load a ``.map`` file.

    Family names follow MovingAI's: ``random-H-W-D``, ``room-H-W-R``, ``warehouse-L-R-S-D-A``,
    ``empty-H-W``, ``maze-H-W-C``; and for the scale stages ``maze-H-W-C-L`` (L percent of
    the dead ends opened into loops), ``city-H-W`` and ``warehouse-L-R-S-M-E-m`` (S shelves of
    length L per row, R rows, side margin M, end margin E); the numbers are the generator's parameters, so any size works.
    The warehouse layout is deterministic and ignores the seed.
    """
    text = str(name)
    if text.endswith(".map") or Path(text).is_file():
        return load_map(text)
    for pattern, build in _FAMILIES.values():
        match = pattern.fullmatch(text)
        if match:
            try:
                return build(match, seed)
            except ValueError as exc:  # the generator's parameter check, with the name given
                raise ValueError(f"map {text!r}: {exc}") from None
    raise ValueError(
        f"unknown map {text!r}: expected a .map path or a family name like "
        f"{', '.join(MAP_FAMILIES)}"
    )


@functools.lru_cache(maxsize=64)
def cached_map(source: str, seed: int = 0) -> GridMap:
    """``make_map(source, seed)``, cached per process (maps are immutable).

    ``source`` is a family name or a ``.map`` path as a string (the cache key).
    """
    return make_map(source, seed=seed)
