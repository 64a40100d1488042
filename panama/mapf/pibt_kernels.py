"""PIBT's compiled kernels (numba): the configuration generator shared by PIBT and LaCAM*.

Everything here works on flattened instances (vertex v = row * width + col) and two tuples
built in :mod:`panama.mapf.pibt`:

- ``g`` = :attr:`~panama.mapf.pibt.Problem.kernel_args` =
  ``(nbr (V, 4) int32, deg (V,) int32, dist (N, V) int32, goal (N,) int32, tb_base (V,) float64,
  tb_scale float)``;
- ``ws`` = :attr:`~panama.mapf.pibt.Workspace.arrays` =
  ``(occ (2, V) int32, cand (N, 5) int32, aws (4, N) int32, rng (1,) uint64)``.

:func:`set_new_config` follows lacam3's ``pibt.cpp``: candidates (4 neighbours + stay) sorted by
distance-to-goal plus a tie-break in [0, 1), priority inheritance written as an explicit stack
(numba has no cheap recursion), and the optional swap technique (Okumura, IJCAI 2023).
:func:`set_new_config_ranked` is the same generator over candidate orders given from outside
(:func:`rank_candidates`) instead of the distance sort: CS-PIBT (:mod:`panama.mapf.cs_pibt`)
is that generator without the swap technique, and the shield may turn the technique on.

The tie-break of a candidate that brings the agent closer to its goal is
``tb_base[u] + tb_scale * random`` (the SINR preference of the network-aware variants); every
other candidate (waiting, stepping aside, being pushed off the goal) keeps classic PIBT's purely
random ``RANDOM_TIE_SCALE * random``. A deterministic order there would make agents pushed by
the same neighbour escape the same way every time and livelock in corridors.
"""

from __future__ import annotations

import numba
import numpy as np

_DR = np.array([-1, 1, 0, 0], dtype=np.int64)  # neighbour order = actions up, down, left, right
_DC = np.array([0, 0, -1, 1], dtype=np.int64)
RANDOM_TIE_SCALE = 0.999  # the purely random tie-break of classic PIBT, in [0, 0.999)


