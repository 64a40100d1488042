"""PanamaEnv: the batched multi-agent path-finding env (TorchRL EnvBase).

Glue over small pieces, each replaceable: the generator (episodes), the observer (observations
and their spec), the step backend (the transition, backends.py), the reward function (events ->
rewards, reward.py), the network builder (D-Net link tables); this module holds the specs,
resets, stages and the assembly of each step's TensorDict.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Categorical, Composite
from torchrl.envs import EnvBase

from panama import keys
from panama.env.actions import (
    action_indices,
    action_leaf_spec,
    check_encoding,
)
from panama.env.backends import StepBackend, make_backend
from panama.env.config import EnvConfig
from panama.env.conflicts import move_table
from panama.env.episodes import hand_built, merge_partial_reset, start_episodes
from panama.env.fields import FIELD_STORE, StepCosts, table_dtype
from panama.env.generator import InstanceGenerator, make_generator
from panama.env.metrics import episode_spec, episode_values, info_spec, info_values
from panama.env.network import LinkTables, NetworkBuilder, default_builder, link_tables, link_values
from panama.env.observer import Observer
from panama.env.reward import (
    RewardFunction,
    RewardWeights,
    ShapedReward,
    reward_spec,
    terms_spec,
    zero_terms,
)
from panama.env.seeding import resolve_seed
from panama.env.types import EnvState, StepResult
from panama.maps import GridMap
from panama.utils.validate import require_batch_size

# Reset outputs that are functions of the state alone (valid for every env after a reset).
_STATE_OBSERVATIONS = (keys.SPATIAL, keys.VECTOR)
# Changing these changes specs or the observer: build a new env instead.
_FIXED_FIELDS = ("num_agents", "fov_radius", "waypoints", "comm_steps", "comm_range_factor",
                 "cost_to_go", "network", "blackout_cost")
_POOL_FIELDS = ("map", "map_pool_size", "swap_fraction", "uniform_fraction", "scenario", "starts",
                "goals", "wireless")
# leaf names of the output TensorDict, by level
_OBS, _SPATIAL, _VECTOR = (keys.leaf(k) for k in (keys.OBSERVATION, keys.SPATIAL, keys.VECTOR))
_TERMS, _INFO, _REWARD, _ACTION = (keys.leaf(k) for k in (keys.REWARD_TERMS, keys.INFO,
                                                           keys.REWARD, keys.ACTION))


class PanamaEnv(EnvBase):
    """B independent MAPF episodes of N agents on one map family, stepped as one batch.

    Observation (group "agents"; *B = batch_size, V = 2r + 1):
        ("agents", "observation", "spatial") float32 (*B, N, 4, V, V): obstacles (1 off the map),
            other agents, intentions of higher-priority agents, normalized SINR (0 if network off).
        ("agents", "observation", "vector") float32 (*B, N, 3 + 2k): goal offset / max(H, W),
            on-goal flag, offsets of the next k planned cells / max(H, W) (padded with the goal).
        Also ("agents", "reward_terms", name) (*B, N, 1), ("agents", "info", ...) (*B, N) and
        ("episode", ...) (*B, 1) metrics; see docs/env.md.
    Action: ("agents", "action") int64 (*B, N) in {0 stay, 1 up, 2 down, 3 left, 4 right}
        (``Categorical(5)``); with ``action_encoding="one_hot"``, bool (*B, N, 5) one-hot
        vectors (``OneHot(5)``, what ``OneHotCategorical`` policies write).
    Reward: ("agents", "reward") float32 (*B, N, 1), the total of the reward function (default
        :class:`~panama.env.reward.ShapedReward`, the RewardConfig terms).
    Termination: "terminated" (*B, 1) when all agents stand on their goals; "truncated" at
        max_steps; ("agents", "done" | "terminated" | "truncated") (*B, N, 1) broadcast them.

    Example:
        >>> env = PanamaEnv(EnvConfig(map="random-32-32-10", num_agents=8), batch_size=[4])
        >>> td = env.reset()
        >>> td["agents", "action"] = torch.randint(0, 5, (4, 8))
        >>> td = env.step(td)
        >>> td["next", "agents", "reward"].shape  # torch.Size([4, 8, 1])

    Args:
        cfg: the configuration (defaults: ``EnvConfig()``).
        batch_size: () or (B,) (any shape works; it is flattened internally).
        device: where every tensor lives.
        seed: seed of the map pool and of episode sampling (default ``cfg.seed``; when both are
            None, fresh OS entropy, so unseeded copies differ). ``env.seed`` is the seed in
            use; ``set_seed(s)`` and ``reset(seed=s)`` restart the pool and stream of ``s``.
        generator: where episodes come from (default from the config, see generator.py).
        network_builder: ``(grid, seed) -> NetworkView`` (default ``panama.wireless``).
        backend: the step implementation (see backends.py), chosen once: "auto" (compiled on
            CPU, torch elsewhere), "torch" (the reference, any device) or "compiled" (CPU only).
            Both give identical trajectories; "compiled" is faster per step on CPU.
        reward_fn: events + weights -> per-agent reward terms and total (default
            ``ShapedReward()``); the same rewards on every backend.
        action_encoding: "index" (default) or "one_hot": the action spec and what ``step``
            reads; an action of the other encoding raises a ValueError naming the spec.
    """

    def __init__(self, cfg: EnvConfig | None = None, *, batch_size: Sequence[int] = (),
                 device: torch.device | str = "cpu", seed: int | None = None,
                 generator: InstanceGenerator | None = None,
                 network_builder: NetworkBuilder | None = None, backend: str = "auto",
                 reward_fn: RewardFunction | None = None,
                 action_encoding: str = "index") -> None:
        cfg = EnvConfig() if cfg is None else cfg
        batch_size = require_batch_size("PanamaEnv batch_size", batch_size)
        self.action_encoding = check_encoding(action_encoding)
        super().__init__(device=device, batch_size=torch.Size(batch_size))
        self.step_backend: StepBackend = make_backend(backend, self.device)
        self.reward_fn: RewardFunction = ShapedReward() if reward_fn is None else reward_fn
        self.cfg = cfg
        self.num_agents = cfg.num_agents
        self.group_map = {keys.AGENTS: [f"agent_{i}" for i in range(cfg.num_agents)]}
        self._nb = max(1, self.batch_size.numel())
        self._plan_len = max(cfg.waypoints, cfg.comm_steps)
        self._generator = make_generator(cfg) if generator is None else generator
        if self._generator.num_agents != cfg.num_agents:
            raise ValueError(f"generator has {self._generator.num_agents} agents, config "
                             f"{cfg.num_agents}")
        self._network_builder = network_builder
        self._state: EnvState | None = None
        # partial resets skip TorchRL's where-merge (see _reset_proc_data); False = TorchRL's path
        self.fast_partial_reset = True
        self._partial_rows: torch.Tensor | None = None
        self._observer: Observer | None = None
        self._stage_pending = False
        self._seed = resolve_seed(cfg.seed if seed is None else seed)
        self._rng = np.random.default_rng(self._seed)
        FIELD_STORE.max_bytes = max(FIELD_STORE.max_bytes, cfg.field_cache_mb * 2**20)
        self._weights = RewardWeights.from_config(cfg.reward, cfg.network)
        self._load_pool(self._seed)
        self._make_specs()

    # --------------------------------------------------------------------------- properties
    @property
    def pool(self) -> list[GridMap]:
        """The map instances episodes are drawn from."""
        return list(self._pool)

    @property
    def backend(self) -> str:
        """The name of the step backend ("torch" or "compiled")."""
        return self.step_backend.name

    @property
    def seed(self) -> int:
        """The seed of the current pool and episode stream (drawn from entropy when neither
        the config nor the caller gave one): pass it back to replay this env exactly."""
        return self._seed

    @property
    def max_steps(self) -> int:
        return self.cfg.max_steps

    @property
    def state(self) -> EnvState:
        """The internal state (read-only use; see ``set_state`` to write one)."""
        if self._state is None:
            raise RuntimeError("call reset() first")
        return self._state

    @property
    def observer(self) -> Observer:
        assert self._observer is not None
        return self._observer

    @property
    def links(self) -> LinkTables | None:
        """Per-cell link tables of the pool maps (network on), else None."""
        return self._links

    # ------------------------------------------------------------------------------- set-up
    def _load_pool(self, seed: int) -> None:
        cfg = self.cfg
        pool = self._generator.build_pool(seed)
        shapes = {g.shape for g in pool}
        if len(shapes) != 1:
            raise ValueError(f"all pool maps must have one size, got {sorted(shapes)}")
        (h, w), = shapes
        self._pool = pool
        blocked = torch.as_tensor(np.stack([g.blocked for g in pool]))  # (P, H, W) bool
        self._links: LinkTables | None = None
        sinr = torch.zeros(blocked.shape, dtype=torch.float32)
        if cfg.network:
            builder = self._network_builder or default_builder(cfg.wireless)
            self._links = link_tables(pool, seed, builder, self.device)
            sinr = self._links.exposed.cpu()
        if self._observer is None or (self._observer.h, self._observer.w) != (h, w):
            self._observer = Observer(cfg.num_agents, h, w, cfg.fov_radius, cfg.waypoints,
                                      cfg.comm_steps, cfg.comm_range, self.device,
                                      cost_to_go=cfg.cost_to_go)
        self.height, self.width = h, w
        self._static = self.observer.static_layers(blocked, sinr)  # (P, 2, Hp, Wp)
        self._state = None  # a new pool: every env starts a new episode at the next reset
        self._pool_free = (~blocked).reshape(len(pool), h * w).to(self.device)  # (P, H*W)
        self._pool_costs: list[StepCosts] | None = None  # per pool map, with a blackout cost
        if cfg.blackout_cost and self._links is not None:
            dark = self._links.blackout.reshape(len(pool), h, w).cpu().numpy()
            self._pool_costs = [StepCosts.of(g.free, dark[m], cfg.blackout_cost)
                                for m, g in enumerate(pool)]
        moves = move_table(self._pool_free, w).reshape(-1)  # (P*H*W*5,) bumped targets
        self.step_backend.bind(self.observer, moves, self._links)
        self._pool_seed = seed

    def _make_specs(self) -> None:
        bs, n, dev = self.batch_size, self.num_agents, self.device
        lead = (*bs, n)
        net = self.cfg.network
        agents = {_OBS: self.observer.spec(bs),
                  _TERMS: terms_spec(self.reward_fn.term_names, bs, n, dev),
                  _INFO: info_spec(bs, n, net, dev)}
        self.observation_spec = Composite(
            {keys.AGENTS: Composite(agents, shape=lead, device=dev),
             keys.EPISODE: episode_spec(bs, net, dev)},
            shape=bs, device=dev)
        action = action_leaf_spec(self.action_encoding, lead, dev)
        self.action_spec = Composite(
            {keys.AGENTS: Composite({_ACTION: action}, shape=lead, device=dev)},
            shape=bs, device=dev)
        self.reward_spec = reward_spec(bs, n, dev)

        def flags(*shape: int) -> dict[str, Categorical]:
            return {k: Categorical(2, shape=shape, dtype=torch.bool, device=dev)
                    for k in (keys.DONE, keys.TERMINATED, keys.TRUNCATED)}

        self.done_spec = Composite(
            {**flags(*bs, 1), keys.AGENTS: Composite(flags(*lead, 1), shape=lead, device=dev)},
            shape=bs, device=dev)

    def _allocate(self) -> None:
        b, n, hw = self._nb, self.num_agents, self.height * self.width
        self._state = EnvState.empty(b, n, hw, self._plan_len, self.device,
                                     table_dtype(hw, self.cfg.blackout_cost))
        self.observer.allocate(b, self._static)
        self.step_backend.allocate(b)

    def _set_seed(self, seed: int | None) -> None:
        """``seed`` None: the config's seed, or fresh entropy when it has none."""
        seed = resolve_seed(self.cfg.seed if seed is None else seed)
        self._seed = seed
        self._rng = np.random.default_rng(seed)
        if seed != self._pool_seed:
            self._load_pool(seed)
        self._state = None  # every env starts a new episode at the next reset

    # ------------------------------------------------------------------------------- stages
    def set_stage(self, max_steps: int | None = None, **changes: Any) -> EnvConfig:
        """Change knobs that keep the specs, e.g. ``max_steps``, ``map``, ``uniform_fraction``.

        ``max_steps`` may be given positionally, e.g. through a multi-process collector's
        ``map_fn("env.set_stage", list_of_args=[(300,)] * workers)``.

        ``max_steps`` and reward weights apply at once. A change of map/pool/instances takes
        effect at the next reset: the next step truncates every running episode. Fields that
        change specs (num_agents, fov_radius, waypoints, comm_steps, comm_range_factor,
        cost_to_go, network, blackout_cost) raise ValueError: build a new env. Returns the new
        config.
        """
        if max_steps is not None:
            changes["max_steps"] = max_steps
        for name in _FIXED_FIELDS:
            if name in changes and changes[name] != getattr(self.cfg, name):
                raise ValueError(f"{name} changes the specs; build a new PanamaEnv instead")
        new = dataclasses.replace(self.cfg, **changes)
        pool_changed = any(name in changes for name in _POOL_FIELDS)
        self.cfg = new
        self._weights = RewardWeights.from_config(new.reward, new.network)
        if pool_changed:
            self._generator = make_generator(new)
            self._stage_pending = True
        return new

    # --------------------------------------------------------------------------------- reset
    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        seed = kwargs.pop("seed", None)  # reset(seed=s), as in Gymnasium: = set_seed(s); reset()
        if seed is not None:
            self._set_seed(seed)
        if self._stage_pending:
            self._stage_pending = False
            self._load_pool(self._pool_seed)
            self._state = None
        if self._state is None:
            self._allocate()
            rows = torch.arange(self._nb, device=self.device)
        elif tensordict is not None and keys.RESET in tensordict:
            mask = tensordict.get(keys.RESET).reshape(self._nb)
            rows = mask.nonzero().squeeze(-1)
        else:
            rows = torch.arange(self._nb, device=self.device)
        if rows.numel():
            self._new_episodes(rows)
        # consumed by _reset_proc_data right after (a wrapper calling _reset directly never
        # reaches it, and the next _reset clears it)
        self._partial_rows = None
        if (self.fast_partial_reset and 0 < rows.numel() < self._nb
                and len(self.batch_size) == 1 and not self.run_type_checks):
            self._partial_rows = rows
        return self._output(step=None)

    def _reset_proc_data(self, tensordict: TensorDictBase | None,
                         tensordict_reset: TensorDictBase) -> TensorDictBase:
        """Partial resets without TorchRL's ``where`` over every leaf of the batch (see
        ``episodes.merge_partial_reset``)."""
        rows, self._partial_rows = self._partial_rows, None
        if rows is None or tensordict is None:
            return super()._reset_proc_data(tensordict, tensordict_reset)
        return merge_partial_reset(tensordict, tensordict_reset, rows, _STATE_OBSERVATIONS)

    def _new_episodes(self, rows: torch.Tensor) -> None:
        tasks = [self._generator.sample(self._rng, self._pool) for _ in range(rows.numel())]
        tiebreak = np.stack([self._rng.permutation(self.num_agents) for _ in tasks])
        start_episodes(self.state, self.observer, rows, self._pool, self._pool_free,
                       np.array([t.map_index for t in tasks]), np.stack([t.starts for t in tasks]),
                       np.stack([t.goals for t in tasks]), tiebreak, self._pool_costs)

    def set_state(self, starts: np.ndarray, goals: np.ndarray, tiebreak: np.ndarray | None = None,
                  env_ids: Sequence[int] | None = None, map_index: int = 0) -> TensorDictBase:
        """Start hand-built episodes (for tests and scripted evaluation).

        Args:
            starts, goals: (N, 2) or (R, N, 2) int (row, col) cells on pool map ``map_index``.
            tiebreak: (N,) or (R, N) tie-break permutation (default 0..N-1: lower id wins ties).
            env_ids: the env rows to set (default all).
            map_index: which pool map.

        Returns:
            The observation TensorDict, as ``reset()`` returns it.
        """
        if self._state is None:
            self.reset()
        ids = list(range(self._nb)) if env_ids is None else [int(i) for i in env_ids]
        if not 0 <= map_index < len(self._pool):  # a negative index would reach another map
            raise ValueError(f"set_state: map_index must be in 0..{len(self._pool) - 1} (the "
                             f"pool's maps), got {map_index}")
        if bad := [i for i in ids if not 0 <= i < self._nb]:
            raise ValueError(f"set_state: env_ids must be in 0..{self._nb - 1}, got {bad}")
        if len(set(ids)) != len(ids):
            raise ValueError(f"set_state: env_ids must be distinct, got {ids}")
        r = len(ids)
        st, gl, tb = hand_built(self._pool[map_index], starts, goals, tiebreak, r, self.num_agents)
        rows = torch.as_tensor(ids, dtype=torch.int64, device=self.device)
        start_episodes(self.state, self.observer, rows, self._pool, self._pool_free,
                       np.full(r, map_index), st, gl, tb, self._pool_costs)
        return self._output(step=None)

    # ---------------------------------------------------------------------------------- step
    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        s = self.state
        action = action_indices(tensordict.get(keys.ACTION), self.action_encoding, self._nb,
                                self.num_agents, tuple(self.batch_size))
        result = self.step_backend.step(s, action, self.reward_fn, self._weights)
        if result.link is not None:
            sinr_db, blackout = result.link.sinr_db, result.link.blackout  # (B, N)
            s.sinr_sum = s.sinr_sum + sinr_db.sum(-1, dtype=torch.float64)
            s.sinr_min = torch.minimum(s.sinr_min, sinr_db.amin(-1))
            s.blackout_steps = s.blackout_steps + blackout.sum(-1)
        return self._output(step=result)

    def _step_proc_data(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        """Skip TorchRL's generic completion of missing done keys and reward reshapes: _output
        writes every done, terminated, truncated and reward key at its spec shape, and the
        generic pass costs ~0.1 ms per step (a tenth of a small batch's step). Type checks still
        run when ``run_type_checks`` is on."""
        if self.run_type_checks:
            return super()._step_proc_data(next_tensordict)
        return next_tensordict

    # -------------------------------------------------------------------------------- output
    def _output(self, step: StepResult | None) -> TensorDictBase:
        """The TensorDict of the current state: a reset's (``step`` None) or a step's."""
        s, b, n, dev = self.state, self._nb, self.num_agents, self.device
        bs, lead = self.batch_size, torch.Size((*self.batch_size, n))
        new = TensorDict._new_unsafe

        def sh(x: torch.Tensor) -> torch.Tensor:  # (B, ...) -> (*batch_size, ...)
            return x if len(bs) == 1 else x.view(*bs, *x.shape[1:])

        spatial = self.observer.spatial(s.cell, s.plan, s.rank,
                                        s.paths[..., 0] if self.cfg.cost_to_go else None)
        vector = self.step_backend.vector(s)
        if step is None:
            terms = zero_terms(self.reward_fn.term_names, b, n, dev)
            blocked = conflict = torch.zeros(b, n, dtype=torch.bool, device=dev)
            terminated = torch.zeros(b, 1, dtype=torch.bool, device=dev)
            truncated = terminated.clone()
            link = link_values(self._links, s.map_id, s.cell)
        else:
            terms, total, link = step.terms, step.total, step.link
            blocked, conflict = step.events.blocked, step.events.path_conflict
            terminated = s.on_goal.all(-1, keepdim=True)  # (B, 1)
            truncated = (s.t.unsqueeze(-1) >= self.cfg.max_steps) & ~terminated
            if self._stage_pending:
                truncated = ~terminated
        done = terminated | truncated
        info = {k: sh(v) for k, v in info_values(s, blocked, conflict, link).items()}
        flags = torch.stack([done, terminated, truncated]).unsqueeze(2).expand(3, b, n, 1)
        # one real copy for the three per-agent flags (an expanded view breaks in-place writes)
        flags = flags.reshape(3, *lead, 1).contiguous()
        agents = {
            _OBS: new({_SPATIAL: sh(spatial), _VECTOR: sh(vector)}, batch_size=lead, device=dev),
            _TERMS: new({k: v.view(*lead, 1) for k, v in terms.items()}, batch_size=lead,
                        device=dev),
            _INFO: new(info, batch_size=lead, device=dev),
            keys.DONE: flags[0], keys.TERMINATED: flags[1], keys.TRUNCATED: flags[2],
        }
        if step is not None:
            agents[_REWARD] = total.view(*lead, 1)
        episode = {k: v.view(*bs, 1) for k, v in episode_values(s, self.cfg.network).items()}
        return new(
            {keys.AGENTS: new(agents, batch_size=lead, device=dev),
             keys.EPISODE: new(episode, batch_size=bs, device=dev),
             keys.DONE: sh(done), keys.TERMINATED: sh(terminated), keys.TRUNCATED: sh(truncated)},
            batch_size=bs, device=dev)

    # -------------------------------------------------------------------------------- render
    def render(self, env_index: int = 0, scale: int = 8) -> np.ndarray:
        """RGB uint8 frame (H·scale, W·scale, 3) of one env: map, goals, agents, intentions and,
        with the network on, the SINR map under them."""
        from panama.env.viewer import render_frame

        s = self.state
        m = int(s.map_id[env_index])
        sinr = None if self._links is None else self._links.exposed[m].cpu().numpy()
        return render_frame(self._pool[m].blocked, s.cell[env_index].cpu().numpy(),
                            s.goal[env_index].cpu().numpy(),
                            s.plan[env_index, :, : self.cfg.comm_steps].cpu().numpy(),
                            sinr=sinr, scale=scale)


__all__ = ["PanamaEnv"]
