"""Compiled kernels (numba) of the LNS refiner: reservation table, space-time A*, neighbourhoods.

The refiner (:mod:`panama.mapf.refine`) keeps a conflict-free plan as one path per agent and a
dense reservation table ``occ (H, V) int32``: ``occ[t, v]`` is the agent on vertex v at time t
(-1 if none). Rows 0..``hz[0]`` are valid and row ``hz[0]`` is the *static* row: from then on
every agent rests on its goal, so any later time reads that row. An agent's path is
``paths[i, :ends[i] + 1]``; after ``ends[i]`` (its arrival, the first step of its final stay) it
rests on its goal. ``costs[i]`` is the path's *loss* (LaCAM*'s sum-of-loss share: steps not spent
resting on the goal) and ``lb[i]`` its lower bound, the BFS distance from start to goal.

:func:`plan_path` is prioritized planning's single-agent planner: A* over (vertex, time) states
against the table, minimising loss (a wait on the goal is free), with the static row collapsing
all times >= ``hz[0]`` into one layer, so the state space is finite. :func:`lns_step` replans one
neighbourhood agent by agent and keeps the new paths only if their total loss is not larger.

The tuples passed in are built by :class:`panama.mapf.refine.Refiner`:

- ``inst`` = ``(nbr (V, 4) int32, deg (V,) int32, dist (N, V) int32, starts (N,) int32,
  goals (N,) int32, lb (N,) int64, tbq (V,) int64 quantised tie-break)``;
- ``plan`` = ``(paths (N, H) int32, ends (N,) int64, costs (N,) int64, occ (H, V) int32,
  hz (1,) int64)``;
- ``aws`` = ``(state (H*V, 3) int32, gen (2,) int64)``, the A* scratch arrays: per space-time
  state (t * V + v) its stamp, g and parent, side by side so that a lookup touches one cache
  line. A state is valid only where its stamp equals ``gen[0]``, so nothing is ever reset;
  ``gen[1]`` counts expansions, the refiner's measure of work.
"""

from __future__ import annotations

import numba
import numpy as np

from panama.mapf.pibt_kernels import _rand

TB_BITS = 20  # quantised tie-break in the heap key: (f << 40) | (h << 20) | tie-break
_H_MASK = (1 << 20) - 1
MAX_BOUND = (1 << 23) - 1  # f must fit in the key's top bits


@numba.njit(cache=True)
def _randint(rng, n):
    return min(int(_rand(rng) * n), n - 1)


@numba.njit(cache=True)
def _push(keys, vals, n, key, val):
    if n == keys.shape[0]:
        grown_k = np.empty(2 * n, dtype=np.int64)
        grown_v = np.empty(2 * n, dtype=np.int64)
        grown_k[:n] = keys
        grown_v[:n] = vals
        keys, vals = grown_k, grown_v
    i = n
    while i > 0:
        p = (i - 1) >> 1
        if keys[p] <= key:
            break
        keys[i], vals[i] = keys[p], vals[p]
        i = p
    keys[i], vals[i] = key, val
    return keys, vals, n + 1


@numba.njit(cache=True)
def _pop(keys, vals, n):
    key, val = keys[0], vals[0]
    n -= 1
    last_k, last_v = keys[n], vals[n]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= n:
            break
        if c + 1 < n and keys[c + 1] < keys[c]:
            c += 1
        if keys[c] >= last_k:
            break
        keys[i], vals[i] = keys[c], vals[c]
        i = c
    keys[i], vals[i] = last_k, last_v
    return key, val, n


@numba.njit(cache=True)
def path_loss(path, end, goal):
    """Steps of ``path[:end + 1]`` not spent resting on ``goal`` (waits on the goal are free)."""
    c = 0
    for t in range(1, end + 1):
        if path[t - 1] != goal or path[t] != goal:
            c += 1
    return c


@numba.njit(cache=True)
def enroll(occ, hz, path, end, goal, i):
    """Write agent i's path and its rest on the goal into the table (grows the horizon)."""
    horizon = hz[0]
    if end > horizon:
        for t in range(horizon + 1, end + 1):
            occ[t, :] = occ[horizon, :]
        hz[0] = horizon = end
    for t in range(end + 1):
        occ[t, path[t]] = i
    for t in range(end + 1, horizon + 1):
        occ[t, goal] = i


@numba.njit(cache=True)
def clear(occ, hz, path, end, goal, i):
    """Remove agent i's path and rest from the table."""
    for t in range(end + 1):
        if occ[t, path[t]] == i:
            occ[t, path[t]] = -1
    for t in range(end + 1, hz[0] + 1):
        if occ[t, goal] == i:
            occ[t, goal] = -1