@numba.njit(cache=True)
def neighbour_table(free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(H, W) bool free cells -> (V, 4) int32 free neighbours (-1 padded), (V,) int32 degree."""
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
def _sort_candidates(i, v, g, ws):
    """Agent i's candidates (neighbours of v + stay) by distance plus tie-break into cand[i]."""
    nbr, deg, dist, tb_base, tb_scale = g[0], g[1], g[2], g[4], g[5]
    cand, aws, rng = ws[1], ws[2], ws[3]
    m = deg[v]
    keys = np.empty(5)
    for k in range(m + 1):
        u = nbr[v, k] if k < m else v
        r = _rand(rng)  # one draw per candidate, whatever the branch (reproducible plans)
        if dist[i, u] < dist[i, v]:  # a move towards the goal: network-aware tie-break
            key = dist[i, u] + tb_base[u] + tb_scale * r
        else:  # waiting, stepping aside or being pushed off the goal: random (symmetry breaking)
            key = dist[i, u] + RANDOM_TIE_SCALE * r
        pos = k  # insertion sort, at most 5 items
        while pos > 0 and keys[pos - 1] > key:
            keys[pos] = keys[pos - 1]
            cand[i, pos] = cand[i, pos - 1]
            pos -= 1
        keys[pos] = key
        cand[i, pos] = u
    aws[0, i] = m + 1


@numba.njit(cache=True)
def _prepare_agent(i, q_from, q_to, g, ws, swap, ranked):
    """Order agent i's candidates and decide whether to emulate a swap.

    ``ranked``: the candidates are already in ``cand[i, :aws[0, i]]`` (:func:`rank_candidates`)
    and are kept in that order; otherwise they are sorted by distance (:func:`_sort_candidates`).
    """
    occ_now, cand, aws = ws[0][0], ws[1], ws[2]
    v = q_from[i]
    if not ranked:
        _sort_candidates(i, v, g, ws)
    aws[1, i], aws[2, i] = 0, -1
    if not swap:
        return  # g is not read below this line: CS-PIBT without a map passes an empty one
    nbr, deg = g[0], g[1]
    m = deg[v]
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
        c = aws[0, i]
        for k in range(c // 2):  # reverse the scoring: step away and pull sw behind
            cand[i, k], cand[i, c - 1 - k] = cand[i, c - 1 - k], cand[i, k]
        aws[2, i] = sw


@numba.njit(cache=True)
def _finish_success(i, q_from, q_to, occ, aws, swap):
    """After i secured its first choice, pull the swap partner into i's old cell if free."""
    sw = aws[2, i]
    if swap and aws[1, i] == 0 and sw != -1 and q_to[sw] == -1 and occ[1, q_from[i]] == -1:
        occ[1, q_from[i]] = sw
        q_to[sw] = q_from[i]


@numba.njit(cache=True)
def _pibt(i0, q_from, q_to, g, ws, swap, ranked):
    """funcPIBT(i0) with the recursion unrolled onto ``aws[3]``; True if i0 secured a cell."""
    occ, cand, aws = ws[0], ws[1], ws[2]
    occ_now, occ_next, stack = occ[0], occ[1], aws[3]
    _prepare_agent(i0, q_from, q_to, g, ws, swap, ranked)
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
                _prepare_agent(j, q_from, q_to, g, ws, swap, ranked)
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
    return _set_new_config(q_from, q_to, order, g, ws, swap, False)


@numba.njit(cache=True)
def set_new_config_ranked(q_from, q_to, order, g, ws, swap):
    """:func:`set_new_config` over given candidate orders instead of the distance sort.

    The candidates are those :func:`rank_candidates` wrote into ``ws`` (a learned ranking:
    CS-PIBT); priority inheritance, backtracking and, with ``swap``, the swap technique are
    PIBT's. The swap technique reads ``g`` (map and distances); without it ``g`` is not read.
    """
    return _set_new_config(q_from, q_to, order, g, ws, swap, True)


@numba.njit(cache=True)
def rank_candidates(q_from, ranked, ws):
    """Load each agent's candidates, best first, into ``ws`` for :func:`set_new_config_ranked`.

    ``cand[i]`` gets the distinct cells of ``ranked[i]`` ((N, K) flat cells) in their order,
    then ``q_from[i]`` if it is not among them (staying is every agent's last resort, as in
    PIBT); ``aws[0, i]`` their count. Raises ValueError on a cell outside ``[0, V)``, two agents
    on one cell, or more distinct candidates than ``cand`` has columns. Adjacency is the
    caller's to check (:func:`panama.mapf.cs_pibt.check_ranking`).
    """
    occ_now, cand, aws = ws[0][0], ws[1], ws[2]
    num_cells, width = occ_now.shape[0], cand.shape[1]
    n = q_from.shape[0]
    bad = 0  # 1 outside, 2 shared cell, 3 too many candidates
    for i in range(n):
        v = q_from[i]
        if v < 0 or v >= num_cells:
            bad = 1
            break
        if occ_now[v] != -1:
            bad = 2
            break
        occ_now[v] = i
        c, own = 0, False
        for k in range(ranked.shape[1]):
            u = ranked[i, k]
            if u < 0 or u >= num_cells:
                bad = 1
                break
            seen = False
            for m in range(c):
                seen = seen or cand[i, m] == u
            if seen:
                continue
            if c == width:
                bad = 3
                break
            cand[i, c] = u
            c += 1
            own = own or u == v
        if bad == 0 and not own:
            if c == width:
                bad = 3
            else:
                cand[i, c] = v
                c += 1
        if bad != 0:
            break
        aws[0, i] = c
    for i in range(n):  # leave occ clean, as the generator expects
        v = q_from[i]
        if 0 <= v < num_cells and occ_now[v] == i:
            occ_now[v] = -1
    if bad == 1:
        raise ValueError("rank_candidates: a cell outside the map")
    if bad == 2:
        raise ValueError("rank_candidates: two agents on one cell")
    if bad == 3:
        raise ValueError("rank_candidates: more distinct candidates than the workspace holds")


@numba.njit(cache=True)
def _set_new_config(q_from, q_to, order, g, ws, swap, ranked):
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
            if q_to[i] == -1 and not _pibt(i, q_from, q_to, g, ws, swap, ranked):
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
def init_agent_priorities(q, dist, num_cells):
    """PIBT's initial priorities: distance-to-goal scaled into [0, 1) as a tie-break."""
    n = q.shape[0]
    prio = np.empty(n)
    for i in range(n):
        prio[i] = dist[i, q[i]] / (num_cells + 2.0)
    return prio


@numba.njit(cache=True)
def step_agent_priorities(q, prio, dist):
    """+1 per step away from the goal; reset to the fractional tie-break once on the goal."""
    n = q.shape[0]
    out = np.empty(n)
    for i in range(n):
        out[i] = prio[i] + 1.0 if dist[i, q[i]] != 0 else prio[i] - np.floor(prio[i])
    return out


@numba.njit(cache=True)
def pibt_steps(configs, t0, t1, prio, g, ws, swap):
    """Run PIBT from configs[t0] until everyone is on its goal or t1; returns the last t."""
    dist, goal = g[2], g[3]
    n = configs.shape[1]
    t = t0
    while t < t1 and not (configs[t] == goal).all():
        q_to = np.full(n, -1, dtype=np.int32)
        set_new_config(configs[t], q_to, np.argsort(-prio, kind="mergesort"), g, ws, swap)
        configs[t + 1] = q_to
        prio[:] = step_agent_priorities(q_to, prio, dist)
        t += 1
    return t


@numba.njit(cache=True)
def env_priority_order(q, dist, tiebreak):
    """Agents from highest to lowest priority by PanamaEnv's rule: smaller distance first, ties
    to the smaller tie-break value, agents on their goal last (among themselves by tie-break)."""
    n = q.shape[0]
    key = np.empty(n, dtype=np.int64)
    for i in range(n):
        d = dist[i, q[i]]
        key[i] = np.int64(d) * n + tiebreak[i] + (np.int64(1) << 50 if d == 0 else 0)
    return np.argsort(key, kind="mergesort")


@numba.njit(cache=True)
def pibt_steps_env_priority(configs, t0, t1, tiebreak, g, ws, swap):
    """``pibt_steps`` with the env's dynamic priorities instead of PIBT's elapsed-time ones, so a
    demonstration yields exactly where the env's priority (what the observation shows) says."""
    dist, goal = g[2], g[3]
    n = configs.shape[1]
    t = t0
    while t < t1 and not (configs[t] == goal).all():
        q_to = np.full(n, -1, dtype=np.int32)
        set_new_config(
            configs[t], q_to, env_priority_order(configs[t], dist, tiebreak), g, ws, swap
        )
        configs[t + 1] = q_to
        t += 1
    return t


__all__ = [
    "RANDOM_TIE_SCALE",
    "env_priority_order",
    "init_agent_priorities",
    "neighbour_table",
    "pibt_steps",
    "pibt_steps_env_priority",
    "rank_candidates",
    "set_new_config",
    "set_new_config_ranked",
    "step_agent_priorities",
]
