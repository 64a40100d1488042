"""Per-goal path tables, cached: distance to the goal and the next K planned cells of every cell.

An agent's planned path is the greedy descent of its BFS field with the tie-break order up, down,
left, right (``panama.planning.next_cells``). Precomputing, per goal, one row
``[d(c), next_1(c), ..., next_K(c)]`` for every cell c turns "distance + next K planned cells"
into a single row gather per agent and step (one cache line instead of K + 1 dependent reads).
Rows are int16 when the map has fewer than 32768 cells, else int32.
"""

from __future__ import annotations

from collections import OrderedDict
from threading import Lock

import numpy as np
import torch

from panama.maps.grid import GridMap
from panama.planning import distance_fields

_DR = (-1, 1, 0, 0)  # neighbour order = action order up, down, left, right
_DC = (0, 0, -1, 1)


def successor_tables(fields: np.ndarray) -> np.ndarray:
    """Greedy next cell of every cell for each field.

    Args:
        fields: (A, H, W) int32 BFS distances, -1 on blocked / unreachable cells.

    Returns:
        (A, H*W) int64 flat successor cell; a cell is its own successor on the goal and where
        the goal is unreachable (the path stays put, as in ``next_cells``).
    """
    a, h, w = fields.shape
    flat = np.arange(h * w, dtype=np.int64).reshape(h, w)
    succ = np.broadcast_to(flat, (a, h, w)).copy()
    done = fields <= 0  # (A, H, W) already decided: goal, blocked or unreachable
    pad = np.pad(fields, ((0, 0), (1, 1), (1, 1)), constant_values=-2)
    for dr, dc in zip(_DR, _DC, strict=True):
        nb = pad[:, 1 + dr : 1 + dr + h, 1 + dc : 1 + dc + w]  # (A, H, W) neighbour distance
        take = ~done & (nb == fields - 1)
        succ[take] = np.broadcast_to(flat + (dr * w + dc), (a, h, w))[take]
        done |= take
    return succ.reshape(a, h * w)


def table_dtype(cells: int) -> torch.dtype:
    """int16 when every cell index and distance fits, else int32."""
    return torch.int16 if cells < 2**15 else torch.int32


def path_tables(fields: np.ndarray, k: int) -> np.ndarray:
    """(A, H, W) int32 fields -> (A, H*W, 1 + k) rows [distance, next k planned cells]."""
    a, h, w = fields.shape
    succ = successor_tables(fields)  # (A, H*W)
    out = np.empty((a, h * w, 1 + k), dtype=np.int64)
    out[..., 0] = fields.reshape(a, h * w)
    cur = np.broadcast_to(np.arange(h * w), (a, h * w))
    rows = np.arange(a)[:, None]
    for j in range(k):
        cur = succ[rows, cur]
        out[..., 1 + j] = cur
    return out


class FieldStore:
    """Process-wide LRU of path tables keyed by (map hash, goal cell, k), bounded by bytes."""

    def __init__(self, max_bytes: int = 512 * 2**20) -> None:
        self.max_bytes = max_bytes
        self._data: OrderedDict[tuple[str, int, int], torch.Tensor] = OrderedDict()
        self._bytes = 0
        self._lock = Lock()

    def __len__(self) -> int:
        return len(self._data)

    def lookup(self, grid: GridMap, goals: np.ndarray, k: int) -> torch.Tensor:
        """(A, 2) int goals on ``grid`` -> (A, H*W, 1 + k) path tables (CPU, ``table_dtype``)."""
        goals = np.asarray(goals, dtype=np.int64).reshape(-1, 2)
        key = grid.content_hash
        cells = (goals[:, 0] * grid.width + goals[:, 1]).tolist()
        found: dict[int, torch.Tensor] = {}
        with self._lock:
            for c in cells:
                hit = self._data.get((key, c, k))
                if hit is not None:
                    self._data.move_to_end((key, c, k))
                    found[c] = hit
        missing = sorted({c for c in cells if c not in found})
        if missing:
            miss = np.array([[c // grid.width, c % grid.width] for c in missing], dtype=np.int64)
            tables = path_tables(distance_fields(grid, miss), k)
            dtype = table_dtype(grid.height * grid.width)
            with self._lock:
                for j, c in enumerate(missing):
                    found[c] = torch.from_numpy(tables[j]).to(dtype)
                    self._put((key, c, k), found[c])
        return torch.stack([found[c] for c in cells])

    def _put(self, key: tuple[str, int, int], table: torch.Tensor) -> None:
        if key in self._data:
            return
        self._data[key] = table
        self._bytes += table.numel() * table.element_size()
        while self._bytes > self.max_bytes and len(self._data) > 1:
            _, old = self._data.popitem(last=False)
            self._bytes -= old.numel() * old.element_size()


FIELD_STORE = FieldStore()


def path_rows(paths: torch.Tensor, cell: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Distance and planned cells of each agent at ``cell``.

    Args:
        paths: (B, N, H*W, 1 + K) path tables of each agent's goal.
        cell: (B, N) int64 flat cells.

    Returns:
        dist (B, N) int64 and plan (B, N, K) int64 (padded with the goal once it is reached).
    """
    b, n, hw, width = paths.shape
    agent_base = torch.arange(b * n, device=cell.device).view(b, n) * hw
    rows = torch.index_select(paths.view(b * n * hw, width), 0, (agent_base + cell).view(-1))
    rows = rows.view(b, n, width).to(torch.int64)
    return rows[..., 0], rows[..., 1:]


__all__ = ["FIELD_STORE", "FieldStore", "path_rows", "path_tables", "successor_tables",
           "table_dtype"]
