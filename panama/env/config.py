"""Typed configuration of the environment and its rewards (defaults from docs/env.md).

Plain (not frozen) dataclasses so Hydra/OmegaConf can merge overrides into them; the env never
writes into them (``PanamaEnv.set_stage`` builds a new config with ``dataclasses.replace``).
Lists rather than tuples for the same reason. ``__post_init__`` raises ValueError naming the field.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from panama.keys import ObservationShape, observation_shape
from panama.utils.validate import require_bool, require_int, require_number, require_range


@dataclass
class RewardConfig:
    """Per-agent reward weights (docs/env.md table); each term is reported separately.

    Attributes:
        goal: paid once, on the first arrival at the agent's goal in an episode.
        time: paid by every agent every step.
        collision: paid when the agent's move was blocked (obstacle, map edge or conflict).
        pbrs_beta: potential scale β, Φ(s) = −β·d(s, goal); the term is γ·Φ(s') − Φ(s).
        gamma: discount γ of the shaping term (match the learner's γ).
        path_conflict: paid when the agent ends on a cell of a higher-priority agent's
            communicated path (the cells marked in its own intentions channel).
        network: times (1 − normalized SINR at the agent's new cell); only with the network on.
        network_on_goal: whether an agent resting on its goal pays the network term too. The
            design pays it everywhere; then an agent whose goal lies in a weak cell gains by
            leaving the goal for a stronger neighbour once the goal bonus is paid, and the
            episode (all agents on their goals at once) stops ending (docs/training.md).
    """

    goal: float = 2.0
    time: float = -0.01
    collision: float = -1.0
    pbrs_beta: float = 0.23
    gamma: float = 0.99
    path_conflict: float = -1.0
    network: float = -0.4
    network_on_goal: bool = True

    def __post_init__(self) -> None:
        for name in ("goal", "time", "collision", "pbrs_beta", "gamma", "path_conflict",
                     "network"):
            require_number(f"RewardConfig.{name}", getattr(self, name))
        require_range("RewardConfig.gamma", self.gamma, 0.0, 1.0, "(]")
        require_number("RewardConfig.pbrs_beta", self.pbrs_beta, nonneg=True)
        require_bool("RewardConfig.network_on_goal", self.network_on_goal)


@dataclass
class EnvConfig:
    """Everything that defines one PANAMA environment.

    Attributes:
        map: a map family name (``"random-32-32-10"``, ``"room-32-32-4"``,
            ``"warehouse-10-20-10-2-1"``, ...; fresh seeded instances) or a MovingAI ``.map`` path.
        num_agents: N, fixed per env instance (a new N needs a new env).
        max_steps: episode time limit (truncation).
        fov_radius: r; the spatial observation is (2r+1)×(2r+1).
        waypoints: k planned cells in the vector observation.
        comm_steps: m planned cells each agent broadcasts as its intention.
        cost_to_go: add a fifth spatial channel (beyond the paper): every visible cell's
            distance to the agent's own goal against the agent's,
            ``0.5 + 0.5 * clip((d_agent - d_cell) / r, -1, 1)``, 0 on obstacles, off the map
            and where the goal cannot be reached. The waypoints give one shortest path; this
            gives every way round, which is what stepping aside or a detour needs. A policy
            is trained for one setting (a changed observation is a new policy version).
        comm_range_factor: intentions are heard within Chebyshev range
            ``floor(comm_range_factor * fov_radius)``.
        swap_fraction: share of agent pairs (2k, 2k+1) generated as swapped (head-on) pairs in
            the episodes that plant pairs (all but the ``uniform_fraction`` share).
        uniform_fraction: share of episodes drawn MovingAI-style instead: N distinct starts and
            N distinct goals uniformly at random in the largest component, no planted pairs, so
            start-goal distances follow the map's own spread (as in MovingAI's random
            scenarios and the curriculum's held-out evaluation). Drawn per episode from the
            env's seeded RNG. Default 0 keeps the design's episodes (every pair planted with
            the default ``swap_fraction``); a policy trained only on those fails on uniform
            instances, so training for them wants a share here (e.g. 0.5).
        map_pool_size: generated map instances kept per env (fields and SINR maps are cached per
            instance); a ``.map`` path or a scenario uses its single map. Every env draws its
            own pool from its seed: a training run sees ``num_workers`` pools per stage (and per
            collector restart), i.e. 16 obstacle layouts with the default 8 and 2 workers.
            Raise it (e.g. 64) for more layouts; the cost is building the pool (about 8 ms per
            32x32 map on one core, at construction and at each ``set_seed`` with a new seed), a
            small per-map move table, and the SINR map of each pool map with the network on.
            Seed-free families (``empty``, ``warehouse``) and ``.map`` paths have one layout.
        scenario: a MovingAI ``.scen`` path; the first ``num_agents`` agents are used every
            episode (their map is ``map`` if it is a ``.map`` path, else found beside the file).
        starts / goals: explicit (row, col) starts and goals, used every episode (on the first
            pool map); both or neither.
        network: turn D-Net on (SINR channel, network reward, link metrics).
        blackout_cost: with the network on (beyond the paper; 0 = shortest paths): every step
            an agent holds a blackout cell costs ``1 + blackout_cost`` in the env's distances
            (``panama.planning.coverage``), so the planned path, i.e. the waypoints in the
            observation, the intentions others see, the priorities and the shaping potential,
            detours around blackout zones where that costs fewer steps than it saves blackout
            steps, times the cost. A policy trained with it follows such waypoints; the value
            at deployment is the blackout / makespan knob.
        wireless: D-Net parameters (a ``WirelessConfig`` or a dict of its fields); ``None`` =
            ``panama.wireless.WirelessConfig()`` with the map family's default deployment.
        reward: reward weights.
        seed: default seed of the map pool and the episode stream; ``None`` (the default)
            draws fresh OS entropy per env, so unseeded copies (TorchRL workers, Gymnasium
            vector envs) play different episodes; an int reproduces exactly. ``env.set_seed``
            and ``PanamaEnv(seed=...)`` override it, and ``env.seed`` tells the seed in use.
        field_cache_mb: bound of the process-wide cache of distance fields and successor tables.
    """

    map: str = "random-32-32-10"
    num_agents: int = 8
    max_steps: int = 200
    fov_radius: int = 7
    waypoints: int = 5
    comm_steps: int = 5
    comm_range_factor: float = 2.0
    cost_to_go: bool = False
    swap_fraction: float = 1.0
    uniform_fraction: float = 0.0
    map_pool_size: int = 8
    scenario: str | None = None
    starts: list[list[int]] | None = None
    goals: list[list[int]] | None = None
    network: bool = False
    blackout_cost: int = 0
    # a panama.wireless.WirelessConfig or a dict of its fields; typed Any so that Hydra/OmegaConf
    # need not import D-Net (it is imported lazily, only when the network is on)
    wireless: Any = None
    reward: RewardConfig = field(default_factory=RewardConfig)
    seed: int | None = None
    field_cache_mb: int = 512

    def __post_init__(self) -> None:
        owner = "EnvConfig"
        if not isinstance(self.map, str) or not self.map:
            raise ValueError(f"{owner}.map must be a family name or a .map path, got {self.map!r}")
        for name, lo in (("num_agents", 1), ("max_steps", 1), ("fov_radius", 1),
                         ("waypoints", 1), ("comm_steps", 1), ("map_pool_size", 1),
                         ("field_cache_mb", 1)):
            require_int(f"{owner}.{name}", getattr(self, name), lo)
        if self.seed is not None:
            require_int(f"{owner}.seed", self.seed, 0)
        require_number(f"{owner}.comm_range_factor", self.comm_range_factor, nonneg=True)
        require_range(f"{owner}.swap_fraction", self.swap_fraction, 0.0, 1.0)
        require_range(f"{owner}.uniform_fraction", self.uniform_fraction, 0.0, 1.0)
        require_bool(f"{owner}.network", self.network)
        require_int(f"{owner}.blackout_cost", self.blackout_cost, 0)
        if self.blackout_cost and not self.network:
            raise ValueError(f"{owner}.blackout_cost needs the network on (network=true): the "
                             f"blackout cells come from D-Net's map, got blackout_cost="
                             f"{self.blackout_cost} with network=false")
        if isinstance(self.reward, Mapping):
            self.reward = RewardConfig(**self.reward)
        if not isinstance(self.reward, RewardConfig):
            raise ValueError(f"{owner}.reward must be a RewardConfig, got {type(self.reward)}")
        if isinstance(self.wireless, Mapping):
            from panama.wireless.config import WirelessConfig

            self.wireless = WirelessConfig(**self.wireless)
        elif self.wireless is not None and not hasattr(self.wireless, "cache_key"):
            raise ValueError(f"{owner}.wireless must be a WirelessConfig, a dict or None, got "
                             f"{type(self.wireless)}")
        if (self.starts is None) != (self.goals is None):
            raise ValueError(f"{owner}.starts and {owner}.goals must be given together")
        if self.starts is not None:
            if self.scenario is not None:
                raise ValueError(f"{owner}: give either scenario or starts/goals, not both")
            for name in ("starts", "goals"):
                cells = getattr(self, name)
                if len(cells) != self.num_agents or any(len(c) != 2 for c in cells):
                    raise ValueError(
                        f"{owner}.{name} must list num_agents={self.num_agents} (row, col) pairs"
                    )

    @property
    def observation_shape(self) -> ObservationShape:
        """Per-agent observation sizes: (C, V, V) spatial, 3 + 2k vector (``panama.keys``)."""
        return observation_shape(self.fov_radius, self.waypoints, self.cost_to_go)

    @property
    def view_size(self) -> int:
        """V = 2r + 1, the side of the spatial observation."""
        return self.observation_shape.view_size

    @property
    def vector_size(self) -> int:
        """3 + 2k: goal offset, reached flag, k planned offsets."""
        return self.observation_shape.vector

    @property
    def comm_range(self) -> int:
        """Chebyshev range within which intentions are heard."""
        return math.floor(self.comm_range_factor * self.fov_radius + 1e-9)


__all__ = ["EnvConfig", "RewardConfig"]
