"""PIBT (Okumura et al., AIJ 2022): priority inheritance with backtracking, one step at a time.

The compiled configuration generator :func:`set_new_config` is shared with LaCAM*, which calls
it with some agents' next cells fixed by low-level constraints. It follows lacam3's ``pibt.cpp``:
candidates (4 neighbours + stay) sorted by distance-to-goal with a random tie-break, priority
inheritance written as an explicit stack (numba has no cheap recursion), and the optional swap
technique (Okumura, IJCAI 2023) that lets two agents pass each other in corridors.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numba
import numpy as np

from panama.evaluation.baselines import PlanResult
from panama.maps.grid import GridMap, as_blocked
from panama.planning import UNREACHABLE, distance_fields

_DR = np.array([-1, 1, 0, 0], dtype=np.int64)  # neighbour order = actions up, down, left, right
_DC = np.array([0, 0, -1, 1], dtype=np.int64)
NET_TIE_WEIGHT = 0.9  # share of the [0, 1) tie-break taken by (1 - sinr) in network-aware runs


@dataclass
class Problem:
    """A MAPF instance flattened for the kernels: vertex v = row * width + col."""

    width: int
    nbr: np.ndarray  # (V, 4) int32 free neighbours of each cell, -1 padded
    deg: np.ndarray  # (V,) int32 number of free neighbours
    dist: np.ndarray  # (N, V) int32 BFS distance to each agent's goal; unreachable -> V + 1
    start: np.ndarray  # (N,) int32
    goal: np.ndarray  # (N,) int32
    tb_base: np.ndarray  # (V,) float64 deterministic part of the tie-break, in [0, 1)
    tb_scale: float  # weight of the random part of the tie-break
    reachable: bool  # every goal reachable from its start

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
) -> Problem:
    """Validate an instance and flatten it; ``sinr`` (H, W) enables the SINR tie-break."""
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
    nbr, deg = _neighbour_table(np.ascontiguousarray(~blocked))
    fields = distance_fields(grid, goals).reshape(len(goals), h * w)  # (N, V) int32
    dist = np.where(fields == UNREACHABLE, h * w + 1, fields).astype(np.int32)
    start = (starts[:, 0] * w + starts[:, 1]).astype(np.int32)
    goal = (goals[:, 0] * w + goals[:, 1]).astype(np.int32)
    reachable = bool((fields[np.arange(len(start)), start] != UNREACHABLE).all())
    if sinr is None:
        tb_base, tb_scale = np.zeros(h * w), 0.999
    else:
        s = np.clip(np.asarray(sinr, dtype=np.float64).reshape(h * w), 0.0, 1.0)
        tb_base, tb_scale = NET_TIE_WEIGHT * (1.0 - s), 0.999 - NET_TIE_WEIGHT
    dist, tb_base = np.ascontiguousarray(dist), np.ascontiguousarray(tb_base)
    return Problem(w, nbr, deg, dist, start, goal, tb_base, float(tb_scale), reachable)


@numba.njit(cache=True)
def _neighbour_table(free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    h, w = free.shape
    nbr = np.full((h * w, 4), -1, dtype=np.int32)
    deg = np.zeros(h * w, dtype=np.int32)
    for r in range(h):
        for c in range(w):
            if not free[r, c]:
                continue
            v = r * w + c
            for k in range(4):
                nr, nc = r + _DR[k], c + _DC[k]
                if 0 <= nr < h and 0 <= nc < w and free[nr, nc]:
                    nbr[v, deg[v]] = nr * w + nc
                    deg[v] += 1
    return nbr, deg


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


@numba.njit(cache=True)
def _rand(rng: np.ndarray) -> float:
    x = rng[0]
    x ^= x >> np.uint64(12)
    x ^= x << np.uint64(25)
    x ^= x >> np.uint64(27)
    rng[0] = x
    return float((x * np.uint64(2685821657736338717)) >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@numba.njit(cache=True)
def _pull_through(vp, vl, nbr, deg, goal, occ_now):
    """Cells a pull from vp into vl can continue to: count and the last one (-1 if none).

    Excluded are vp itself and dead ends held by an agent resting on its goal.
    """
    n, nxt = 0, -1
    for k in range(deg[vl]):
        u = nbr[vl, k]
        a = occ_now[u]
        if not (u == vp or (deg[u] == 1 and a != -1 and goal[a] == u)):
            n += 1
            nxt = u
    return n, nxt


@numba.njit(cache=True)
def _swap_required(pusher, puller, vp, vl, g, occ_now):
    """lacam3's is_swap_required: the two agents face each other in a corridor."""
    nbr, deg, dist, goal = g[0], g[1], g[2], g[3]
    while dist[pusher, vl] < dist[pusher, vp]:
        n, nxt = _pull_through(vp, vl, nbr, deg, goal, occ_now)
        if n >= 2:
            return False  # there is room to let the pusher pass
        if n <= 0:
            break
        vp, vl = vl, nxt
    return dist[puller, vp] < dist[puller, vl] and (
        dist[pusher, vp] == 0 or dist[pusher, vl] < dist[pusher, vp]
    )


