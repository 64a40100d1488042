"""LaCAM*'s search (Okumura, AAAI 2023 / IJCAI 2023): lazy constraint addition over configurations.

The high level is a depth-first search over joint configurations (an open *stack* and an explored
map keyed by configuration); each high-level node owns a breadth-first queue of low-level
constraint nodes ("agent i goes to v", added one agent at a time in the node's priority order).
Popping a low-level node asks PIBT (:func:`panama.mapf.pibt_kernels.set_new_config`) for a successor
that respects its constraints, so each configuration is expanded lazily, one successor at a time.
LaCAM* keeps searching after the first solution: a re-discovered configuration adds an edge and a
Dijkstra-style pass rewrites parent pointers and g-values, nodes with f >= the incumbent are
pruned, and the search proves optimality when the stack empties. Follows lacam3's
``planner.cpp``; :meth:`LaCAMSearch.insert_plan` is its ``apply_new_solution`` (how refined
plans enter the graph). :mod:`panama.mapf.lacam` runs it with the refiner.
"""

from __future__ import annotations

import random
import time
from collections import deque
from typing import Any

import numba
import numpy as np

from panama.mapf.pibt import Problem, Workspace
from panama.mapf.pibt_kernels import set_new_config

# sum_of_loss (lacam3's SoC objective): per step, count the agents not resting on their goal
# (an agent that waits on its goal and leaves later is not charged for the wait, unlike SoC).
OBJECTIVES = ("sum_of_loss", "makespan")
OBJECTIVE_ALIASES = {"soc": "sum_of_loss"}
_ROOT_LNODE: tuple[Any, int, int, int] = (None, -1, -1, 0)  # (parent, agent, vertex, depth)


@numba.njit(cache=True)
def _node_stats(q_from, q_to, goal, dist, parent_prio, makespan):
    """Edge cost q_from -> q_to, h(q_to), PIBT priorities and the agent order of the new node."""
    n = q_to.shape[0]
    cost = 0
    h = 0
    prio = np.empty(n)
    for i in range(n):
        d = dist[i, q_to[i]]
        h = max(h, d) if makespan else h + d
        if q_from[i] != goal[i] or q_to[i] != goal[i]:
            cost += 1
        prio[i] = parent_prio[i] + 1.0 if d != 0 else parent_prio[i] - np.floor(parent_prio[i])
    if makespan:
        cost = 1
    return cost, h, prio, np.argsort(-prio, kind="mergesort").astype(np.int32)


@numba.njit(cache=True)
def _edge_cost(c1, c2, goal, makespan):
    if makespan:
        return 1
    cost = 0
    for i in range(c1.shape[0]):
        if c1[i] != goal[i] or c2[i] != goal[i]:
            cost += 1
    return cost


class HNode:
    """A high-level node: one configuration with its lazily grown constraint tree."""

    __slots__ = ("config", "f", "g", "h", "head", "neighbors", "order", "parent", "prio", "tree")

    def __init__(
        self,
        config: np.ndarray,
        parent: HNode | None,
        g: int,
        h: int,
        prio: np.ndarray,
        order: np.ndarray,
    ) -> None:
        self.config = config  # (N,) int32
        self.parent = parent
        self.g, self.h, self.f = g, h, g + h
        self.prio = prio  # (N,) float64
        self.order = order  # (N,) int32 agents by decreasing priority
        self.neighbors: list[tuple[HNode, int]] = []  # (node, edge cost), both directions
        self.tree: list[Any] | None = None  # low-level queue; None = root not yet popped
        self.head = 0

    def next_lowlevel(self, rng: random.Random, nbr: list[list[int]]) -> Any:
        """Pop the next constraint node (breadth-first) and enqueue its children; None if done."""
        if self.tree is None:
            self.tree, node = [], _ROOT_LNODE
        elif self.head < len(self.tree):
            node = self.tree[self.head]
            self.tree[self.head] = None
            self.head += 1
            if self.head > 4096 and 2 * self.head > len(self.tree):
                del self.tree[: self.head]
                self.head = 0
        else:
            return None
        depth = node[3]
        if depth < len(self.config):
            agent = int(self.order[depth])
            v = int(self.config[agent])
            cands = [*nbr[v], v]
            rng.shuffle(cands)
            self.tree.extend((node, agent, u, depth + 1) for u in cands)
        return node


