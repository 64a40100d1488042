"""LaCAM* (Okumura, AAAI 2023 / IJCAI 2023 / AAMAS 2024) as lacam3 runs it: search, then refine.

Until the first solution only the search runs (:class:`panama.mapf.lacam_search.LaCAMSearch`:
lazy constraint addition over joint configurations with PIBT as the successor generator). After
it, as in lacam3, an LNS refiner (:class:`panama.mapf.refine.Refiner`: prioritized replanning of
small groups of agents) improves the incumbent while the search goes on; lacam3 runs its
refiners on their own threads, here the two take turns on one (:class:`RefineConfig` sets the
shares). A refined plan that beats the incumbent is inserted into the search graph, where
rewrites can splice it with explored configurations; a search incumbent that beats the refiner
restarts it. Both always hold a valid plan, so a valid plan exists at any moment after the first
solution and the returned one is the best seen. An empty search stack still proves optimality.

Not ported from lacam3: its multi-threaded multiple PIBT runs (the best of 10 successors), the
SUO scatter guide paths and the recursive LaCAM refiner. With the refiner alone LaCAM* reaches
lacam3's published costs within 5 s on one thread (docs/baselines.md), and scatter would delay
the first solution.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from panama.mapf.lacam_search import OBJECTIVE_ALIASES, OBJECTIVES, HNode, LaCAMSearch
from panama.mapf.pibt import Problem, prepare
from panama.mapf.refine import RefineConfig, Refiner
from panama.mapf.types import PlanResult
from panama.maps.grid import GridMap
from panama.utils.warmup import swap_instance, warm_up


def _plan_stats(configs: np.ndarray | None, goal: np.ndarray) -> dict[str, int | None]:
    """Makespan, SoC (last arrival per agent) and sum of loss of a (T+1, N) plan."""
    if configs is None:
        return {"makespan": None, "soc": None, "sum_of_loss": None}
    off = configs != goal[None]  # (T+1, N) bool
    arrival = np.where(off.any(axis=0), len(configs) - np.argmax(off[::-1], axis=0), 0)
    loss = int((off[:-1] | off[1:]).sum())
    return {"makespan": len(configs) - 1, "soc": int(arrival.sum()), "sum_of_loss": loss}


class _Anytime:
    """The best plan of the search and the refiner, and the checkpoints recorded on the way."""

    def __init__(
        self, search: LaCAMSearch, problem: Problem, t0: float, checkpoints_s: Sequence[float]
    ) -> None:
        self.search, self.goal, self.t0 = search, problem.goal, t0
        self.refiner: Refiner | None = None
        self.pending = sorted(float(c) for c in checkpoints_s)
        self.records: list[dict[str, Any]] = []

    def best(self) -> tuple[np.ndarray | None, int | None]:
        """(T+1, N) configurations and objective cost of the best plan (None, None if none)."""
        search, refiner = self.search, self.refiner
        configs = search.solution()
        if configs is None or search.goal_node is None:
            return None, None
        cost = search.goal_node.g
        if refiner is not None:
            search_loss = int(_plan_stats(configs, self.goal)["sum_of_loss"] or 0)
            if (refiner.cost, refiner.loss) < (cost, search_loss):
                return refiner.configs(), refiner.cost
        return configs, cost

    def tick(self, final: bool = False) -> None:
        """Record every checkpoint that has passed (all remaining ones if ``final``)."""
        now = time.perf_counter() - self.t0
        while self.pending and (final or self.pending[0] <= now):
            t_s = self.pending.pop(0)
            found = self.search.first_solution_at
            configs = self.best()[0] if found is not None and found <= t_s else None
            stats = _plan_stats(configs, self.goal)
            self.records.append({"t_s": t_s, **stats, "configs": configs})

    def pause(self, deadline: float, slice_s: float) -> float:
        """End of the next slice: ``slice_s`` from now, cut at the deadline or a checkpoint."""
        return min(deadline, time.perf_counter() + slice_s, *(self.t0 + c for c in self.pending))

    def search_only(self, deadline: float, max_nodes: int | None) -> bool:
        """The anytime phase without refiner, paused at each checkpoint; True if exhausted."""
        while time.perf_counter() < deadline:
            if self.search.search(self.pause(deadline, float("inf")), self.t0, max_nodes):
                return True
            self.tick()
            if self.search.hit_node_limit:
                break
        return False

    def refine_and_search(
        self,
        config: RefineConfig,
        deadline: float,
        max_nodes: int | None,
        seed: int,
        max_steps: int | None,
    ) -> bool:
        """The anytime phase until ``deadline``; True if the search exhausted its space."""
        search = self.search
        assert search.goal_node is not None
        refiner = self._start_refiner(config, seed, max_steps)
        refine_s = config.slice_s * (1 - config.search_share)
        search_s = config.slice_s * config.search_share
        turn, every = 0, 1  # the refiner runs every ``every``-th turn: doubled while it stalls
        while time.perf_counter() < deadline:
            turn += 1
            if turn % every == 0:
                refiner.run(self.pause(deadline, refine_s))
                every = min(2 * every, 16) if refiner.stalled and search_s > 0 else 1
            if refiner.cost < search.goal_node.g:
                search.insert_plan(refiner.configs())
            if search_s > 0:
                if search.search(self.pause(deadline, search_s), self.t0, max_nodes):
                    return True
                if search.hit_node_limit:
                    search_s = 0.0  # the memory guard stops the search, not the refiner
            if search.goal_node.g < refiner.cost:
                refiner.load(search.solution())
            self.tick()
        return False

    def refine_fixed(
        self, config: RefineConfig, steps: int, seed: int, max_steps: int | None
    ) -> None:
        """Exactly ``steps`` refiner steps and no search: the same work at any machine speed."""
        refiner = self._start_refiner(config, seed, max_steps)
        for _ in range(steps):
            refiner.step()

    def _start_refiner(self, config: RefineConfig, seed: int, max_steps: int | None) -> Refiner:
        """A refiner on the search's first solution (kept as ``self.refiner``)."""
        search = self.search
        assert search.goal_node is not None
        self.refiner = Refiner(
            search.p,
            search.solution(),
            seed=seed,
            makespan_objective=search.makespan_obj,
            max_makespan=max_steps,
            config=config,
        )
        return self.refiner


