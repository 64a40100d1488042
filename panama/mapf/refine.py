"""Large-neighbourhood-search refinement of a MAPF plan, the anytime half of LaCAM*.

lacam3 (the authors' LaCAM*) improves its incumbent with refiners running beside the search:
take a few agents, delete their paths, replan them one by one by prioritized planning (a
single-agent space-time search that treats everyone else's path as reserved), and keep the new
paths if their total cost is not larger. :class:`Refiner` does that, one neighbourhood per
:meth:`Refiner.step`, choosing among three neighbourhood kinds (MAPF-LNS, Li et al., IJCAI 2021)
by adaptive weights:

- ``random``: agents drawn uniformly (lacam3's only kind);
- ``agent``: a late agent (arrival minus distance) and the agents found on random walks through
  the space-time cells from which it could still arrive earlier (the agents in its way);
- ``map``: the agents that cross the cells nearest to a random cell of a random path.

The cost is LaCAM*'s sum of loss (a wait on the goal is free); a neighbourhood's new paths are
kept if their loss is lower, or equal with a sum of arrival times that is not larger (so ties
move towards a lower sum of costs). Every step keeps the plan conflict-free (the replanned paths
avoid all reserved cells and edges), so the refiner's plan is valid at any moment, and its cost
never increases. The compiled parts are in :mod:`panama.mapf.refine_kernels`;
:func:`panama.mapf.lacam.plan_lacam` alternates a refiner with its own search after the first
solution (:class:`RefineConfig`).
"""

from __future__ import annotations

import random
import time
from dataclasses import dataclass

import numpy as np

from panama.mapf.pibt import Problem
from panama.mapf.refine_kernels import (
    TB_BITS,
    agent_neighbourhood,
    clear,
    enroll,
    lns_step,
    map_neighbourhood,
    plan_path,
    random_neighbourhood,
)

NEIGHBOURHOODS = ("random", "agent", "map")


@dataclass(frozen=True)
class RefineConfig:
    """How LaCAM* refines its incumbent after the first solution (``plan_lacam(refine=...)``).

    Attributes:
        neighbourhood_size: agents replanned together in one LNS step. MAPF-LNS's default 8:
            big enough that agents blocking each other move together, small enough that a step
            takes milliseconds at N = 256 (4 and 16 did about as well per unit of work).
        neighbourhoods: the kinds to choose from (subset of :data:`NEIGHBOURHOODS`). Agent-
            and map-based: at equal work each beat lacam3's random kind on the warehouse and
            random-32-32-10 instances with N = 256, and the pair beat all three together.
        reaction: ALNS weight update rate; a kind's weight moves towards its recent gain per
            replanned agent, floored at 0.05 (MAPF-LNS uses 0.01, which did about as well).
        search_share: share of each alternation given to LaCAM*'s own search. The search proves
            optimality on small instances and splices refined configurations with explored
            ones; on large instances the refiner does nearly all the improving.
        slice_s: seconds of one refine + search alternation.
        stall_steps: after this many steps in a row without gain the refiner counts as stalled:
            its slice ends and it takes every second, fourth, ... up to every 16th turn until it
            gains again, so the search gets the time once the refiner has converged.
        strict: accept only strictly cheaper neighbourhoods (False also accepts equal loss
            when no arrival gets later in total, which lets the plan drift across plateaus).
        max_expansions: A* expansions per replanned agent before the step gives up.
    """

    neighbourhood_size: int = 8
    neighbourhoods: tuple[str, ...] = ("agent", "map")
    reaction: float = 0.1
    search_share: float = 0.1
    slice_s: float = 0.1
    stall_steps: int = 500
    strict: bool = False
    max_expansions: int = 200_000

    def __post_init__(self) -> None:
        if self.neighbourhood_size < 1:
            raise ValueError(f"neighbourhood_size must be >= 1, got {self.neighbourhood_size}")
        unknown = set(self.neighbourhoods) - set(NEIGHBOURHOODS)
        if not self.neighbourhoods or unknown:
            raise ValueError(f"neighbourhoods must be a non-empty subset of {NEIGHBOURHOODS}")
        if not 0.0 < self.reaction <= 1.0:
            raise ValueError(f"reaction must be in (0, 1], got {self.reaction}")
        if not 0.0 <= self.search_share < 1.0:
            raise ValueError(f"search_share must be in [0, 1), got {self.search_share}")
        if self.slice_s <= 0 or self.stall_steps < 1 or self.max_expansions < 1:
            raise ValueError("slice_s, stall_steps and max_expansions must be positive")