@numba.njit(cache=True)
def _goal_penalty(occ, goal, horizon):
    """(horizon + 2,) int64: least extra loss, over the distance, of an agent that cannot be on
    its goal before time a, given when the others occupy the goal.

    Resting on the goal from a free time a costs |I| + 1 for every later occupied interval I
    (leave just before, come back just after); arriving later costs 1 per step of delay; so
    ``late[a] = min(S(a), 1 + late[a + 1])`` on free times (S: that sum of later intervals) and
    ``1 + late[a + 1]`` on occupied ones. Added to the distance it is an admissible, consistent
    A* heuristic that sees the cost of a busy goal, which the distance alone does not: without
    it A* expands every cheaper space-time state before accepting the dodges.
    """
    late = np.zeros(horizon + 2, dtype=np.int64)
    later, run = 0, 0  # S(a); length of the occupied interval being scanned
    for a in range(horizon, -1, -1):
        if occ[a, goal] != -1:
            run += 1
            late[a] = 1 + late[a + 1]
        else:
            if run > 0:
                later += run + 1
                run = 0
            late[a] = min(later, 1 + late[a + 1])
    return late


@numba.njit(cache=True)
def plan_path(start, goal, dist_i, nbr, deg, occ, horizon, bound, t_max, tbq, aws, out, max_expand):
    """Least-loss conflict-free path start -> goal against ``occ``; its arrival time, or
    -1 (none with loss <= bound within ``max_expand`` expansions) or -2 (longer than ``out``).

    The path must arrive by ``t_max``; past ``horizon`` it continues in the static layer (with
    ``t_max = horizon``, the makespan objective's cap, it cannot). It is written to
    ``out[:arrival + 1]``; its trailing waits on the goal are dropped.
    """
    state, gen_arr = aws
    gen_arr[0] += 1
    gen = gen_arr[0]
    nv = nbr.shape[0]
    last = -1  # the last time another agent is on the goal: arrive later to stay for good
    for t in range(horizon + 1):
        if occ[t, goal] != -1:
            last = t
    late = _goal_penalty(occ, goal, horizon)
    h0 = np.int64(dist_i[start]) + late[min(dist_i[start], horizon + 1)]
    bound = min(bound, MAX_BOUND)
    if last == horizon or occ[0, start] != -1 or h0 > bound:
        return -1
    keys = np.empty(1024, dtype=np.int64)
    vals = np.empty(1024, dtype=np.int64)
    state[start, 0], state[start, 1], state[start, 2] = gen, 0, -1
    keys, vals, n = _push(keys, vals, 0, (h0 << 40) | (min(h0, _H_MASK) << 20) | tbq[start], start)
    expanded = 0
    while n > 0:
        key, s, n = _pop(keys, vals, n)
        f, h = key >> 40, (key >> 20) & _H_MASK
        g = f - h
        if g > state[s, 1]:
            continue  # stale heap entry
        t, v = s // nv, s % nv
        if v == goal and t > last:
            gen_arr[1] += expanded
            end = _write_path(s, goal, state, nv, out)
            return -1 if end > t_max else end
        expanded += 1
        if expanded > max_expand:
            break
        static = t >= horizon
        if (static and t_max <= horizon) or t >= t_max:
            continue
        nt = horizon if static else t + 1
        for k in range(deg[v] + 1):
            u = nbr[v, k] if k < deg[v] else v
            if (u == v and static) or occ[nt, u] != -1:
                continue
            if u != v:
                j = occ[t, u]
                if j != -1 and occ[nt, v] == j:
                    continue  # swap conflict
            ng = g + (0 if (v == goal and u == goal) else 1)
            hu = np.int64(dist_i[u]) + late[min(nt + dist_i[u], horizon + 1)]
            if ng + hu > bound:
                continue
            ns = nt * nv + u
            if state[ns, 0] == gen and state[ns, 1] <= ng:
                continue
            state[ns, 0], state[ns, 1], state[ns, 2] = gen, ng, s
            key = ((ng + hu) << 40) | (min(hu, _H_MASK) << 20) | tbq[u]
            keys, vals, n = _push(keys, vals, n, key, ns)
    gen_arr[1] += expanded
    return -1


@numba.njit(cache=True)
def _write_path(s, goal, state, nv, out):
    length = 0
    x = s
    while state[x, 2] != -1:
        x = state[x, 2]
        length += 1
    if length >= out.shape[0]:
        return -2
    x = s
    for t in range(length, -1, -1):
        out[t] = x % nv
        x = state[x, 2]
    end = length
    while end > 0 and out[end - 1] == goal:
        end -= 1
    return end