def warmup() -> None:
    """Compile (or load from numba's cache) every kernel once per process, off the clock."""
    warm_up("lacam", _compile)


def _compile() -> None:
    kw: dict[str, Any] = {"seed": 0, "swap": True, "restart_prob": 0.1, "random_insert_prob": 0.01}
    problem = prepare(*swap_instance())
    for objective in OBJECTIVES:
        search = LaCAMSearch(problem, objective=objective, anytime=True, **kw)
        search.search(time.perf_counter() + 60.0, time.perf_counter(), 10_000)
    starts, goals = np.array([[0, 0], [1, 1], [2, 2]]), np.array([[2, 2], [0, 0], [1, 2]])
    problem = prepare(np.zeros((3, 3), dtype=bool), starts, goals)
    search = LaCAMSearch(problem, objective="sum_of_loss", anytime=False, **kw)
    search.search(time.perf_counter() + 60.0, time.perf_counter(), 10_000)
    refiner = Refiner(problem, search.solution(), config=RefineConfig(neighbourhood_size=2))
    for _ in range(8):
        refiner.step()
    refiner.replan_agent(0)
    search.insert_plan(refiner.configs())


def plan_lacam(
    grid: GridMap | np.ndarray,
    starts: np.ndarray,
    goals: np.ndarray,
    *,
    time_limit_s: float = 30.0,
    seed: int = 0,
    max_steps: int | None = None,
    sinr: np.ndarray | None = None,
    objective: str = "sum_of_loss",
    anytime: bool = True,
    swap: bool = True,
    network_aware: bool = False,
    restart_prob: float = 0.1,
    random_insert_prob: float = 0.01,
    max_nodes: int | None = None,
    refine: bool | RefineConfig = True,
    checkpoints_s: Sequence[float] = (),
    refine_steps: int | None = None,
) -> PlanResult:
    """LaCAM*: first solution fast, then improve it until ``time_limit_s`` or proven optimal.

    Args:
        objective: "sum_of_loss" (lacam3's default; alias "soc") or "makespan".
        anytime: False stops at the first solution (plain LaCAM).
        swap: use PIBT's swap technique in the configuration generator (lacam3 default).
        network_aware: PIBT breaks distance ties towards higher ``sinr`` cells (lacam_net);
            the refiner's A* prefers them among equally good expansions.
        restart_prob: chance to push the root instead of a re-discovered node (lacam3: 0.1).
        random_insert_prob: after the first solution, chance to resume a random open node.
        max_nodes: cap on explored configurations (memory guard); None = unlimited.
        max_steps: if given, a best plan longer than that is reported as not solved (the
            refiner keeps its paths within it).
        refine: after the first solution, alternate the search with LNS refinement
            (:class:`~panama.mapf.refine.RefineConfig`; True = its defaults, False = the search
            alone). With the makespan objective the refiner lowers the sum of loss at a
            makespan that never grows.
        refine_steps: a work budget instead of a clock: after the first solution, exactly this
            many refiner steps (no search), so the plan is the same on a busy or an idle
            machine (``time_limit_s`` still bounds the search for the first solution). Needs
            ``anytime`` and ``refine``; None = refine until ``time_limit_s``.
        checkpoints_s: times (s after the call) at which to record the best plan so far, in
            ``info["checkpoints"]``: dicts with ``t_s``, ``makespan``, ``soc``, ``sum_of_loss``
            and ``configs`` ((T+1, N) int32 vertices, None before the first solution).
    """
    warmup()
    t0 = time.perf_counter()
    problem = prepare(grid, starts, goals, sinr if network_aware else None)
    info: dict[str, Any] = {
        "planner": "lacam_net" if network_aware else "lacam",
        "objective": OBJECTIVE_ALIASES.get(objective, objective),
        "reachable": problem.reachable,
    }
    if not problem.reachable:
        wall = time.perf_counter() - t0
        return PlanResult(
            problem.to_cells(problem.start[None]),
            False,
            wall,
            None,
            0,
            {**info, "optimal": False, "reason": "a goal is unreachable"},
        )
    search = LaCAMSearch(
        problem,
        seed=seed,
        objective=objective,
        anytime=anytime,
        swap=swap,
        restart_prob=restart_prob,
        random_insert_prob=random_insert_prob,
    )
    config = RefineConfig() if refine is True else (refine or None)
    deadline = t0 + time_limit_s
    run = _Anytime(search, problem, t0, checkpoints_s)
    exhausted = search.search(deadline, t0, max_nodes, pause_at_first=True)
    run.tick()
    if refine_steps is not None and (config is None or not anytime):
        raise ValueError("refine_steps needs anytime=True and a refiner (refine=True)")
    if anytime and search.goal_node is not None and not exhausted:
        if refine_steps is not None:
            run.refine_fixed(config, int(refine_steps), seed, max_steps)  # type: ignore[arg-type]
            info.update(run.refiner.stats() if run.refiner is not None else {})
        elif config is None:
            exhausted = run.search_only(deadline, max_nodes)
        else:
            exhausted = run.refine_and_search(config, deadline, max_nodes, seed, max_steps)
            info.update(run.refiner.stats() if run.refiner is not None else {})
    run.tick(final=True)
    configs, cost = run.best()
    solved = configs is not None
    if configs is None:
        configs = problem.start[None]
        limit = "node limit" if search.hit_node_limit else "time limit"
        info["reason"] = "proven infeasible" if exhausted else limit
    elif max_steps is not None and len(configs) - 1 > max_steps:
        solved = False
        info["reason"] = f"makespan {len(configs) - 1} exceeds max_steps {max_steps}"
    first = _plan_stats(search.first_configs, problem.goal)
    info.update(
        iterations=search.iterations,
        explored=len(search.explored),
        optimal=bool(exhausted and search.goal_node is not None),
        cost=cost,
        first_cost=search.first_cost,
        first_makespan=first["makespan"],
        first_soc=first["soc"],
    )
    if checkpoints_s:
        info["checkpoints"] = run.records
    return PlanResult(
        problem.to_cells(configs),
        solved,
        time.perf_counter() - t0,
        search.first_solution_at,
        len(search.explored),
        info,
    )


def plan_lacam_net(
    grid: GridMap | np.ndarray, starts: np.ndarray, goals: np.ndarray, **kwargs: Any
) -> PlanResult:
    """LaCAM* whose PIBT prefers higher-SINR cells among equally short moves."""
    return plan_lacam(grid, starts, goals, network_aware=True, **kwargs)


__all__ = [
    "OBJECTIVES",
    "HNode",
    "LaCAMSearch",
    "RefineConfig",
    "plan_lacam",
    "plan_lacam_net",
    "warmup",
]
