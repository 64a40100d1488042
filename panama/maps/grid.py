"""The grid map type shared by every twin: a boolean obstacle grid in (row, col)."""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from panama.utils.cache import content_hash

# Action order of the whole project: 0 stay, 1 up (row-1), 2 down (row+1), 3 left (col-1),
# 4 right (col+1). Planners, the env and the tie-breaks of planned paths all use it.
ACTION_DELTAS = np.array([[0, 0], [-1, 0], [1, 0], [0, -1], [0, 1]], dtype=np.int64)  # (5, 2)
ACTION_DELTAS.setflags(write=False)
ACTION_NAMES = ("stay", "up", "down", "left", "right")

# The largest map built or loaded, in cells (the largest MovingAI maps have about 1M): a typo
# such as random-100000-100000-10 is refused before numpy tries to allocate tens of GiB.
DEFAULT_MAX_CELLS = 2**24
MAX_CELLS_VARIABLE = "PANAMA_MAX_MAP_CELLS"


def max_cells() -> int:
    """The cell limit: ``$PANAMA_MAX_MAP_CELLS`` when set (a positive integer), else 2**24."""
    text = os.environ.get(MAX_CELLS_VARIABLE)
    if text is None:
        return DEFAULT_MAX_CELLS
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise ValueError(f"{MAX_CELLS_VARIABLE} must be a positive integer, got {text!r}")
    return value


def check_cells(height: int, width: int) -> None:
    """A ValueError, before any allocation, for a map of more than :func:`max_cells` cells."""
    limit = max_cells()
    if height * width > limit:
        raise ValueError(f"a {height}x{width} map has {height * width} cells, over the limit of "
                         f"{limit} (set {MAX_CELLS_VARIABLE} to allow larger maps)")


@dataclass(frozen=True, eq=False)
class GridMap:
    """An immutable 4-connected grid.

    Attributes:
        blocked: (H, W) bool, True where a cell is an obstacle.
        name: human-readable name (MovingAI map name, family name + seed, or "ascii").
    """

    blocked: np.ndarray
    name: str = "grid"
    _hash: str = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        arr = np.array(self.blocked, dtype=bool, copy=True)
        if arr.ndim != 2 or arr.shape[0] == 0 or arr.shape[1] == 0:
            raise ValueError(
                f"GridMap.blocked must be a non-empty 2-D array, got shape {arr.shape}"
            )
        arr.setflags(write=False)
        object.__setattr__(self, "blocked", arr)
        object.__setattr__(self, "_hash", content_hash(arr))

    @property
    def height(self) -> int:
        return int(self.blocked.shape[0])

    @property
    def width(self) -> int:
        return int(self.blocked.shape[1])

    @property
    def shape(self) -> tuple[int, int]:
        return (self.height, self.width)

    @property
    def free(self) -> np.ndarray:
        """(H, W) bool, True where a cell is passable."""
        return ~self.blocked

    @property
    def num_free(self) -> int:
        return int(self.free.sum())

    @property
    def content_hash(self) -> str:
        """Stable SHA-1 of shape and cells; the key for distance-field and SINR caches."""
        return self._hash

    def __eq__(self, other: object) -> bool:
        return isinstance(other, GridMap) and other.content_hash == self.content_hash

    def __hash__(self) -> int:
        return hash(self._hash)

    def in_bounds(self, pos: np.ndarray) -> np.ndarray:
        """(..., 2) int positions -> (...,) bool, True inside the map."""
        pos = np.asarray(pos)
        return (
            (pos[..., 0] >= 0)
            & (pos[..., 0] < self.height)
            & (pos[..., 1] >= 0)
            & (pos[..., 1] < self.width)
        )

    def is_free(self, pos: np.ndarray) -> np.ndarray:
        """(..., 2) int positions -> (...,) bool, True on passable in-map cells."""
        pos = np.asarray(pos, dtype=np.int64)
        inside = self.in_bounds(pos)
        r = np.where(inside, pos[..., 0], 0)
        c = np.where(inside, pos[..., 1], 0)
        return inside & ~self.blocked[r, c]

    def to_ascii(self) -> str:
        """'.' free, '#' blocked, one line per row."""
        return "\n".join("".join("#" if b else "." for b in row) for row in self.blocked)


def as_blocked(grid: GridMap | np.ndarray) -> np.ndarray:
    """Accept a GridMap or a raw (H, W) bool obstacle array; return the (H, W) bool array."""
    if isinstance(grid, GridMap):
        return grid.blocked
    arr = np.asarray(grid, dtype=bool)
    if arr.ndim != 2:
        raise ValueError(f"expected an (H, W) obstacle grid, got shape {arr.shape}")
    return arr