@numba.njit(cache=True)
def _swap_possible(vp0, vl0, g, occ_now):
    """lacam3's is_swap_possible: pulling along the corridor reaches a branching cell."""
    nbr, deg, goal = g[0], g[1], g[3]
    vp, vl = vp0, vl0
    for _ in range(nbr.shape[0]):  # bound: a pull can walk around a ring that avoids vp0
        if vl == vp0:
            return False
        n, nxt = _pull_through(vp, vl, nbr, deg, goal, occ_now)
        if n >= 2:
            return True
        if n <= 0:
            return False
        vp, vl = vl, nxt
    return False


@numba.njit(cache=True)
def _prepare_agent(i, q_from, q_to, g, ws, swap):
    """Sort agent i's candidates (neighbours + stay) and decide whether to emulate a swap."""
    nbr, deg, dist, tb_base, tb_scale = g[0], g[1], g[2], g[4], g[5]
    occ_now, cand, aws, rng = ws[0][0], ws[1], ws[2], ws[3]
    v = q_from[i]
    m = deg[v]
    keys = np.empty(5)
    for k in range(m + 1):
        u = nbr[v, k] if k < m else v
        key = dist[i, u] + tb_base[u] + tb_scale * _rand(rng)
        pos = k  # insertion sort, at most 5 items
        while pos > 0 and keys[pos - 1] > key:
            keys[pos] = keys[pos - 1]
            cand[i, pos] = cand[i, pos - 1]
            pos -= 1
        keys[pos] = key
        cand[i, pos] = u
    aws[0, i], aws[1, i], aws[2, i] = m + 1, 0, -1
    if not swap:
        return
    best, sw = cand[i, 0], -1
    j = occ_now[best]
    if (
        j != -1
        and j != i
        and q_to[j] == -1
        and _swap_required(i, j, v, q_from[j], g, occ_now)
        and _swap_possible(q_from[j], v, g, occ_now)
    ):
        sw = j
    elif best != v:  # "clear" operation, cf. push and swap
        for k in range(m):
            a = occ_now[nbr[v, k]]
            if (
                a != -1
                and best != q_from[a]
                and _swap_required(a, i, v, best, g, occ_now)
                and _swap_possible(best, v, g, occ_now)
            ):
                sw = a
                break
    if sw != -1:
        for k in range((m + 1) // 2):  # reverse the scoring: step away and pull sw behind
            cand[i, k], cand[i, m - k] = cand[i, m - k], cand[i, k]
        aws[2, i] = sw


@numba.njit(cache=True)
def _finish_success(i, q_from, q_to, occ, aws, swap):
    """After i secured its first choice, pull the swap partner into i's old cell if free."""
    sw = aws[2, i]
    if swap and aws[1, i] == 0 and sw != -1 and q_to[sw] == -1 and occ[1, q_from[i]] == -1:
        occ[1, q_from[i]] = sw
        q_to[sw] = q_from[i]


@numba.njit(cache=True)
def _pibt(i0, q_from, q_to, g, ws, swap):
    """funcPIBT(i0) with the recursion unrolled onto ``aws[3]``; True if i0 secured a cell."""
    occ, cand, aws = ws[0], ws[1], ws[2]
    occ_now, occ_next, stack = occ[0], occ[1], aws[3]
    _prepare_agent(i0, q_from, q_to, g, ws, swap)
    stack[0] = i0
    sp = 1
    ret = -1  # result of the frame just popped: -1 none, 0 failed, 1 succeeded
    while sp > 0:
        i = stack[sp - 1]
        if ret == 1:  # the agent we pushed moved away, so i keeps its reservation
            _finish_success(i, q_from, q_to, occ, aws, swap)
            sp -= 1
            continue
        if ret == 0:
            aws[1, i] += 1  # the pushed agent could not move: try i's next candidate
        ret = -1
        pushed = False
        while aws[1, i] < aws[0, i]:
            u = cand[i, aws[1, i]]
            if occ_next[u] != -1:
                aws[1, i] += 1
                continue
            j = occ_now[u]
            if j != -1 and q_to[j] == q_from[i]:  # swap conflict
                aws[1, i] += 1
                continue
            occ_next[u] = i
            q_to[i] = u
            if j != -1 and u != q_from[i] and q_to[j] == -1:  # priority inheritance
                _prepare_agent(j, q_from, q_to, g, ws, swap)
                stack[sp] = j
                sp += 1
                pushed = True
            else:
                ret = 1
            break
        if pushed:
            continue
        if ret == 1:
            _finish_success(i, q_from, q_to, occ, aws, swap)
        else:
            occ_next[q_from[i]] = i
            q_to[i] = q_from[i]
            ret = 0
        sp -= 1
    return ret == 1


@numba.njit(cache=True)
def set_new_config(q_from, q_to, order, g, ws, swap):
    """Fill the -1 entries of ``q_to`` (N,) int32 by PIBT in ``order``; False if it failed.

    ``g`` is :attr:`Problem.kernel_args`, ``ws`` :attr:`Workspace.arrays`. Entries already set
    in ``q_to`` are constraints (LaCAM's low-level nodes); a constraint set with a vertex or swap
    conflict, or an agent that cannot secure any cell, fails the call.
    """
    n = q_from.shape[0]
    occ_now, occ_next = ws[0][0], ws[0][1]
    for i in range(n):
        occ_now[q_from[i]] = i
    ok = True
    for i in range(n):
        v = q_to[i]
        if v == -1:
            continue
        j = occ_now[v]
        if occ_next[v] != -1 or (j != -1 and j != i and q_to[j] == q_from[i]):
            ok = False
            break
        occ_next[v] = i
    if ok:
        for i in order:
            if q_to[i] == -1 and not _pibt(i, q_from, q_to, g, ws, swap):
                ok = False
                break
    for i in range(n):
        occ_now[q_from[i]] = -1
        if q_to[i] != -1:
            occ_next[q_to[i]] = -1
    if not ok:
        occ_next[:] = -1
    return ok


@numba.njit(cache=True)
def init_priorities(q, dist, num_cells):
    """PIBT's initial priorities: distance-to-goal scaled into [0, 1) as a tie-break."""
    n = q.shape[0]
    prio = np.empty(n)
    for i in range(n):
        prio[i] = dist[i, q[i]] / (num_cells + 2.0)
    return prio


@numba.njit(cache=True)
def update_priorities(q, prio, dist):
    """+1 per step away from the goal; reset to the fractional tie-break once on the goal."""
    n = q.shape[0]
    out = np.empty(n)
    for i in range(n):
        out[i] = prio[i] + 1.0 if dist[i, q[i]] != 0 else prio[i] - np.floor(prio[i])
    return out


@numba.njit(cache=True)
def _rollout(configs, t0, t1, prio, g, ws, swap):
    """Run PIBT from configs[t0] until everyone is on its goal or t1; returns the last t."""
    dist, goal = g[2], g[3]
    n = configs.shape[1]
    t = t0
    while t < t1 and not (configs[t] == goal).all():
        q_to = np.full(n, -1, dtype=np.int32)
        set_new_config(configs[t], q_to, np.argsort(-prio, kind="mergesort"), g, ws, swap)
        configs[t + 1] = q_to
        prio[:] = update_priorities(q_to, prio, dist)
        t += 1
    return t


def run_pibt(
    problem: Problem, *, seed: int, max_steps: int, time_limit_s: float, swap: bool
) -> tuple[np.ndarray, bool]:
    """PIBT rollout -> ((T+1, N) int32 configurations, solved). Checks the clock every 64 steps."""
    deadline = time.perf_counter() + time_limit_s
    ws = Workspace(problem.nbr.shape[0], problem.num_agents, seed)
    configs = np.empty((max_steps + 1, problem.num_agents), dtype=np.int32)  # (T+1, N)
    configs[0] = problem.start
    prio = init_priorities(problem.start, problem.dist, problem.nbr.shape[0])
    t = 0
    while t < max_steps and time.perf_counter() < deadline:
        t_end = min(t + 64, max_steps)
        t_next = _rollout(configs, t, t_end, prio, problem.kernel_args, ws.arrays, swap)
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
) -> PlanResult:
    """Classic PIBT until all agents are on their goals or ``max_steps``.

    Args:
        swap: add lacam3's swap technique (off by default: the classic algorithm).
        network_aware: break distance ties towards higher ``sinr`` cells (pibt_net).
    """
    warmup()
    t0 = time.perf_counter()
    problem = prepare(grid, starts, goals, sinr if network_aware else None)
    steps = 1000 if max_steps is None else int(max_steps)
    if not problem.reachable:
        configs, solved = problem.start[None].copy(), False
    else:
        configs, solved = run_pibt(
            problem, seed=seed, max_steps=steps, time_limit_s=time_limit_s, swap=swap
        )
    wall = time.perf_counter() - t0
    return PlanResult(
        paths=problem.to_cells(configs),
        solved=solved,
        wall_s=wall,
        first_solution_s=wall if solved else None,
        expanded=len(configs) - 1,
        info={
            "planner": "pibt_net" if network_aware else "pibt",
            "swap": swap,
            "reachable": problem.reachable,
        },
    )


_WARM = False


def warmup() -> None:
    """Compile (or load from numba's cache) the kernels once per process, off the clock."""
    global _WARM
    if _WARM:
        return
    _WARM = True
    blocked = np.zeros((2, 3), dtype=bool)
    problem = prepare(blocked, np.array([[0, 0], [0, 2]]), np.array([[0, 2], [0, 0]]))
    for swap in (False, True):
        run_pibt(problem, seed=0, max_steps=8, time_limit_s=60.0, swap=swap)


def plan_pibt_net(
    grid: GridMap | np.ndarray, starts: np.ndarray, goals: np.ndarray, **kwargs: object
) -> PlanResult:
    """PIBT that prefers higher-SINR cells among equally short moves (plain PIBT if sinr=None)."""
    return plan_pibt(grid, starts, goals, network_aware=True, **kwargs)  # type: ignore[arg-type]


__all__ = [
    "Problem",
    "Workspace",
    "plan_pibt",
    "plan_pibt_net",
    "prepare",
    "run_pibt",
    "set_new_config",
    "warmup",
]
