"""The env step behind one interface, chosen once per env: the torch reference and its compiled
CPU twin.

A :class:`StepBackend` advances an :class:`~panama.env.types.EnvState` by one step (bumps,
swaps, vertex conflicts and cascades, path conflicts, distances and plans, priorities, the
observer's agent and intention layers, arrivals and the episode counters), collects what happened
as :class:`~panama.env.types.StepEvents` and pays them with the env's reward function; it also
builds the vector observation. Everything else is shared and lives in the env: resets, the
spatial observation gather, the link statistics and the TensorDict.

- ``torch`` (:class:`TorchBackend`): the torch ops of conflicts.py, fields.path_rows,
  priority.py and observer.py; runs on any device and is the reference.
- ``compiled`` (:class:`CompiledBackend`): kernels.py (numba), CPU only. On CPU the torch step is
  ~40 small ops whose dispatch costs more than the work at a few thousand agents per call; one
  pass per env over its agents does the same in a fraction of the time. The default reward
  (:class:`~panama.env.reward.ShapedReward`) is computed in the bookkeeping kernel's pass; any
  other reward function is called on the events, exactly as the torch backend calls it.

Both give bit-identical TensorDicts and states (tests/env/test_backends.py steps them side by
side).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import torch

from panama.env import kernels
from panama.env.conflicts import path_conflict, resolve_conflicts
from panama.env.fields import path_rows
from panama.env.network import LinkTables, link_values
from panama.env.observer import Observer, take
from panama.env.priority import priority_ranks
from panama.env.reward import RewardFunction, RewardWeights, ShapedReward
from panama.env.types import EnvState, StepEvents, StepResult


class StepBackend(Protocol):
    """One implementation of the env's transition (see the module docstring)."""

    name: str

    def bind(self, observer: Observer, moves: torch.Tensor, links: LinkTables | None) -> None:
        """Use a new pool's tables: its observer, the (P*H*W*5,) int64 bumped move targets
        (``conflicts.move_table``) and its link tables (None with the network off)."""

    def allocate(self, batch: int) -> None:
        """Scratch memory for ``batch`` envs (after :meth:`bind`)."""

    def step(self, state: EnvState, action: torch.Tensor, reward_fn: RewardFunction,
             weights: RewardWeights) -> StepResult:
        """Advance ``state`` and the observer's dynamic layers by one step and pay the reward.

        Args:
            state: replaced field by field, never written in place (a rollout may hold them);
                the link statistics (sinr_sum, ...) are the env's.
            action: (B, N) int64 in 0..4.
            reward_fn, weights: the env's reward function and its weights.
        """

    def vector(self, state: EnvState) -> torch.Tensor:
        """(B, N, 3 + 2k) float32 vector observations of ``state``."""


class TorchBackend:
    """The reference step: torch ops on any device."""

    name = "torch"

    def __init__(self, device: torch.device) -> None:
        self.device = device

    def bind(self, observer: Observer, moves: torch.Tensor, links: LinkTables | None) -> None:
        self.observer, self.moves, self.links = observer, moves, links

    def allocate(self, batch: int) -> None:
        cells = self.observer.h * self.observer.w
        # resolve_conflicts' scratch, restored after every call: (B, H*W) int64
        self._occ = torch.full((batch, cells), -1, dtype=torch.int64, device=self.device)
        self._claim = torch.full((batch, cells), torch.iinfo(torch.int64).max,
                                 dtype=torch.int64, device=self.device)

    def step(self, state: EnvState, action: torch.Tensor, reward_fn: RewardFunction,
             weights: RewardWeights) -> StepResult:
        s, obs = state, self.observer
        hw = obs.h * obs.w
        target = take(self.moves, ((s.map_id * hw).unsqueeze(-1) + s.cell) * 5 + action)  # (B, N)
        new_cell = resolve_conflicts(s.cell, target, s.rank, hw, occ=self._occ, claim=self._claim)
        blocked = (action != 0) & (new_cell == s.cell)
        conflict = path_conflict(s.cell, new_cell, s.plan[..., : obs.m], s.rank, obs.w,
                                 obs.comm_range, obs.heard_rank(new_cell))
        d_new, plan = path_rows(s.paths, new_cell)
        on_goal = new_cell == s.goal
        rank = priority_ranks(d_new, on_goal, s.tiebreak)
        obs.update(s.cell, new_cell, s.plan, plan, rank)
        link = link_values(self.links, s.map_id, new_cell)
        t = s.t + 1
        events = StepEvents(first_arrival=on_goal & ~s.reached, on_goal=on_goal, blocked=blocked,
                            path_conflict=conflict, dist_before=s.d, dist_after=d_new,
                            sinr_after=None if link is None else link.exposed)
        terms, total = reward_fn(events, weights)
        s.arrival = torch.where(on_goal & ~s.on_goal, t.unsqueeze(-1), s.arrival)
        s.reached = s.reached | on_goal
        s.collisions = s.collisions + blocked.sum(-1)
        s.path_conflicts = s.path_conflicts + conflict.sum(-1)
        s.cell, s.d, s.on_goal, s.rank, s.plan, s.t = new_cell, d_new, on_goal, rank, plan, t
        return StepResult(events, terms, total, link)

    def vector(self, state: EnvState) -> torch.Tensor:
        return self.observer.vector(state.cell, state.goal, state.on_goal, state.plan)