@numba.njit(cache=True)
def lns_step(agents, inst, plan, aws, tmp, strict, t_max, max_expand, rng):
    """Replan ``agents`` (in a random order) against everyone else; keep the result if its total
    loss is lower, or equal with a sum of arrival times that is not larger (only lower loss if
    ``strict``). ``max_expand`` caps each agent's A*. Returns (status, gain): status 1 kept, 0 rejected, -2 a path outgrew the table (the caller
    grows it); the plan is unchanged unless status is 1."""
    nbr, deg, dist, starts, goals, lb, tbq = inst
    paths, ends, costs, occ, hz = plan
    k = agents.shape[0]
    for m in range(k - 1, 0, -1):
        j = _randint(rng, m + 1)
        agents[m], agents[j] = agents[j], agents[m]
    old, rest = 0, 0
    for a in agents:
        old += costs[a]
        rest += lb[a]
        clear(occ, hz, paths[a], ends[a], goals[a], a)
    new_ends = np.empty(k, dtype=np.int64)
    new_costs = np.empty(k, dtype=np.int64)
    new, done, status = 0, 0, 1
    for m in range(k):
        a = agents[m]
        rest -= lb[a]
        bound = old - new - rest - (1 if strict else 0)
        e = plan_path(
            starts[a], goals[a], dist[a], nbr, deg, occ, hz[0], bound, t_max, tbq, aws,
            tmp[m], max_expand,
        )  # fmt: skip
        if e < 0:
            status = -2 if e == -2 else 0
            break
        new_ends[m] = e
        new_costs[m] = path_loss(tmp[m], e, goals[a])
        new += new_costs[m]
        enroll(occ, hz, tmp[m], e, goals[a], a)
        done += 1
    if status == 1 and new == old and not strict:
        old_arrival, new_arrival = 0, 0  # equal loss: keep the change only if no one is later
        for m in range(k):
            old_arrival += ends[agents[m]]
            new_arrival += new_ends[m]
        if new_arrival > old_arrival:
            status = 0
    gain = 0
    if status == 1:
        for m in range(k):
            a = agents[m]
            paths[a, : new_ends[m] + 1] = tmp[m, : new_ends[m] + 1]
            ends[a], costs[a] = new_ends[m], new_costs[m]
        gain = old - new
    else:
        for m in range(done):
            clear(occ, hz, tmp[m], new_ends[m], goals[agents[m]], agents[m])
        for a in agents:
            enroll(occ, hz, paths[a], ends[a], goals[a], a)
    hz[0] = ends.max()  # rows past the new horizon are stale; enroll rebuilds them on growth
    return status, gain


@numba.njit(cache=True)
def random_neighbourhood(n, k, rng):
    """k distinct agents uniformly at random."""
    perm = np.arange(n)
    for m in range(k):
        j = m + _randint(rng, n - m)
        perm[m], perm[j] = perm[j], perm[m]
    return perm[:k].copy()


@numba.njit(cache=True)
def agent_neighbourhood(k, inst, plan, rng):
    """MAPF-LNS's agent-based neighbourhood: a late agent and the agents met by random walks
    through the space-time cells from which it could still arrive earlier. Lateness is arrival
    minus distance (what the sum of costs charges): the loss hides an agent that reached its
    goal early but has to leave it for a late passer-by."""
    dist, lb = inst[2], inst[5]
    paths, ends, _, occ, hz = plan
    n = ends.shape[0]
    a, worst = -1, 0
    for _ in range(8):  # the latest of a few random agents
        j = _randint(rng, n)
        if ends[j] - lb[j] > worst:
            a, worst = j, ends[j] - lb[j]
    if a == -1:
        return random_neighbourhood(n, k, rng)
    nbr, deg = inst[0], inst[1]
    chosen = np.zeros(n, dtype=np.bool_)
    out = np.empty(k, dtype=np.int64)
    out[0], chosen[a], m = a, True, 1
    cand = np.empty(5, dtype=np.int64)
    for _ in range(4 * k):
        if m >= k:
            break
        t = _randint(rng, ends[a])
        v = paths[a, t]
        while m < k:
            c = 0
            for q in range(deg[v] + 1):
                u = nbr[v, q] if q < deg[v] else v
                if t + 1 + dist[a, u] < ends[a]:
                    cand[c] = u
                    c += 1
            if c == 0:
                break
            v = cand[_randint(rng, c)]
            t += 1
            j = occ[min(t, hz[0]), v]
            if j != -1 and not chosen[j]:
                out[m], chosen[j] = j, True
                m += 1
    return out[:m].copy()


@numba.njit(cache=True)
def map_neighbourhood(k, inst, plan, rng):
    """Map-based neighbourhood: the agents that pass (before resting) through the cells nearest
    to a cell that a random agent crosses, in breadth-first order."""
    nbr, deg = inst[0], inst[1]
    paths, ends, _, occ, hz = plan
    n, nv = ends.shape[0], nbr.shape[0]
    a = _randint(rng, n)
    v0 = paths[a, _randint(rng, ends[a] + 1)]
    seen = np.zeros(nv, dtype=np.bool_)
    chosen = np.zeros(n, dtype=np.bool_)
    queue = np.empty(nv, dtype=np.int64)
    out = np.empty(k, dtype=np.int64)
    queue[0], seen[v0] = v0, True
    head, tail, m = 0, 1, 0
    while head < tail and m < k:
        v = queue[head]
        head += 1
        for t in range(hz[0] + 1):
            j = occ[t, v]
            if j != -1 and not chosen[j] and t <= ends[j]:
                out[m], chosen[j] = j, True
                m += 1
                if m >= k:
                    break
        for q in range(deg[v]):
            u = nbr[v, q]
            if not seen[u]:
                seen[u] = True
                queue[tail] = u
                tail += 1
    return out[:m].copy()


__all__ = [
    "agent_neighbourhood",
    "clear",
    "enroll",
    "lns_step",
    "map_neighbourhood",
    "path_loss",
    "plan_path",
    "random_neighbourhood",
]
