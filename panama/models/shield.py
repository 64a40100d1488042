"""Shielded execution: a Q-value policy whose joint move is settled by CS-PIBT.

A greedy one-step policy deadlocks in congestion (two agents each waiting for the other). The
shield keeps what the network learned, the order of each agent's five actions by Q-value
(network-aware Q-values thus keep steering toward good coverage), but lets PIBT's priority
inheritance decide who moves where (:mod:`panama.mapf.cs_pibt`). The moves it returns have no
conflict, so the env executes them as they are.

Usage (any PanamaEnv, any Q-value policy that writes ``("agents", "action_value")``)::

    policy, env_cfg = load_policy("panama")
    env = PanamaEnv(env_cfg, batch_size=[8])
    shielded = CSPIBTShield(policy, env)
    rollout = env.rollout(env_cfg.max_steps, shielded)

The shield keeps PIBT's per-agent priorities between calls and starts them afresh for every
env row at step 0 of its episode, so it must be called exactly once per env step.

``stall_steps`` (beyond the paper; 0 = CS-PIBT as published): PIBT reaches every goal because
each agent's first preference is a step along a shortest path, so the agent that has waited
longest (the highest priority) always makes progress. A learned ranking can instead send an
agent back and forth for ever. An agent whose distance to its goal has not reached a new
minimum for ``stall_steps`` steps ranks its moves by that distance (Q-values break ties) until
it does, which gives it PIBT's progress back while every other agent follows the network.

``distance_prior`` (beyond the paper; 0 = the learned ranking alone, as published): each
action's key is the network's probability for it (softmax of its outputs) minus
``distance_prior`` times the step's change of the distance to the goal (-1, 0 or +1). With a
prior in (0, 1) the network overrides a one-step difference in distance only where it is
confident (its probabilities differ by more than the prior), e.g. to wait or step aside as the
expert did; elsewhere the agent ranks its moves as PIBT does, which is what keeps every agent
moving towards its goal in dense crowds. A prior above 1 makes the ranking PIBT's with the
network breaking ties. ``tie_noise`` adds fresh uniform noise of that size to every key at
every step (seeded by ``seed``): near-ties are then broken at random, as PIBT breaks its ties,
where a deterministic ranking can send the same agents round the same loop for ever.

``sinr_weight`` (beyond the paper; 0 = coverage only through the network's Q-values): each
action's key also gets ``sinr_weight`` times the normalized SINR in [0, 1] of the cell it leads
to, read from ``sinr`` (an (H, W) map, e.g. D-Net's for the map) or, without one, from the
env's own link tables (network on). It is a deployment-time knob on the blackout / makespan
trade-off: the same policy, from "ignore coverage" at 0 to "prefer covered cells over a step
towards the goal" above the distance prior.

``blackout_cost`` (beyond the paper; 0 = shortest paths): the distances the shield ranks by
(the distance prior, the stall fallback, the swap technique's corridors) become the
coverage-weighted cost-to-go of :mod:`panama.planning.coverage`, in which every step spent in
a blackout cell of the SINR map (``sinr``, or the env's tables) costs ``1 + blackout_cost``: an
agent prefers a detour through covered cells wherever it avoids more blackout steps than it
adds steps, times ``blackout_cost``. The key's distance change is divided by the cost of the
agent's current cell, so a step along a cheapest path changes the key by the same
``-distance_prior`` as with plain distances. This is the knob that moves the blackout /
makespan trade-off most (docs/deployment.md), with the same trained policy.

``swap`` (beyond the paper, on by default; False = CS-PIBT as published): PIBT+swap's technique
on top of the ranking (:mod:`panama.mapf.cs_pibt`): an agent whose first preference is a step
towards its goal onto an agent that must pass it head-on in a corridor steps away and pulls
that agent through, when the corridor behind leads to a branching cell. With a ranking by
distance (ties as PIBT breaks them), the shield's moves are PIBT's (``swap=False``) or
PIBT+swap's (``swap=True``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from panama import keys as K
from panama.env.conflicts import bumped_targets
from panama.env.fields import FIELD_STORE, StepCosts
from panama.mapf.cs_pibt import (
    DISTANCE_PRIOR,
    STALL_STEPS,
    SWAP,
    TIE_NOISE,
    cs_pibt_grid,
    initial_priority,
    update_priority,
)
from panama.maps.grid import ACTION_DELTAS
from panama.models.policy import ACTION_VALUE
from panama.utils.validate import require_int
from panama.wireless.link import blackout_from_normalized


class CSPIBTShield:
    """Wrap ``policy`` (observations -> Q-values) so that ``env``'s agents move by CS-PIBT.

    Args:
        policy: TensorDict module writing ``("agents", "action_value")`` of shape (*B, N, 5).
        env: the PanamaEnv the policy acts in (its state gives cells, goals and distances).
        stall_steps: steps without a new closest approach to its goal after which an agent
            ranks its moves by distance (0 = never: the published CS-PIBT).
        swap: add PIBT+swap's swap technique (False: the published CS-PIBT).
        distance_prior: weight of the distance change in each action's key (0: the
            network's ranking alone).
        tie_noise: size of the fresh uniform noise added to every key (0: deterministic).
        seed: the noise's generator seed.
        sinr_weight: weight of the target cell's normalized SINR in each action's key.
        sinr: (H, W) normalized SINR in [0, 1] for ``sinr_weight`` and ``blackout_cost``
            (None: the env's tables).
        blackout_cost: extra cost of a step in a blackout cell in the distances ranked by.
    """

    def __init__(
        self, policy: Any, env: Any, stall_steps: int = STALL_STEPS, swap: bool = SWAP,
        distance_prior: float = DISTANCE_PRIOR, tie_noise: float = TIE_NOISE, seed: int = 0,
        sinr_weight: float = 0.0, sinr: Any = None, blackout_cost: int = 0,
    ) -> None:
        if stall_steps < 0:
            raise ValueError(f"stall_steps must be >= 0, got {stall_steps}")
        if not isinstance(swap, bool):
            raise ValueError(f"swap must be True or False, got {swap!r}")
        for name, value in (("distance_prior", distance_prior), ("tie_noise", tie_noise),
                            ("sinr_weight", sinr_weight)):
            if isinstance(value, bool) or not isinstance(value, int | float) or not value >= 0:
                raise ValueError(f"{name} must be a number >= 0, got {value!r}")
        require_int("blackout_cost", blackout_cost, 0)
        self.policy = policy
        self.env = env
        self.stall_steps = int(stall_steps)
        self.swap = swap
        self.distance_prior = float(distance_prior)
        self.tie_noise = float(tie_noise)
        self.sinr_weight = float(sinr_weight)
        self.blackout_cost = int(blackout_cost)
        needs_map = self.sinr_weight or self.blackout_cost
        table = self._sinr_table(env, sinr) if needs_map else None
        self._sinr = table if self.sinr_weight else None
        self._black = None if not self.blackout_cost or table is None \
            else blackout_from_normalized(table.numpy())  # (P or 1, H*W) bool
        self._step_costs: dict[int, StepCosts] = {}  # pool map -> its step costs
        self._costs: torch.Tensor | None = None  # (B, N, H*W, 1) coverage cost-to-go
        self._rng = torch.Generator().manual_seed(int(seed))
        self._priority: np.ndarray | None = None  # (B, N) float64
        self._best: torch.Tensor | None = None  # (B, N) closest approach this episode
        self._stall: torch.Tensor | None = None  # (B, N) steps since it
        dr, dc = ACTION_DELTAS[:, 0], ACTION_DELTAS[:, 1]
        self._delta_to_action = {int(r * env.width + c): a for a, (r, c) in enumerate(zip(dr, dc, strict=True))}

    @staticmethod
    def _sinr_table(env: Any, sinr: Any) -> torch.Tensor:
        """(P, H*W) float32 normalized SINR per pool map (one row when ``sinr`` is given)."""
        if sinr is not None:
            table = torch.tensor(np.asarray(sinr, dtype=np.float32))  # a copy: the map may be read-only
            if table.numel() != env.height * env.width:
                raise ValueError(f"sinr must be an ({env.height}, {env.width}) map, got shape "
                                 f"{tuple(table.shape)}")
            return table.reshape(1, -1).clamp(0.0, 1.0)
        if env.links is None:
            raise ValueError("sinr_weight and blackout_cost need an sinr map or an env with its "
                             "network on")
        return env.links.exposed.reshape(env.links.exposed.shape[0], -1).float().cpu()

    def _priorities(self, state: Any) -> np.ndarray:
        d = state.d.cpu().numpy()  # (B, N) distance to goal now
        start = (state.t == 0).cpu().numpy()  # (B,) rows at the first step of an episode
        num_cells = self.env.height * self.env.width
        fresh = initial_priority(d, num_cells, state.tiebreak.cpu().numpy())
        if self._priority is None or self._priority.shape != d.shape:
            self._priority = fresh
        else:
            self._priority = update_priority(self._priority, d == 0)
            self._priority[start] = fresh[start]
        return self._priority

    def _cost_tables(self, state: Any) -> torch.Tensor:
        """(B, N, H*W) coverage-weighted cost-to-go of every agent's goal, from the env's
        process-wide table store (cached per map, goal and cost map), refreshed for the rows at
        the first step of their episode (and for every row on the first call)."""
        b, n = state.cell.shape
        h, w = self.env.height, self.env.width
        fresh = self._costs is None or tuple(self._costs.shape[:3]) != (b, n, h * w)
        if fresh:
            self._costs = torch.empty((b, n, h * w, 1), dtype=torch.int32,
                                      device=state.paths.device)
        assert self._costs is not None and self._black is not None
        rows = range(b) if fresh else torch.nonzero(state.t.cpu() == 0).flatten().tolist()
        pool, goal = self.env.pool, state.goal.cpu().numpy()
        for k in rows:
            m = int(state.map_id[k])
            if m not in self._step_costs:
                black = self._black[0] if len(self._black) == 1 else self._black[m]
                self._step_costs[m] = StepCosts.of(pool[m].free, black.reshape(h, w),
                                                   self.blackout_cost)
            goals = np.stack([goal[k] // w, goal[k] % w], -1)
            FIELD_STORE.lookup(pool[m], goals, 0, out=self._costs[k], costs=self._step_costs[m])
        return self._costs[..., 0]

    def _stalled(self, state: Any, d: torch.Tensor) -> torch.Tensor:
        """(B, N) bool: agents off their goal with no new closest approach (by ``d``, their
        distance or cost-to-go) for stall_steps."""
        start = state.t == 0
        if self._best is None or self._best.shape != d.shape:
            self._best, self._stall = d.clone(), torch.zeros_like(d)
        assert self._stall is not None
        self._best[start], self._stall[start] = d[start], 0
        closer = (d < self._best) | (d == 0)  # d: (B, N) float
        self._best = torch.minimum(self._best, d)
        self._stall = torch.where(closer, torch.zeros_like(d), self._stall + 1)
        return (self._stall >= self.stall_steps) & (d > 0)

    def _distances(self, state: Any) -> np.ndarray:
        """(B, N, H*W) int16/int32 view of the env's distance tables (the swap technique walks
        along corridors), not copied: converting them cost more than the joint move itself;
        the coverage-weighted ones with a blackout cost."""
        if self._costs is not None and self.blackout_cost:
            return self._costs[..., 0].cpu().numpy()
        return state.paths[..., 0].cpu().numpy()

    def __call__(self, td: Any) -> Any:
        td = self.policy(td)
        state = self.env.state
        b, n = state.cell.shape
        q = td.get(ACTION_VALUE).reshape(b, n, -1).float()  # (B, N, 5)
        targets = torch.stack(
            [bumped_targets(state.cell, torch.full_like(state.cell, a), state.free, self.env.width)
             for a in range(q.shape[-1])], -1)  # (B, N, 5) flat target per action
        key = q
        here = state.d.float()  # (B, N) what the ranking reads as the distance now
        if self.blackout_cost:
            costs = self._cost_tables(state)
            dist = torch.gather(costs, -1, targets).float()  # (B, N, 5) cost-to-go per action
            here = torch.gather(costs, -1, state.cell[..., None]).squeeze(-1).float()
        elif self.distance_prior or self.tie_noise or self.stall_steps:
            dist = torch.gather(state.paths[..., 0], -1, targets).float()  # (B, N, 5)
        if self.distance_prior or self.tie_noise or self._sinr is not None:
            key = torch.softmax(q, -1)  # probabilities: the scale the other terms share
        if self.distance_prior or self.tie_noise:
            # per step of the current cell's cost (1 with plain distances; with coverage-weighted
            # ones, the shield's or the env's, a cheapest step changes the key by -prior too)
            step = (here - dist.amin(-1)).clamp(min=1.0)  # >= 1 off the goal
            change = (dist - here[..., None]) / step[..., None]  # -1, 0, +1 with plain distances
            key = key - self.distance_prior * change
        if self._sinr is not None:
            rows = self._sinr[0].expand(b, -1) if len(self._sinr) == 1 \
                else self._sinr[state.map_id.cpu()]  # (B, H*W)
            cover = torch.gather(rows, -1, targets.cpu().reshape(b, -1)).reshape(b, n, -1)
            key = key + self.sinr_weight * cover.to(key.device)  # a stalled agent ignores it
        if self.stall_steps:
            spread = (q.amax(-1, keepdim=True) - q.amin(-1, keepdim=True)) + 1.0
            by_distance = -dist + (q - q.amin(-1, keepdim=True)) / spread  # ties: Q, in [0, 1)
            key = torch.where(self._stalled(state, here)[..., None], by_distance, key)
        if self.tie_noise:  # fresh each step: deterministic ties let PIBT livelock
            key = key + self.tie_noise * torch.rand(key.shape, generator=self._rng)
        ranking = torch.argsort(key, dim=-1, descending=True, stable=True)  # (B, N, 5)
        ranked = torch.gather(targets, -1, ranking).cpu().numpy()
        cell = state.cell.cpu().numpy()
        goal, table = (state.goal.cpu().numpy(), self._distances(state)) if self.swap else (None, None)
        nxt = cs_pibt_grid(cell, ranked, self._priorities(state), state.free.cpu().numpy(),
                           self.env.width, goal, table, self.swap)
        delta = nxt - cell  # (B, N): 0, -W, +W, -1, +1
        action = np.zeros_like(delta)
        for d, a in self._delta_to_action.items():
            action[delta == d] = a
        shape = td.get(K.ACTION).shape
        td.set(K.ACTION, torch.as_tensor(action, device=td.device).reshape(shape))
        return td


__all__ = ["DISTANCE_PRIOR", "STALL_STEPS", "SWAP", "TIE_NOISE", "CSPIBTShield"]
