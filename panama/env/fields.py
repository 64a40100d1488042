"""Per-goal path tables, cached: distance to the goal and the next K planned cells of every cell.

An agent's planned path is the greedy descent of its BFS field with the tie-break order up, down,
left, right (``panama.planning.next_cells``). Precomputing, per goal, one row
``[d(c), next_1(c), ..., next_K(c)]`` for every cell c turns "distance + next K planned cells"
into a single row gather per agent and step (one cache line instead of K + 1 dependent reads).
Rows are int16 when every distance fits, else int32.

With the env's ``blackout_cost`` (network on) the fields are the coverage-weighted cost-to-go
of :mod:`panama.planning.coverage` and the descent takes the first neighbour exactly the
current cell's step cost closer, so the planned path (the observation's waypoints, the
intentions other agents see) is the cheapest path that detours around blackout, and the
"distance" every consumer reads (priorities, shaping, the shield) is that cost.
"""

from __future__ import annotations

import hashlib
from typing import NamedTuple

import numba
import numpy as np
import torch

from panama.maps.grid import GridMap
from panama.planning import distance_fields
from panama.planning.coverage import cost_fields, step_costs
from panama.utils.cache import LRUCache


def table_dtype(cells: int, blackout_cost: int = 0) -> torch.dtype:
    """int16 when every cell index and distance (at most (1 + blackout_cost) per cell) fits,
    else int32."""
    return torch.int16 if cells * (1 + blackout_cost) < 2**15 else torch.int32


@numba.njit(cache=True, nogil=True)
def _path_tables(fields, k, out, cost):  # pragma: no cover - compiled
    a_total, h, w = fields.shape
    succ = np.empty(h * w, np.int64)
    for a in range(a_total):
        f = fields[a]
        for r in range(h):
            for c in range(w):
                d, s = f[r, c], r * w + c
                if d > 0:  # first neighbour one step (cost) closer: up, down, left, right
                    e = d - cost[r, c]
                    if r > 0 and f[r - 1, c] == e:
                        s -= w
                    elif r + 1 < h and f[r + 1, c] == e:
                        s += w
                    elif c > 0 and f[r, c - 1] == e:
                        s -= 1
                    elif c + 1 < w and f[r, c + 1] == e:
                        s += 1
                succ[r * w + c] = s
        for cell in range(h * w):
            out[a, cell, 0] = f[cell // w, cell % w]
            cur = cell
            for j in range(k):
                cur = succ[cur]
                out[a, cell, 1 + j] = cur


def path_tables(fields: np.ndarray, k: int, dtype: type = np.int64,
                cost: np.ndarray | None = None) -> np.ndarray:
    """(A, H, W) int32 fields -> (A, H*W, 1 + k) rows [distance, next k planned cells] of
    ``dtype`` (the store writes int16 / int32 tables directly); ``cost`` (H, W) int32 is the
    step cost the fields were built with (None: 1 everywhere, BFS fields).

    Compiled: a reset builds the tables of every new goal, and a vectorized numpy version (the
    reference in tests/env/test_path_tables.py) takes ~3 ms per 8 warehouse goals.
    """
    a, h, w = fields.shape
    out = np.empty((a, h * w, 1 + k), dtype=dtype)
    step = np.ones((h, w), np.int32) if cost is None else np.ascontiguousarray(cost, np.int32)
    if step.shape != (h, w):
        raise ValueError(f"cost has shape {step.shape}, the fields {(h, w)}")
    _path_tables(np.ascontiguousarray(fields, dtype=np.int32), k, out, step)
    return out


class StepCosts(NamedTuple):
    """A map's per-cell step cost (H, W) int32 (>= 1) and a digest of it (the store's key)."""

    cost: np.ndarray
    key: str

    @classmethod
    def of(cls, free: np.ndarray, blackout: np.ndarray, blackout_cost: int) -> StepCosts:
        cost = step_costs(free, blackout, blackout_cost)
        return cls(cost, hashlib.sha1(cost.tobytes() + str(cost.shape).encode()).hexdigest()[:16])


class FieldStore:
    """Process-wide LRU of path tables keyed by (map hash, goal cell, k), bounded by bytes."""

    def __init__(self, max_bytes: int = 512 * 2**20) -> None:
        self._tables: LRUCache[tuple[str, int, int], torch.Tensor] = LRUCache(max_bytes)

    @property
    def max_bytes(self) -> int:
        """The bound; an env raises it to its ``field_cache_mb`` (never lowers it)."""
        return self._tables.max_size

    @max_bytes.setter
    def max_bytes(self, value: int) -> None:
        self._tables.max_size = value

    def __len__(self) -> int:
        return len(self._tables)

    def lookup(self, grid: GridMap, goals: np.ndarray, k: int,
               out: torch.Tensor | None = None, costs: StepCosts | None = None) -> torch.Tensor:
        """(A, 2) int goals on ``grid`` -> (A, H*W, 1 + k) path tables (``table_dtype``), on the
        CPU, or copied into ``out`` (any device; one copy instead of stack + copy); with
        ``costs``, of the coverage-weighted cost-to-go."""
        goals = np.asarray(goals, dtype=np.int64).reshape(-1, 2)
        key = grid.content_hash if costs is None else f"{grid.content_hash}:{costs.key}"
        cells = (goals[:, 0] * grid.width + goals[:, 1]).tolist()
        found: dict[int, torch.Tensor] = {}
        for c in cells:
            hit = self._tables.get((key, c, k))
            if hit is not None:
                found[c] = hit
        missing = sorted({c for c in cells if c not in found})
        if missing:
            miss = np.array([[c // grid.width, c % grid.width] for c in missing], dtype=np.int64)
            extra = 0 if costs is None else int(costs.cost.max()) - 1
            dtype = table_dtype(grid.height * grid.width, extra)
            np_dtype = np.int16 if dtype == torch.int16 else np.int32
            if costs is None:
                fields, step = distance_fields(grid, miss), None
            else:
                step = costs.cost
                fields = cost_fields(grid.free, step, miss)
            tables = torch.from_numpy(path_tables(fields, k, np_dtype, step))
            for j, c in enumerate(missing):
                # its own storage, so the LRU frees it alone
                found[c] = self._tables.put((key, c, k), tables[j].clone())
        if out is None:
            return torch.stack([found[c] for c in cells])
        for j, c in enumerate(cells):
            out[j].copy_(found[c])
        return out


FIELD_STORE = FieldStore()


def path_rows(paths: torch.Tensor, cell: torch.Tensor,
              rows: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """Distance and planned cells of each agent at ``cell``.

    Args:
        paths: (B, N, H*W, 1 + K) path tables of each agent's goal.
        cell: (B, N) int64 flat cells, or (R, N) for the envs ``rows`` (R,) only.

    Returns:
        dist (B, N) int64 and plan (B, N, K) int64 (padded with the goal once it is reached).
    """
    b, n, hw, width = paths.shape
    envs = torch.arange(b, device=cell.device) if rows is None else rows
    agent_base = (envs.unsqueeze(-1) * n + torch.arange(n, device=cell.device)) * hw
    out = torch.index_select(paths.view(b * n * hw, width), 0, (agent_base + cell).view(-1))
    out = out.view(*cell.shape, width).to(torch.int64)
    return out[..., 0], out[..., 1:]


__all__ = ["FIELD_STORE", "FieldStore", "StepCosts", "path_rows", "path_tables", "table_dtype"]
