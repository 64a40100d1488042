"""Compiled path tables equal the numpy reference and the planner's greedy descent."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from panama.env.fields import path_tables
from panama.maps import parse_ascii
from panama.planning import distance_fields, next_cells


def successor_tables(fields: np.ndarray) -> np.ndarray:
    """(A, H, W) fields -> (A, H*W) greedy next cell (up, down, left, right), vectorized numpy."""
    a, h, w = fields.shape
    flat = np.arange(h * w, dtype=np.int64).reshape(h, w)
    succ = np.broadcast_to(flat, (a, h, w)).copy()
    done = fields <= 0  # goal, blocked or unreachable: the cell is its own successor
    pad = np.pad(fields, ((0, 0), (1, 1), (1, 1)), constant_values=-2)
    for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
        nb = pad[:, 1 + dr : 1 + dr + h, 1 + dc : 1 + dc + w]
        take = ~done & (nb == fields - 1)
        succ[take] = np.broadcast_to(flat + (dr * w + dc), (a, h, w))[take]
        done |= take
    return succ.reshape(a, h * w)


def reference_tables(fields: np.ndarray, k: int) -> np.ndarray:
    a, h, w = fields.shape
    succ = successor_tables(fields)
    out = np.empty((a, h * w, 1 + k), dtype=np.int64)
    out[..., 0] = fields.reshape(a, h * w)
    cur = np.broadcast_to(np.arange(h * w), (a, h * w))
    for j in range(k):
        cur = succ[np.arange(a)[:, None], cur]
        out[..., 1 + j] = cur
    return out


def test_corridor_rows_exact():
    grid = parse_ascii("....\n.##.")
    fields = distance_fields(grid, np.array([[0, 0]]), cache=None)
    t = path_tables(fields, 2)[0]
    # row 0: cells 0..3 at distances 0..3, each steps left; row 1: (1,0) steps up, walls stay
    assert t[0].tolist() == [0, 0, 0]
    assert t[3].tolist() == [3, 2, 1]
    assert t[4].tolist() == [1, 0, 0]
    assert t[5].tolist() == [-1, 5, 5] and t[6].tolist() == [-1, 6, 6]  # obstacles
    assert t[7].tolist() == [4, 3, 2]  # (1,3): up to (0,3) first (tie-break up before left)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 7))
def test_compiled_tables_equal_reference_and_next_cells(seed, k):
    rng = np.random.default_rng(seed)
    h, w = rng.integers(1, 12, size=2)
    blocked = rng.random((h, w)) < rng.uniform(0.0, 0.5)  # may cut the map into pieces
    goals = np.argwhere(np.ones((h, w), bool))[rng.choice(h * w, min(4, h * w), replace=False)]
    fields = distance_fields(blocked, goals, cache=None)  # blocked goals give all -1
    tables = path_tables(fields, k)
    np.testing.assert_array_equal(tables, reference_tables(fields, k))
    for cell in range(h * w):
        pos = np.repeat([[cell // w, cell % w]], len(goals), 0)
        plan = next_cells(fields, pos, k)  # (A, k, 2)
        np.testing.assert_array_equal(tables[:, cell, 1:], plan[..., 0] * w + plan[..., 1])
