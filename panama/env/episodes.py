"""Starting episodes: the state rows of new episodes (drawn or hand-built) and the partial-reset
merge. Shared by every step backend: a reset is torch ops and table look-ups on any device.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence

import numpy as np
import torch
from tensordict import TensorDictBase

from panama import keys
from panama.env.fields import FIELD_STORE, StepCosts, path_rows
from panama.env.observer import Observer
from panama.env.priority import priority_ranks
from panama.env.types import EnvState
from panama.maps import GridMap, first_duplicate


def start_episodes(state: EnvState, observer: Observer, rows: torch.Tensor, pool: list[GridMap],
                   pool_free: torch.Tensor, map_ids: np.ndarray, starts: np.ndarray,
                   goals: np.ndarray, tiebreak: np.ndarray,
                   pool_costs: Sequence[StepCosts] | None = None) -> None:
    """Start new episodes in env rows (R,) of ``state`` and of the observer's layers.

    Args:
        pool, pool_free: the pool maps and their (P, H*W) bool passable cells.
        map_ids: (R,) pool map of each row; starts, goals: (R, N, 2) int (row, col);
            tiebreak: (R, N) permutations of 0..N-1.
        pool_costs: per pool map, the step costs of the coverage-weighted distances (the
            env's ``blackout_cost``); None: shortest paths.
    """
    s, dev, w = state, state.cell.device, pool[0].shape[1]
    plan_len = s.plan.shape[-1]
    for r, m, g in zip(rows.tolist(), map_ids, goals, strict=True):
        FIELD_STORE.lookup(pool[int(m)], g, plan_len, out=s.paths[r],
                           costs=None if pool_costs is None else pool_costs[int(m)])
    st = torch.as_tensor(starts, dtype=torch.int64, device=dev)
    gl = torch.as_tensor(goals, dtype=torch.int64, device=dev)
    cell, goal = st[..., 0] * w + st[..., 1], gl[..., 0] * w + gl[..., 1]  # (R, N)
    mid = torch.as_tensor(map_ids, dtype=torch.int64, device=dev)
    tb = torch.as_tensor(tiebreak, dtype=torch.int64, device=dev)
    d, plan = path_rows(s.paths, cell, rows)
    on_goal = cell == goal
    rank = priority_ranks(d, on_goal, tb)
    zeros = torch.zeros(len(rows), dtype=torch.int64, device=dev)
    s.assign_rows(
        rows, cell=cell, goal=goal, map_id=mid, free=pool_free[mid],
        tiebreak=tb, rank=rank, plan=plan, d=d, on_goal=on_goal, reached=on_goal,
        arrival=torch.zeros_like(cell), t=zeros, collisions=zeros, path_conflicts=zeros,
        sinr_sum=zeros.double(), sinr_min=torch.full((len(rows),), float("inf"), device=dev),
        blackout_steps=zeros,
    )
    observer.load(rows, mid, cell, plan, rank)


def hand_built(grid: GridMap, starts: np.ndarray, goals: np.ndarray,
               tiebreak: np.ndarray | None, rows: int,
               n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Broadcast and check hand-given episodes (``PanamaEnv.set_state``).

    Args:
        starts, goals: (N, 2) or (R, N, 2) int (row, col) cells of ``grid``.
        tiebreak: (N,) or (R, N) permutation, or None (0..N-1: lower id wins ties).

    Returns:
        starts, goals (R, N, 2) int64 and tiebreak (R, N) int64.
    """
    st = np.broadcast_to(np.asarray(starts, dtype=np.int64), (rows, n, 2)).copy()
    gl = np.broadcast_to(np.asarray(goals, dtype=np.int64), (rows, n, 2)).copy()
    tb = np.arange(n) if tiebreak is None else np.asarray(tiebreak, dtype=np.int64)
    tb = np.broadcast_to(tb, (rows, n)).copy()
    for label, cells in (("starts", st), ("goals", gl)):
        if not grid.is_free(cells).all():
            raise ValueError(f"{label} must be free cells of the map")
        for r, row in enumerate(cells):
            if (pair := first_duplicate(row)) is not None:
                where = f" (row {r})" if rows > 1 else ""
                raise ValueError(f"{label} must be distinct cells{where}: agents {pair[0]} and "
                                 f"{pair[1]} both have {row[pair[1]].tolist()}")
    if any(sorted(row.tolist()) != list(range(n)) for row in tb):
        raise ValueError("tiebreak must be a permutation of 0..N-1")
    return st, gl, tb


def merge_partial_reset(tensordict: TensorDictBase, tensordict_reset: TensorDictBase,
                        rows: torch.Tensor, whole: Collection[keys.Key]) -> TensorDictBase:
    """A partial reset's output merged into its input without TorchRL's ``where`` per leaf.

    TorchRL merges the reset output into the input TensorDict leaf by leaf. Here the ``whole``
    entries (the observations) are taken whole from the reset output, which already holds the
    running envs' current values (they are functions of the state, which only the reset rows
    changed); the small leaves are copied with the reset ``rows`` (R,) replaced, and entries the
    reset does not produce (the action, ...) get 0 there, as TorchRL pads them. The result
    equals TorchRL's (tested), and no tensor of the input is written: the input's leaves are
    usually the ``"next"`` entries of the step that just ended.
    """
    tensordict.pop(keys.RESET, None)
    produced = dict(tensordict_reset.items(True, True))
    held = dict(tensordict.items(True, True))
    for key, value in held.items():
        if key not in produced and isinstance(value, torch.Tensor):
            value = value.clone()
            value[rows] = 0
            tensordict.set(key, value)
    for key, value in produced.items():
        if key not in whole:
            target = held.get(key)
            if target is None or target.shape != value.shape or target.dtype != value.dtype:
                target = torch.zeros_like(value)
            else:
                target = target.clone()
            target[rows] = value[rows]
            value = target
        tensordict.set(key, value)
    return tensordict


__all__ = ["hand_built", "merge_partial_reset", "start_episodes"]