class Refiner:
    """A conflict-free plan under LNS refinement (see the module docstring).

    Memory: the reservation table and the A* scratch arrays hold one entry per cell and time
    step, 16 bytes per (cell, step) with the table's 50 % of spare steps (about 65 MB for the
    161 x 63 warehouse at makespan 270).

    Args:
        problem: the flattened instance (:func:`panama.mapf.pibt.prepare`).
        configs: (T+1, N) int32 a valid plan: row 0 the starts, the last row the goals.
        seed: seeds the neighbourhoods and replanning orders.
        makespan_objective: keep the makespan from growing (paths must arrive by it); the
            cost reduced is then the sum of loss at a makespan that never increases.
        max_makespan: no replanned path may arrive later than this (the caller's horizon,
            e.g. ``max_steps``); None = no limit.
        config: the LNS settings.
    """

    def __init__(
        self,
        problem: Problem,
        configs: np.ndarray,
        *,
        seed: int = 0,
        makespan_objective: bool = False,
        max_makespan: int | None = None,
        config: RefineConfig | None = None,
    ) -> None:
        self.config = config or RefineConfig()
        self.makespan_objective = makespan_objective
        self.max_makespan = (1 << 30) if max_makespan is None else int(max_makespan)
        self.goal = problem.goal
        lb = problem.dist[np.arange(problem.num_agents), problem.start].astype(np.int64)
        tbq = np.rint(problem.tb_base * ((1 << TB_BITS) - 1)).astype(np.int64)
        self.inst = (problem.nbr, problem.deg, problem.dist, problem.start, problem.goal, lb, tbq)
        mixed = (int(seed) * 0x9E3779B97F4A7C15 + 0x632BE59BD9B4E019) % (1 << 64)
        self.rng = np.array([mixed or 1], dtype=np.uint64)  # xorshift64* state of the kernels
        self.py_rng = random.Random(seed)
        self.kinds = [NEIGHBOURHOODS.index(k) for k in self.config.neighbourhoods]
        self.weights = np.ones(len(NEIGHBOURHOODS))
        self.steps = self.accepted = self.gain = 0
        self.stall = 0
        self.cap = 0
        self.counters = np.zeros(2, dtype=np.int64)  # A* generation, expansions (kept on growth)
        self.load(configs)

    def load(self, configs: np.ndarray) -> None:
        """Start over from another valid (T+1, N) plan (e.g. a better one from the search)."""
        configs = np.asarray(configs, dtype=np.int32)
        horizon, n = configs.shape[0] - 1, configs.shape[1]
        off = configs != self.goal[None]  # (T+1, N)
        ends = np.where(off.any(axis=0), horizon + 1 - np.argmax(off[::-1], axis=0), 0)
        at_goal = ~off
        costs = (~(at_goal[:-1] & at_goal[1:])).sum(axis=0).astype(np.int64)
        need = horizon + 1 + max(32, horizon // 2)
        if need > self.cap:
            self._allocate(need, n)
        self.occ[: horizon + 1] = -1
        self.occ[np.arange(horizon + 1)[:, None], configs] = np.arange(n, dtype=np.int32)[None]
        self.paths[:, : horizon + 1] = configs.T
        self.ends, self.costs = ends.astype(np.int64), costs
        self.hz = np.array([int(self.ends.max(initial=0))], dtype=np.int64)
        self.stall = 0

    def _allocate(self, cap: int, n: int) -> None:
        nv = self.inst[0].shape[0]
        self.cap = cap
        self.occ = np.full((cap, nv), -1, dtype=np.int32)  # (H, V) agent per cell and time
        self.paths = np.zeros((n, cap), dtype=np.int32)  # (N, H)
        self.aws = (np.zeros((cap * nv, 3), dtype=np.int32), self.counters)  # stamp, g, parent
        self.tmp = np.zeros((self.config.neighbourhood_size, cap), dtype=np.int32)

    def _grow(self) -> None:
        """A path outgrew the table: keep the plan, give it 50 % more time rows."""
        old_occ, old_paths, horizon = self.occ, self.paths, int(self.hz[0])
        self._allocate(int(self.cap * 1.5) + 16, old_paths.shape[0])
        self.occ[: horizon + 1] = old_occ[: horizon + 1]
        self.paths[:, : old_paths.shape[1]] = old_paths

    @property
    def plan(self) -> tuple[np.ndarray, ...]:
        """The kernels' ``plan`` argument."""
        return (self.paths, self.ends, self.costs, self.occ, self.hz)

    @property
    def loss(self) -> int:
        """Sum of loss of the current plan."""
        return int(self.costs.sum())

    @property
    def makespan(self) -> int:
        return int(self.hz[0])

    @property
    def t_max(self) -> int:
        """Latest arrival a replanned path may have."""
        return (
            min(self.makespan, self.max_makespan) if self.makespan_objective else self.max_makespan
        )

    @property
    def cost(self) -> int:
        """The objective the search compares: makespan or sum of loss."""
        return self.makespan if self.makespan_objective else self.loss

    def configs(self) -> np.ndarray:
        """(T+1, N) int32 the current plan (agents rest on their goals after arriving)."""
        horizon = self.makespan
        rows = np.arange(horizon + 1)[:, None]
        return np.where(rows > self.ends[None], self.goal[None], self.paths[:, : horizon + 1].T)

    def step(self) -> int:
        """One LNS step; returns its gain (0 if the neighbourhood was not improved)."""
        cfg, n = self.config, len(self.goal)
        kinds = self.kinds
        kind = kinds[0] if len(kinds) == 1 else self.py_rng.choices(kinds, self.weights[kinds])[0]
        k = min(cfg.neighbourhood_size, n)
        if kind == 0:
            agents = random_neighbourhood(n, k, self.rng)
        elif kind == 1:
            agents = agent_neighbourhood(k, self.inst, self.plan, self.rng)
        else:
            agents = map_neighbourhood(k, self.inst, self.plan, self.rng)
        status, gain = lns_step(
            agents,
            self.inst,
            self.plan,
            self.aws,
            self.tmp,
            cfg.strict,
            self.t_max,
            cfg.max_expansions,
            self.rng,
        )
        if status == -2:
            self._grow()
        self.steps += 1
        self.accepted += int(status == 1)
        self.gain += int(gain)
        self.stall = 0 if gain > 0 else self.stall + 1
        w = self.weights[kind]
        self.weights[kind] = max(0.05, (1 - cfg.reaction) * w + cfg.reaction * gain / len(agents))
        return int(gain)

    def run(self, deadline: float) -> int:
        """Steps until ``deadline`` (perf_counter) or until :attr:`stalled`; returns the gain.
        A stalled refiner starts a fresh round of ``stall_steps`` steps."""
        if self.stalled:
            self.stall = 0
        gain = 0
        while time.perf_counter() < deadline and not self.stalled:
            gain += self.step()
        return gain

    @property
    def stalled(self) -> bool:
        """``stall_steps`` steps in a row gained nothing (the plan is near a local optimum)."""
        return self.stall >= self.config.stall_steps

    def replan_agent(self, i: int) -> np.ndarray | None:
        """Agent i's least-loss path against everyone else's (the plan is left unchanged);
        (T_i+1,) int32 vertices up to its arrival, or None if none arrives by :attr:`t_max`
        within ``max_expansions``."""
        goal, path, end = self.goal[i], self.paths[i], self.ends[i]
        clear(self.occ, self.hz, path, end, goal, i)
        out = np.zeros(self.cap, dtype=np.int32)
        nbr, deg, dist, start, _, _, tbq = self.inst
        e = plan_path(
            start[i], goal, dist[i], nbr, deg, self.occ, self.hz[0], 1 << 30, self.t_max, tbq,
            self.aws, out, self.config.max_expansions,
        )  # fmt: skip
        enroll(self.occ, self.hz, path, end, goal, i)
        return None if e < 0 else out[: e + 1].copy()

    def stats(self) -> dict[str, object]:
        """Counters for ``PlanResult.info``."""
        return {
            "refine_steps": self.steps,
            "refine_accepted": self.accepted,
            "refine_gain": self.gain,
            "refine_expansions": int(self.counters[1]),
            "refine_weights": {
                NEIGHBOURHOODS[k]: round(float(self.weights[k]), 3) for k in self.kinds
            },
        }


__all__ = ["NEIGHBOURHOODS", "RefineConfig", "Refiner"]