class LaCAMSearch:
    """One LaCAM* run; ``search`` returns when the stack empties or the deadline passes."""

    def __init__(
        self,
        problem: Problem,
        *,
        seed: int,
        objective: str,
        anytime: bool,
        swap: bool,
        restart_prob: float,
        random_insert_prob: float,
    ) -> None:
        objective = OBJECTIVE_ALIASES.get(objective, objective)
        if objective not in OBJECTIVES:
            raise ValueError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
        self.p = problem
        self.makespan_obj = objective == "makespan"
        self.anytime, self.swap = anytime, swap
        self.restart_prob, self.random_insert_prob = restart_prob, random_insert_prob
        self.rng = random.Random(seed)
        self.ws = Workspace(problem.nbr.shape[0], problem.num_agents, seed)
        self.nbr = [row[:d].tolist() for row, d in zip(problem.nbr, problem.deg, strict=True)]
        self.explored: dict[bytes, HNode] = {}
        self.open: list[HNode] = []  # the DFS stack, top = end
        self.goal_node: HNode | None = None
        self.iterations = 0
        self.hit_node_limit = False
        self.first_solution_at: float | None = None
        self.first_cost: int | None = None
        self.first_configs: np.ndarray | None = None  # (T+1, N) int32 first solution
        self.root = self._new_node(problem.start.copy(), None)
        self.open.append(self.root)

    def _new_node(self, config: np.ndarray, parent: HNode | None) -> HNode:
        p = self.p
        key = config.tobytes()
        config = np.frombuffer(key, dtype=np.int32)  # share memory with the explored-map key
        if parent is None:
            prio = p.dist[np.arange(len(config)), config] / (p.nbr.shape[0] + 2.0)
            cost, h, _, _ = _node_stats(config, config, p.goal, p.dist, prio, self.makespan_obj)
            order = np.argsort(-prio, kind="stable").astype(np.int32)
            node = HNode(config, None, 0, int(h), prio, order)
        else:
            cost, h, prio, order = _node_stats(
                parent.config, config, p.goal, p.dist, parent.prio, self.makespan_obj
            )
            node = HNode(config, parent, parent.g + int(cost), int(h), prio, order)
            node.neighbors.append((parent, int(cost)))
            parent.neighbors.append((node, int(cost)))
        self.explored[key] = node
        return node

    def _rewrite(self, h_from: HNode, h_to: HNode) -> None:
        """Connect h_from - h_to and propagate shorter g-values (Dijkstra on the explored graph)."""
        if all(n is not h_to for n, _ in h_from.neighbors):
            cost = int(_edge_cost(h_from.config, h_to.config, self.p.goal, self.makespan_obj))
            h_from.neighbors.append((h_to, cost))
            h_to.neighbors.append((h_from, cost))
        queue = deque([h_from])
        while queue:
            n_from = queue.popleft()
            for n_to, cost in n_from.neighbors:
                g = n_from.g + cost
                if g < n_to.g:
                    n_to.g, n_to.f, n_to.parent = g, g + n_to.h, n_from
                    queue.append(n_to)
                    if self.goal_node is not None and n_to.f < self.goal_node.f:
                        self.open.append(n_to)

    def search(
        self, deadline: float, t_start: float, max_nodes: int | None, pause_at_first: bool = False
    ) -> bool:
        """Run until deadline (or the first solution if ``pause_at_first``); a later call
        resumes. True if the search space was exhausted (optimal or infeasible)."""
        rng, open_ = self.rng, self.open
        g, ws = self.p.kernel_args, self.ws.arrays  # kernel arguments, built once
        n = self.p.num_agents
        while open_:
            if time.perf_counter() > deadline:
                return False
            if max_nodes is not None and len(self.explored) >= max_nodes:
                self.hit_node_limit = True
                return False
            self.iterations += 1
            node = open_[-1]
            goal_node = self.goal_node
            if goal_node is not None and rng.random() < self.random_insert_prob:
                k = rng.randrange(len(open_))
                open_[k], open_[-1] = open_[-1], open_[k]
                node = open_[-1]
            if goal_node is not None and node.f >= goal_node.f:
                open_.pop()
                continue
            if goal_node is None and node.h == 0:
                self.goal_node = node
                self.first_solution_at = time.perf_counter() - t_start
                self.first_cost = node.g
                self.first_configs = self.solution()
                if not self.anytime or pause_at_first:
                    return False
                continue
            low = node.next_lowlevel(rng, self.nbr)
            if low is None:
                open_.pop()
                continue
            q_to = np.full(n, -1, dtype=np.int32)
            while low[1] != -1:
                q_to[low[1]] = low[2]
                low = low[0]
            if not set_new_config(node.config, q_to, node.order, g, ws, self.swap):
                continue
            known = self.explored.get(q_to.tobytes())
            if known is not None:
                self._rewrite(node, known)
                open_.append(known if rng.random() >= self.restart_prob else self.root)
            else:
                open_.append(self._new_node(q_to, node))
        return True

    def insert_plan(self, configs: np.ndarray) -> None:
        """Add a valid (T+1, N) plan from the start to the explored graph (lacam3's
        apply_new_solution): known configurations are connected by rewrites, new ones become
        open nodes, so the incumbent's g drops to the plan's cost if that is lower."""
        h_from = self.root
        for config in configs[1:]:
            known = self.explored.get(np.ascontiguousarray(config, dtype=np.int32).tobytes())
            if known is None:
                known = self._new_node(np.asarray(config, dtype=np.int32), h_from)
                self.open.append(known)
            else:
                self._rewrite(h_from, known)
            h_from = known

    def solution(self) -> np.ndarray | None:
        """(T+1, N) int32 configurations of the incumbent, or None."""
        node, configs = self.goal_node, []
        while node is not None:
            configs.append(node.config)
            node = node.parent
        return np.stack(configs[::-1]) if configs else None


__all__ = ["OBJECTIVES", "OBJECTIVE_ALIASES", "HNode", "LaCAMSearch"]
