"""Distance fields and greedy-successor tables per goal, cached; planned paths as gathers.

An agent's planned path is the greedy descent of its BFS field with the tie-break order up, down,
left, right (``panama.planning.next_cells``). Precomputing, per goal, the successor of every cell
turns the next k planned cells into k gathers per step.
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
        (A, H*W) int32 flat successor cell; a cell is its own successor on the goal and where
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
    return succ.reshape(a, h * w).astype(np.int32)


class FieldStore:
    """Process-wide LRU of (distance, successor) tables keyed by (map hash, goal cell).

    Values are CPU tensors: dist (H*W,) int32 and succ (H*W,) int32.
    """

    def __init__(self, max_bytes: int = 512 * 2**20) -> None:
        self.max_bytes = max_bytes
        self._data: OrderedDict[tuple[str, int], tuple[torch.Tensor, torch.Tensor]] = OrderedDict()
        self._bytes = 0
        self._lock = Lock()

    def __len__(self) -> int:
        return len(self._data)

    def lookup(self, grid: GridMap, goals: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
        """(A, 2) int goals on ``grid`` -> dist (A, H*W) int32, succ (A, H*W) int32 (CPU)."""
        goals = np.asarray(goals, dtype=np.int64).reshape(-1, 2)
        key = grid.content_hash
        cells = (goals[:, 0] * grid.width + goals[:, 1]).tolist()
        found: dict[int, tuple[torch.Tensor, torch.Tensor]] = {}
        with self._lock:
            for c in cells:
                hit = self._data.get((key, c))
                if hit is not None:
                    self._data.move_to_end((key, c))
                    found[c] = hit
        missing = sorted({c for c in cells if c not in found})
        if missing:
            miss = np.array([[c // grid.width, c % grid.width] for c in missing], dtype=np.int64)
            fields = distance_fields(grid, miss)  # (M, H, W) int32
            succ = successor_tables(fields)
            with self._lock:
                for j, c in enumerate(missing):
                    entry = (torch.from_numpy(fields[j].reshape(-1).copy()),
                             torch.from_numpy(succ[j]))
                    found[c] = entry
                    self._put((key, c), entry)
        dist = torch.stack([found[c][0] for c in cells])
        nxt = torch.stack([found[c][1] for c in cells])
        return dist, nxt

    def _put(self, key: tuple[str, int], entry: tuple[torch.Tensor, torch.Tensor]) -> None:
        if key in self._data:
            return
        self._data[key] = entry
        self._bytes += sum(t.numel() * t.element_size() for t in entry)
        while self._bytes > self.max_bytes and len(self._data) > 1:
            _, old = self._data.popitem(last=False)
            self._bytes -= sum(t.numel() * t.element_size() for t in old)


FIELD_STORE = FieldStore()


def planned_cells(succ: torch.Tensor, cell: torch.Tensor, k: int) -> torch.Tensor:
    """Next ``k`` cells of each agent's planned path.

    Args:
        succ: (B, N, H*W) int32 successor tables of each agent's goal.
        cell: (B, N) int64 current flat cells.
        k: number of steps.

    Returns:
        (B, N, k) int64 flat cells, padded with the goal once it is reached.
    """
    out = torch.empty(*cell.shape, k, dtype=torch.int64, device=cell.device)
    cur = cell.unsqueeze(-1)  # (B, N, 1)
    for j in range(k):
        cur = succ.gather(2, cur).to(torch.int64)
        out[..., j : j + 1] = cur
    return out


__all__ = ["FIELD_STORE", "FieldStore", "planned_cells", "successor_tables"]
