"""The CPU step as compiled kernels (numba), equal bit for bit to the torch ops.

Why: on CPU the torch version of a step is ~60 small ops (scatter, gather, argsort, pointer
doubling, the reward terms); at a few thousand agents per call their dispatch and intermediate
tensors cost more than the work. One pass per env over its N agents does the same in a
fraction of the time. The torch ops (conflicts.py, fields.path_rows, priority.py, reward.py,
conflicts.path_conflict, Observer.update / vector) stay the reference and the path for other devices;
backends.py puts both behind one interface, and tests/env/test_backends.py checks that both give
identical TensorDicts and states.

Three kernels:
  move_phase, per env in order (the same rules as conflicts.py): bumps via the move table; swaps
    stop both agents; vertex conflicts go to the best rank (a stayer holds its cell); a mover
    whose chain of "agent on my target" ends at a stayer stays (chains that end at an empty cell
    or close a rotation move); path conflicts read the intention layer of time t; distances and
    plans from the path tables; ranks by (on goal, distance, tie-break); the dynamic layers
    (agents, -min rank of intentions) are patched to time t + 1.
  bookkeeping: first arrivals, arrival steps and the episode counters, and with the default
    reward (ShapedReward) every term and their sum in the same pass.
  vector_features: the (3 + 2k) vector observation.
The observation window gather is not here: torch's index_select already runs at memory speed.
The kernels work on arrays; their wrappers hand back named results (:class:`MovePhase`,
:class:`Bookkeeping`, the reward terms by name), so no caller depends on an order.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np
import torch

from panama import keys
from panama.env.priority import ON_GOAL_OFFSET
from panama.env.reward import RewardWeights

_UNKNOWN, _MOVES, _BLOCKED = 0, 1, 2
# rows of the bookkeeping kernel's (6, B, N) terms array, in REWARD_TERM_NAMES order
_GOAL, _TIME, _COLLISION, _PBRS, _PATH_CONFLICT, _NETWORK = (
    keys.REWARD_TERM_NAMES.index(name) for name in (
        keys.TERM_GOAL, keys.TERM_TIME, keys.TERM_COLLISION, keys.TERM_PBRS,
        keys.TERM_PATH_CONFLICT, keys.TERM_NETWORK))


@numba.njit(cache=True, boundscheck=False, nogil=True)
def _move_phase(cell, action, rank, goal, map_id, moves, paths, plan, tiebreak, dyn, pad_index,
                plane, m, intentions, hw, out_cell, out_d, out_plan, out_rank, out_on_goal,
                out_blocked, out_conflict):  # pragma: no cover - compiled
    b_total, n = cell.shape
    k = out_plan.shape[2]
    occ = np.full(hw, -1, np.int64)
    claim = np.full(hw, np.iinfo(np.int64).max, np.int64)
    target = np.empty(n, np.int64)
    occupant = np.empty(n, np.int64)
    moving = np.empty(n, np.bool_)
    state = np.empty(n, np.int64)
    walk = np.empty(n, np.int64)
    key = np.empty(n, np.int64)
    order = np.empty(n, np.int64)
    fill = -np.float32(n)
    for b in range(b_total):
        base = map_id[b] * hw
        c = cell[b]
        for i in range(n):
            a = action[b, i]
            if a < 0 or a > 4:  # checked where actions enter the env; kept for direct callers
                raise ValueError("move_phase: an action is outside 0..4")
            target[i] = moves[(base + c[i]) * 5 + a]
            occ[c[i]] = i
        for i in range(n):
            occupant[i] = occ[target[i]]
        for i in range(n):
            j = occupant[i]
            mv = target[i] != c[i]
            if mv and j >= 0 and target[j] == c[i]:
                mv = False  # swap
            moving[i] = mv
        # vertex round: a stayer holds its own cell with key -1, else the best rank wins
        for i in range(n):
            t = target[i] if moving[i] else c[i]
            kk = rank[b, i] if moving[i] else -1
            if kk < claim[t]:
                claim[t] = kk
        for i in range(n):
            if moving[i] and claim[target[i]] != rank[b, i]:
                moving[i] = False
        for i in range(n):
            claim[target[i]] = np.iinfo(np.int64).max
            claim[c[i]] = np.iinfo(np.int64).max
            occ[c[i]] = -1
        # cascades: follow "agent on my target"; a chain ending at a stayer blocks every mover on it
        for i in range(n):
            state[i] = _UNKNOWN if moving[i] else _BLOCKED
        for i in range(n):
            if state[i] != _UNKNOWN:
                continue
            length, j, result = 0, i, _MOVES
            while True:
                walk[length] = j
                length += 1
                state[j] = -1 - i  # on the current walk
                nxt = occupant[j]
                if nxt < 0:
                    break  # empty target cell
                if state[nxt] == _BLOCKED:
                    result = _BLOCKED
                    break
                if state[nxt] == _MOVES or state[nxt] == -1 - i:
                    break  # known mover, or a rotation closed
                j = nxt
            for q in range(length):
                state[walk[q]] = result
        for i in range(n):
            new = target[i] if state[i] == _MOVES else c[i]
            out_cell[b, i] = new
            out_blocked[b, i] = action[b, i] != 0 and new == c[i]
            out_on_goal[b, i] = new == goal[b, i]
            row = paths[b, i, new]
            out_d[b, i] = row[0]
            for q in range(k):
                out_plan[b, i, q] = row[1 + q]
            if intentions:
                # -min rank of the agents whose path covers the cell, read at time t
                out_conflict[b, i] = dyn[b, plane + pad_index[new]] + np.float32(rank[b, i]) > 0
            else:
                out_conflict[b, i] = False
        # priorities of t + 1: insertion sort of the keys starting from the order at time t
        # (keys are distinct and change little per step, so this is ~O(N))
        for i in range(n):
            kk = out_d[b, i] * n + tiebreak[b, i]
            key[i] = kk + ON_GOAL_OFFSET if out_on_goal[b, i] else kk
            order[rank[b, i]] = i
        for r in range(1, n):
            j = order[r]
            kj = key[j]
            q = r - 1
            while q >= 0 and key[order[q]] > kj:
                order[q + 1] = order[q]
                q -= 1
            order[q + 1] = j
        for r in range(n):
            out_rank[b, order[r]] = r
        # dynamic layers of t + 1: agents, then intentions
        for i in range(n):
            dyn[b, pad_index[c[i]]] = 0.0
        for i in range(n):
            dyn[b, pad_index[out_cell[b, i]]] = 1.0
        if intentions:
            for i in range(n):
                for q in range(m):
                    dyn[b, plane + pad_index[plan[b, i, q]]] = fill
            for i in range(n):
                val = -np.float32(out_rank[b, i])
                for q in range(m):
                    idx = plane + pad_index[out_plan[b, i, q]]
                    if val > dyn[b, idx]:
                        dyn[b, idx] = val


@numba.njit(cache=True, boundscheck=False, nogil=True)
def _vector(cell, goal, on_goal, plan, scaled_row, scaled_col, vector):  # pragma: no cover
    b_total, n = cell.shape
    k = (vector.shape[2] - 3) // 2
    for b in range(b_total):
        for i in range(n):
            c, vec = cell[b, i], vector[b, i]
            row0, col0 = scaled_row[c], scaled_col[c]
            vec[0] = scaled_row[goal[b, i]] - row0
            vec[1] = scaled_col[goal[b, i]] - col0
            vec[2] = np.float32(1.0) if on_goal[b, i] else np.float32(0.0)
            for q in range(k):
                vec[3 + 2 * q] = scaled_row[plan[b, i, q]] - row0
                vec[4 + 2 * q] = scaled_col[plan[b, i, q]] - col0


@numba.njit(cache=True, boundscheck=False, nogil=True)
def _bookkeeping(on_goal, on_goal_old, reached, arrival, t, collisions, path_conflicts, blocked,
                 conflict, d_old, d_new, sinr, goal, time, collision, beta, gamma, path_conflict,
                 network_weight, network_on_goal, terms, total, first_out, reached_out,
                 arrival_out, t_out, collisions_out, path_conflicts_out):  # pragma: no cover - compiled
    b_total, n = on_goal.shape
    reward = terms.shape[1] == b_total  # the shaped reward too (else zero-size terms/total)
    w_goal, w_time, w_coll = np.float32(goal), np.float32(time), np.float32(collision)
    w_conf, w_net = np.float32(path_conflict), np.float32(network_weight)
    w_net_neg = np.float32(-network_weight)
    network = sinr.shape[0] == b_total
    zero = np.float32(0.0)
    for b in range(b_total):
        now = t[b] + 1
        t_out[b] = now
        coll, conf = collisions[b], path_conflicts[b]
        for i in range(n):
            g = on_goal[b, i]
            first = g and not reached[b, i]
            first_out[b, i] = first
            reached_out[b, i] = reached[b, i] or g
            arrival_out[b, i] = now if g and not on_goal_old[b, i] else arrival[b, i]
            coll += blocked[b, i]
            conf += conflict[b, i]
            if not reward:
                continue
            t0 = w_goal if first else zero
            t2 = w_coll if blocked[b, i] else zero
            t3 = np.float32((np.float64(d_old[b, i]) - np.float64(d_new[b, i]) * gamma) * beta)
            t4 = w_conf if conflict[b, i] else zero
            paid = network and (network_on_goal or not g)
            t5 = sinr[b, i] * w_net_neg + w_net if paid else zero
            terms[_GOAL, b, i], terms[_TIME, b, i], terms[_COLLISION, b, i] = t0, w_time, t2
            terms[_PBRS, b, i], terms[_PATH_CONFLICT, b, i], terms[_NETWORK, b, i] = t3, t4, t5
            total[b, i] = t0 + w_time + t2 + t3 + t4 + t5
        collisions_out[b], path_conflicts_out[b] = coll, conf


_NO_SINR = np.zeros((0, 0), np.float32)


class Bookkeeping(NamedTuple):
    """One step's arrivals and counters and, when the kernel paid it, the default reward.

    Attributes:
        first_arrival, reached: (B, N) bool.
        arrival: (B, N) int64 step of the latest arrival.
        t, collisions, path_conflicts: (B,) int64 episode counters after the step.
        terms: {name: (B, N) float32} the ShapedReward terms in REWARD_TERM_NAMES order, or
            None without weights.
        total: (B, N) float32 their sum, or None without weights.
    """

    first_arrival: torch.Tensor
    reached: torch.Tensor
    arrival: torch.Tensor
    t: torch.Tensor
    collisions: torch.Tensor
    path_conflicts: torch.Tensor
    terms: dict[str, torch.Tensor] | None
    total: torch.Tensor | None


class MovePhase(NamedTuple):
    """The agents after the move phase of one step.

    Attributes:
        cell, dist, rank: (B, N) int64 new cells, distances to the goals and priorities.
        plan: (B, N, K) int64 planned cells from the new cells.
        on_goal, blocked, path_conflict: (B, N) bool.
    """

    cell: torch.Tensor
    dist: torch.Tensor
    plan: torch.Tensor
    rank: torch.Tensor
    on_goal: torch.Tensor
    blocked: torch.Tensor
    path_conflict: torch.Tensor


# passed to the kernel when it pays no reward (it then reads no weight)
_NO_WEIGHTS = RewardWeights(goal=0.0, time=0.0, collision=0.0, pbrs_beta=0.0, gamma=1.0,
                            path_conflict=0.0, network=0.0)


def bookkeeping(on_goal: torch.Tensor, on_goal_old: torch.Tensor, reached: torch.Tensor,
                arrival: torch.Tensor, t: torch.Tensor, collisions: torch.Tensor,
                path_conflicts: torch.Tensor, blocked: torch.Tensor, conflict: torch.Tensor,
                d_old: torch.Tensor, d_new: torch.Tensor, sinr: torch.Tensor | None,
                weights: RewardWeights | None) -> Bookkeeping:
    """First arrivals and episode counters of one step and, given ``weights``, the terms of
    :class:`~panama.env.reward.ShapedReward` in the same pass (the same float operations:
    float32 terms, the shaping term in float64 without fused multiply-add, summed left to
    right; tests check both agree bit for bit). One pass, because a second kernel call costs
    ~10 µs of argument conversion per step.

    Args: (B, N) on_goal at t + 1 and t, reached, arrival, blocked, path conflict, distances at
        t and t + 1; (B,) t, collisions, path_conflicts; sinr (B, N) normalized SINR at the new
        cells, or None with the network off; ``weights`` or None (no reward).

    Returns:
        The new counters, and the terms and total given ``weights`` (see :class:`Bookkeeping`).
    """
    b, n = on_goal.shape
    flags = torch.empty(2, b, n, dtype=torch.bool)  # first arrival, reached
    arrival_out = torch.empty(b, n, dtype=torch.int64)
    counters = torch.empty(3, b, dtype=torch.int64)
    rows = 0 if weights is None else b
    terms = torch.empty(len(keys.REWARD_TERM_NAMES), rows, n)
    total = torch.empty(rows, n)
    w = _NO_WEIGHTS if weights is None else weights
    f, c = flags.numpy(), counters.numpy()
    _bookkeeping(on_goal.numpy(), on_goal_old.numpy(), reached.numpy(), arrival.numpy(),
                 t.numpy(), collisions.numpy(), path_conflicts.numpy(), blocked.numpy(),
                 conflict.numpy(), d_old.numpy(), d_new.numpy(),
                 _NO_SINR if sinr is None else sinr.numpy(), w.goal, w.time, w.collision,
                 w.pbrs_beta, w.gamma, w.path_conflict, w.network, bool(w.network_on_goal),
                 terms.numpy(),
                 total.numpy(), f[0], f[1], arrival_out.numpy(), c[0], c[1], c[2])
    first, reached_out = flags.unbind(0)
    t_new, coll, conf = counters.unbind(0)
    paid = weights is not None
    named = dict(zip(keys.REWARD_TERM_NAMES, terms.unbind(0), strict=True)) if paid else None
    return Bookkeeping(first_arrival=first, reached=reached_out, arrival=arrival_out, t=t_new,
                       collisions=coll, path_conflicts=conf, terms=named,
                       total=total if paid else None)


class NumpyViews:
    """``tensor.numpy()`` of long-lived tensors, kept per tensor object: the call costs a few µs,
    and a step passes a dozen tables that change only when episodes reset. Each env owns one
    (the views keep their tensors alive, so a process-wide cache would pin dropped envs' tables).
    """

    def __init__(self, size: int = 16) -> None:
        self.size = size
        self._views: dict[int, tuple[torch.Tensor, np.ndarray]] = {}

    def __call__(self, t: torch.Tensor) -> np.ndarray:
        hit = self._views.get(id(t))
        if hit is not None and hit[0] is t:
            return hit[1]
        if len(self._views) >= self.size:
            self._views.pop(next(iter(self._views)))
        view = t.numpy()
        self._views[id(t)] = (t, view)
        return view


def vector_features(cell: torch.Tensor, goal: torch.Tensor, on_goal: torch.Tensor,
                    plan: torch.Tensor, scaled_row: torch.Tensor, scaled_col: torch.Tensor,
                    k: int, views: NumpyViews) -> torch.Tensor:
    """(B, N, 3 + 2k) float32 vector observations (as Observer.vector computes them).

    The spatial window stays a torch ``index_select``: it runs at memory speed already, while
    the vector's five small torch ops cost more in dispatch than in work.
    """
    b, n = cell.shape
    out = torch.empty(b, n, 3 + 2 * k)
    _vector(cell.numpy(), views(goal), on_goal.numpy(), plan.numpy(), views(scaled_row),
            views(scaled_col), out.numpy())
    return out


def move_phase(cell: torch.Tensor, action: torch.Tensor, rank: torch.Tensor, goal: torch.Tensor,
               map_id: torch.Tensor, moves: torch.Tensor, paths: torch.Tensor, plan: torch.Tensor,
               tiebreak: torch.Tensor, dynamic: torch.Tensor, pad_index: torch.Tensor, m: int,
               intentions: bool, views: NumpyViews) -> MovePhase:
    """Run the kernel on CPU tensors; ``dynamic`` (B, 2, Hp, Wp) is patched in place.

    Args:
        cell, action, rank, goal, tiebreak: (B, N) int64; map_id (B,) int64.
        moves: (P*H*W*5,) int64 bumped targets; paths: (B, N, H*W, 1 + K) path tables;
            plan: (B, N, K) int64 planned cells at time t.
        pad_index: (H*W,) int64 padded flat index of each cell; m: intention cells per agent.
        intentions: maintain the intention channel and path conflicts (Observer.exact_by_rank);
            False leaves both to the pairwise torch code.
        views: the caller's cache of numpy views of the long-lived tables.

    Returns:
        The agents after the move (see :class:`MovePhase`).
    """
    b, n = cell.shape
    hw, k = paths.shape[2], paths.shape[3] - 1
    ints = torch.empty(3, b, n, dtype=torch.int64)  # cell, distance, rank
    flags = torch.empty(3, b, n, dtype=torch.bool)  # on goal, blocked, path conflict
    plan_out = torch.empty(b, n, k, dtype=torch.int64)
    plane = dynamic.shape[2] * dynamic.shape[3]
    i, f = ints.numpy(), flags.numpy()
    np_ = views
    _move_phase(cell.numpy(), action.numpy(), rank.numpy(), np_(goal), np_(map_id), np_(moves),
                np_(paths), plan.numpy(), np_(tiebreak), np_(dynamic).reshape(b, 2 * plane),
                np_(pad_index), plane, m, intentions, hw, i[0], i[1], plan_out.numpy(), i[2],
                f[0], f[1], f[2])
    new_cell, d, new_rank = ints.unbind(0)
    on_goal, blocked, conflict = flags.unbind(0)
    return MovePhase(cell=new_cell, dist=d, plan=plan_out, rank=new_rank, on_goal=on_goal,
                     blocked=blocked, path_conflict=conflict)


__all__ = ["Bookkeeping", "MovePhase", "NumpyViews", "bookkeeping", "move_phase",
           "vector_features"]
