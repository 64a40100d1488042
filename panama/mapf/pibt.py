"""PIBT (Okumura et al., AIJ 2022): priority inheritance with backtracking, one step at a time.

This module prepares instances (:func:`prepare` flattens them into a :class:`Problem`), owns the
kernels' scratch memory (:class:`Workspace`) and runs the step loop with its clock and step
limits (:func:`run_pibt`, :func:`plan_pibt`). The compiled configuration generator
:func:`~panama.mapf.pibt_kernels.set_new_config`, shared with LaCAM*, lives in
:mod:`panama.mapf.pibt_kernels`.

Registry names: ``pibt`` (classic), ``pibt_swap`` (with lacam3's swap technique), ``pibt_net``
(classic, with SINR-aware tie-breaking among moves towards the goal) and ``pibt_swap_net``
(PIBT+swap whose distances charge extra for steps in blackout, so agents detour around it).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from panama.mapf.pibt_kernels import (
    RANDOM_TIE_SCALE,
    init_agent_priorities,
    neighbour_table,
    pibt_steps,
    pibt_steps_env_priority,
    set_new_config,
)
from panama.mapf.types import PlanResult
from panama.maps.grid import GridMap, as_blocked
from panama.planning import UNREACHABLE, distance_fields
from panama.planning.coverage import coverage_fields
from panama.utils.warmup import swap_instance, warm_up

NET_TIE_WEIGHT = 0.9  # share of the [0, 1) tie-break taken by (1 - sinr) in network-aware runs
# pibt_swap_net's extra cost of a step in blackout: the knee of the blackout / makespan curve on
# generated warehouse instances (docs/experiments/2026-12-22-coverage-cost.md)
BLACKOUT_COST = 2


@dataclass
class Problem:
    """A MAPF instance flattened for the kernels: vertex v = row * width + col."""

    width: int
    nbr: np.ndarray  # (V, 4) int32 free neighbours of each cell, -1 padded
    deg: np.ndarray  # (V,) int32 number of free neighbours
    dist: np.ndarray  # (N, V) int32 cost-to-go to each agent's goal (BFS distance, or the
    # coverage-weighted cost with a blackout cost); unreachable -> larger than any reachable
    start: np.ndarray  # (N,) int32
    goal: np.ndarray  # (N,) int32
    tb_base: np.ndarray  # (V,) float64 deterministic part of the tie-break, in [0, 1)
    tb_scale: float  # weight of the random part of the tie-break
    reachable: bool  # every goal reachable from its start
    scale: int  # the unreachable value, above every dist (priorities' tie-break: dist / (scale + 2))

    @property
    def num_agents(self) -> int:
        return int(self.start.shape[0])

    @property
    def kernel_args(
        self,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
        """The kernels' ``g`` argument: (nbr, deg, dist, goal, tb_base, tb_scale)."""
        return (self.nbr, self.deg, self.dist, self.goal, self.tb_base, self.tb_scale)

    def to_cells(self, configs: np.ndarray) -> np.ndarray:
        """(..., N) int32 vertices -> (..., N, 2) int64 (row, col)."""
        configs = configs.astype(np.int64)
        return np.stack([configs // self.width, configs % self.width], axis=-1)


def prepare(
    grid: GridMap | np.ndarray,
    starts: np.ndarray,
    goals: np.ndarray,
    sinr: np.ndarray | None = None,
    blackout_cost: int = 0,
) -> Problem:
    """Validate an instance and flatten it; ``sinr`` (H, W) enables the SINR tie-break, and
    with ``blackout_cost`` > 0 its blackout cells cost that much more per step spent in them
    (:mod:`panama.planning.coverage`)."""
    blocked = as_blocked(grid)
    h, w = blocked.shape
    starts = np.asarray(starts, dtype=np.int64).reshape(-1, 2)
    goals = np.asarray(goals, dtype=np.int64).reshape(-1, 2)
    if starts.shape != goals.shape:
        raise ValueError(f"{len(starts)} starts but {len(goals)} goals")
    for label, cells in (("start", starts), ("goal", goals)):
        inside = (cells[:, 0] >= 0) & (cells[:, 0] < h) & (cells[:, 1] >= 0) & (cells[:, 1] < w)
        if not inside.all():
            raise ValueError(f"{label} of agent {int(np.argmin(inside))} is outside the map")
        if blocked[cells[:, 0], cells[:, 1]].any():
            bad = int(np.argmax(blocked[cells[:, 0], cells[:, 1]]))
            raise ValueError(f"{label} of agent {bad} is on an obstacle")
        if len(np.unique(cells, axis=0)) != len(cells):
            raise ValueError(f"two agents share a {label} cell")
    nbr, deg = neighbour_table(np.ascontiguousarray(~blocked))
    if blackout_cost:
        if sinr is None:
            raise ValueError("blackout_cost needs the map's normalized SINR (sinr=...)")
        from panama.wireless.link import blackout_from_normalized  # loads torch: only here

        black = blackout_from_normalized(np.asarray(sinr).reshape(h, w))
        fields = coverage_fields(~blocked, goals, black, blackout_cost).reshape(len(goals), h * w)
    else:
        fields = distance_fields(grid, goals).reshape(len(goals), h * w)  # (N, V) int32
    top = (1 + int(blackout_cost)) * h * w + 1  # above every reachable cost-to-go
    dist = np.where(fields == UNREACHABLE, top, fields).astype(np.int32)
    start = (starts[:, 0] * w + starts[:, 1]).astype(np.int32)
    goal = (goals[:, 0] * w + goals[:, 1]).astype(np.int32)
    reachable = bool((fields[np.arange(len(start)), start] != UNREACHABLE).all())
    if sinr is None:
        tb_base, tb_scale = np.zeros(h * w), RANDOM_TIE_SCALE
    else:
        s = np.clip(np.asarray(sinr, dtype=np.float64).reshape(h * w), 0.0, 1.0)
        tb_base, tb_scale = NET_TIE_WEIGHT * (1.0 - s), RANDOM_TIE_SCALE - NET_TIE_WEIGHT
    dist, tb_base = np.ascontiguousarray(dist), np.ascontiguousarray(tb_base)
    return Problem(w, nbr, deg, dist, start, goal, tb_base, float(tb_scale), reachable, top)


class Workspace:
    """Scratch arrays of the generator, reused across calls (kept clean between calls)."""

    def __init__(self, num_cells: int, num_agents: int, seed: int) -> None:
        self.occ = np.full((2, num_cells), -1, dtype=np.int32)  # (2, V): now, next
        self.cand = np.zeros((num_agents, 5), dtype=np.int32)  # (N, 5) sorted candidates
        self.aws = np.zeros((4, num_agents), dtype=np.int32)  # (4, N): ncand, k, swap, stack
        mixed = (int(seed) * 0x9E3779B97F4A7C15 + 0x2545F4914F6CDD1D) % (1 << 64)
        self.rng = np.array([mixed or 1], dtype=np.uint64)  # xorshift64* state

    @property
    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The kernels' ``ws`` argument: (occ, cand, aws, rng)."""
        return (self.occ, self.cand, self.aws, self.rng)


def run_pibt(
    problem: Problem,
    *,
    seed: int,
    max_steps: int,
    time_limit_s: float,
    swap: bool,
    tiebreak: np.ndarray | None = None,
) -> tuple[np.ndarray, bool]:
    """PIBT rollout -> ((T+1, N) int32 configurations, solved). Checks the clock every 64 steps.

    ``tiebreak`` (N,) switches to the env's dynamic priorities (``pibt_steps_env_priority``).
    """
    deadline = time.perf_counter() + time_limit_s
    ws = Workspace(problem.nbr.shape[0], problem.num_agents, seed)
    configs = np.empty((max_steps + 1, problem.num_agents), dtype=np.int32)  # (T+1, N)
    configs[0] = problem.start
    prio = init_agent_priorities(problem.start, problem.dist, problem.scale)
    t = 0
    while t < max_steps and time.perf_counter() < deadline:
        t_end = min(t + 64, max_steps)
        if tiebreak is None:
            t_next = pibt_steps(configs, t, t_end, prio, problem.kernel_args, ws.arrays, swap)
        else:
            t_next = pibt_steps_env_priority(
                configs, t, t_end, tiebreak, problem.kernel_args, ws.arrays, swap
            )
        done = t_next < t_end
        t = t_next
        if done:
            break
    configs = configs[: t + 1]
    return configs, bool((configs[-1] == problem.goal).all())


def plan_pibt(
    grid: GridMap | np.ndarray,
    starts: np.ndarray,
    goals: np.ndarray,
    *,
    time_limit_s: float = 10.0,
    seed: int = 0,
    max_steps: int | None = 1000,
    sinr: np.ndarray | None = None,
    swap: bool = False,
    network_aware: bool = False,
    tiebreak: np.ndarray | None = None,
    blackout_cost: int = 0,
) -> PlanResult:
    """Classic PIBT until all agents are on their goals or ``max_steps``.

    Args:
        swap: add lacam3's swap technique (off by default: the classic algorithm).
        network_aware: among moves towards the goal, prefer higher ``sinr`` cells (pibt_net).
        blackout_cost: with ``network_aware``, every step spent in a blackout cell of ``sinr``
            costs this much more than a covered one: agents detour around blackout zones where
            that is cheaper (``pibt_swap_net``); 0 = shortest paths.
        tiebreak: (N,) a permutation of 0..N-1: order agents every step by PanamaEnv's
            priority rule (distance, then this tie-break, on-goal agents last) instead of
            PIBT's elapsed time (``pibt_swap_env``: demonstrations consistent with what the
            agents observe about each other's priority).
    """
    warmup()
    t0 = time.perf_counter()
    problem = prepare(grid, starts, goals, sinr if network_aware else None,
                      blackout_cost if network_aware and sinr is not None else 0)
    steps = 1000 if max_steps is None else int(max_steps)
    if not problem.reachable:
        configs, solved = problem.start[None].copy(), False
    else:
        tb = None if tiebreak is None else np.ascontiguousarray(tiebreak, dtype=np.int64)
        if tb is not None and (tb.shape != (problem.num_agents,) or sorted(tb.tolist()) != list(
                range(problem.num_agents))):
            raise ValueError(f"tiebreak must be a permutation of 0..{problem.num_agents - 1} "
                             f"(one per agent), got shape {tb.shape}")
        configs, solved = run_pibt(
            problem, seed=seed, max_steps=steps, time_limit_s=time_limit_s, swap=swap, tiebreak=tb
        )
    wall = time.perf_counter() - t0
    return PlanResult(
        paths=problem.to_cells(configs),
        solved=solved,
        wall_s=wall,
        first_solution_s=wall if solved else None,
        expanded=len(configs) - 1,
        info={
            "planner": ("pibt_swap_net" if swap else "pibt_net") if network_aware
            else ("pibt_swap" if swap else "pibt"),
            "blackout_cost": int(blackout_cost) if network_aware and sinr is not None else 0,
            "env_priority": tiebreak is not None,
            "swap": swap,
            "reachable": problem.reachable,
        },
    )


def warmup() -> None:
    """Compile (or load from numba's cache) the kernels once per process, off the clock."""
    warm_up("pibt", _compile)


def _compile() -> None:
    problem = prepare(*swap_instance())
    for swap in (False, True):
        run_pibt(problem, seed=0, max_steps=8, time_limit_s=60.0, swap=swap)


def plan_pibt_net(
    grid: GridMap | np.ndarray, starts: np.ndarray, goals: np.ndarray, **kwargs: object
) -> PlanResult:
    """PIBT that prefers higher-SINR cells among equally short moves (plain PIBT if sinr=None)."""
    return plan_pibt(grid, starts, goals, network_aware=True, **kwargs)  # type: ignore[arg-type]


def plan_pibt_swap_net(
    grid: GridMap | np.ndarray, starts: np.ndarray, goals: np.ndarray, **kwargs: object
) -> PlanResult:
    """PIBT+swap on coverage-weighted costs: a step in a blackout cell of ``sinr`` costs
    ``1 + BLACKOUT_COST`` (``blackout_cost=`` overrides), SINR breaks the remaining ties;
    plain PIBT+swap if sinr=None."""
    kwargs.setdefault("blackout_cost", BLACKOUT_COST)
    return plan_pibt(grid, starts, goals, swap=True, network_aware=True, **kwargs)  # type: ignore[arg-type]


def plan_pibt_swap(
    grid: GridMap | np.ndarray, starts: np.ndarray, goals: np.ndarray, **kwargs: object
) -> PlanResult:
    """PIBT with lacam3's swap technique (``plan_pibt(..., swap=True)``); ignores ``sinr``."""
    return plan_pibt(grid, starts, goals, swap=True, **kwargs)  # type: ignore[arg-type]


def plan_pibt_swap_env(
    grid: GridMap | np.ndarray, starts: np.ndarray, goals: np.ndarray, **kwargs: object
) -> PlanResult:
    """PIBT+swap ordered by PanamaEnv's priorities; needs ``tiebreak`` (default 0..N-1)."""
    if kwargs.get("tiebreak") is None:
        kwargs["tiebreak"] = np.arange(len(starts))
    return plan_pibt(grid, starts, goals, swap=True, **kwargs)  # type: ignore[arg-type]


__all__ = [
    "BLACKOUT_COST",
    "Problem",
    "Workspace",
    "plan_pibt",
    "plan_pibt_net",
    "plan_pibt_swap",
    "plan_pibt_swap_env",
    "plan_pibt_swap_net",
    "prepare",
    "run_pibt",
    "set_new_config",
    "warmup",
]