class CompiledBackend:
    """The step as numba kernels (kernels.py) over CPU tensors, equal bit for bit to the torch
    one. The pairwise intention mode (``not observer.exact_by_rank``) keeps the torch
    path-conflict test; reward functions other than :class:`ShapedReward` run as given."""

    name = "compiled"

    def __init__(self, device: torch.device) -> None:
        if device.type != "cpu":
            raise ValueError(f"backend='compiled' runs on CPU only, device is {device}")
        # numpy views of the long-lived tables, per env (see kernels.NumpyViews)
        self._views = kernels.NumpyViews()

    def bind(self, observer: Observer, moves: torch.Tensor, links: LinkTables | None) -> None:
        self.observer, self.moves, self.links = observer, moves, links

    def allocate(self, batch: int) -> None:
        pass  # the kernels keep their scratch on the stack of each call

    def step(self, state: EnvState, action: torch.Tensor, reward_fn: RewardFunction,
             weights: RewardWeights) -> StepResult:
        s, obs = state, self.observer
        moved = kernels.move_phase(
            s.cell, action.contiguous(), s.rank, s.goal, s.map_id, self.moves, s.paths, s.plan,
            s.tiebreak, obs.dynamic, obs.pad_index, obs.m, obs.exact_by_rank, self._views)
        conflict = moved.path_conflict
        if not obs.exact_by_rank:
            conflict = path_conflict(s.cell, moved.cell, s.plan[..., : obs.m], s.rank, obs.w,
                                     obs.comm_range)
        link = link_values(self.links, s.map_id, moved.cell)
        sinr = None if link is None else link.exposed
        # exact type: a subclass may change the terms
        fused = weights if type(reward_fn) is ShapedReward else None
        kept = kernels.bookkeeping(moved.on_goal, s.on_goal, s.reached, s.arrival, s.t,
                                   s.collisions, s.path_conflicts, moved.blocked, conflict, s.d,
                                   moved.dist, sinr, fused)
        events = StepEvents(first_arrival=kept.first_arrival, on_goal=moved.on_goal,
                            blocked=moved.blocked, path_conflict=conflict, dist_before=s.d,
                            dist_after=moved.dist, sinr_after=sinr)
        if kept.terms is None or kept.total is None:
            terms, total = reward_fn(events, weights)
        else:
            terms, total = kept.terms, kept.total
        s.reached, s.arrival, s.t = kept.reached, kept.arrival, kept.t
        s.collisions, s.path_conflicts = kept.collisions, kept.path_conflicts
        s.cell, s.d, s.on_goal, s.rank, s.plan = (moved.cell, moved.dist, moved.on_goal,
                                                  moved.rank, moved.plan)
        return StepResult(events, terms, total, link)

    def vector(self, state: EnvState) -> torch.Tensor:
        obs = self.observer
        return kernels.vector_features(state.cell, state.goal, state.on_goal, state.plan,
                                       obs.scaled_row, obs.scaled_col, obs.k, self._views)


# Backends by name (``PanamaEnv(backend=...)``); each is built from the env's device.
BACKENDS: dict[str, Callable[[torch.device], StepBackend]] = {
    "torch": TorchBackend,
    "compiled": CompiledBackend,
}


def make_backend(name: str, device: torch.device) -> StepBackend:
    """The backend named ``name``; "auto" = compiled on CPU, the torch reference elsewhere."""
    if name == "auto":
        name = "compiled" if device.type == "cpu" else "torch"
    if name not in BACKENDS:
        names = ["auto", *BACKENDS]
        listed = ", ".join(repr(n) for n in names[:-1]) + f" or {names[-1]!r}"
        raise ValueError(f"backend must be {listed}, got {name!r}")
    return BACKENDS[name](device)


__all__ = ["BACKENDS", "CompiledBackend", "StepBackend", "TorchBackend", "make_backend"]
