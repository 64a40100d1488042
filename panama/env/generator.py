"""Where episodes come from: a pool of maps per env and a sampler of starts and goals.

Three generators (jumanji style, passed to ``PanamaEnv(generator=...)`` or chosen from the config
by :func:`make_generator`):
- :class:`RandomInstances`: seeded instances of a map family (or one ``.map`` file), fresh
  starts/goals each episode: MovingAI-style uniform ones (``uniform_fraction`` of episodes) or
  with swapped pairs (``swap_fraction``);
- :class:`ScenarioInstances`: the first N agents of a MovingAI ``.scen``, every episode;
- :class:`FixedInstances`: explicit starts and goals on a given map, every episode.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from panama.env.config import EnvConfig
from panama.maps import (
    GridMap,
    find_map_for,
    first_duplicate,
    load_scenario,
    make_map,
    sample_instance,
)


@dataclass(frozen=True)
class Task:
    """One episode's instance: which pool map, and (N, 2) int64 (row, col) starts and goals.

    ``uniform`` marks a MovingAI-style episode (no planted pairs), so a test or a metric can
    tell the two kinds apart without guessing from the cells.
    """

    map_index: int
    starts: np.ndarray
    goals: np.ndarray
    uniform: bool = False


def pool_map_seeds(seed: int, pool_size: int) -> list[int]:
    """Generator seeds of the ``pool_size`` maps an env seeded ``seed`` builds (a pure function
    of the two, so the trainer can keep training pools off the evaluation maps without building
    any map)."""
    return [int(s) for s in np.random.SeedSequence(seed).generate_state(pool_size)]


def _is_path(name: str) -> bool:
    return name.endswith(".map") or Path(name).is_file()


def _check_task(grid: GridMap, starts: np.ndarray, goals: np.ndarray, n: int) -> None:
    for label, cells in (("starts", starts), ("goals", goals)):
        if cells.shape != (n, 2):
            raise ValueError(f"{label} must have shape ({n}, 2), got {cells.shape}")
        if not grid.is_free(cells).all():
            agent = int(np.flatnonzero(~grid.is_free(cells))[0])
            raise ValueError(f"{label}[{agent}] = {cells[agent].tolist()} (agent {agent}) is not "
                             f"a free cell of {grid.name}")
        if (pair := first_duplicate(cells)) is not None:
            i, j = pair
            raise ValueError(f"{label} must be distinct cells: agents {i} and {j} both have "
                             f"{cells[j].tolist()}")


class InstanceGenerator:
    """Base class: a pool of maps for a seed, and one task per episode."""

    def __init__(self, num_agents: int) -> None:
        self.num_agents = num_agents

    def build_pool(self, seed: int) -> list[GridMap]:
        raise NotImplementedError

    def sample(self, rng: np.random.Generator, pool: list[GridMap]) -> Task:
        raise NotImplementedError


class RandomInstances(InstanceGenerator):
    """Seeded map instances of a family; random starts/goals per episode.

    Args:
        map_name: family name or ``.map`` path (a path gives a pool of one map).
        num_agents: N.
        pool_size: number of map instances, generated from ``seed``.
        swap_fraction: share of swapped pairs in the episodes that plant them.
        uniform_fraction: share of MovingAI-style episodes (``swap_fraction=0``).
    """

    def __init__(self, map_name: str, num_agents: int, pool_size: int = 8,
                 swap_fraction: float = 1.0, uniform_fraction: float = 0.0) -> None:
        super().__init__(num_agents)
        self.map_name, self.pool_size, self.swap_fraction = map_name, pool_size, swap_fraction
        self.uniform_fraction = uniform_fraction

    def build_pool(self, seed: int) -> list[GridMap]:
        if _is_path(self.map_name):
            return [make_map(self.map_name)]
        return [make_map(self.map_name, seed=s) for s in pool_map_seeds(seed, self.pool_size)]

    def sample(self, rng: np.random.Generator, pool: list[GridMap]) -> Task:
        i = int(rng.integers(len(pool)))
        uniform = self._draw_uniform(rng)
        swap = 0.0 if uniform else self.swap_fraction
        starts, goals = sample_instance(pool[i], self.num_agents, rng, swap)
        return Task(i, starts, goals, uniform)

    def _draw_uniform(self, rng: np.random.Generator) -> bool:
        # Fractions 0 and 1 draw nothing: with 0 the episodes are exactly those of a generator
        # without the option (same RNG stream), with 1 exactly sample_instance(swap_fraction=0).
        if self.uniform_fraction <= 0.0:
            return False
        if self.uniform_fraction >= 1.0:
            return True
        return bool(rng.random() < self.uniform_fraction)


class ScenarioInstances(InstanceGenerator):
    """The first N agents of a MovingAI scenario, every episode.

    Args:
        scenario: ``.scen`` path.
        num_agents: N (the first N lines).
        map_path: the ``.map`` file; found beside the scenario when None.
    """

    def __init__(self, scenario: str | Path, num_agents: int,
                 map_path: str | Path | None = None) -> None:
        super().__init__(num_agents)
        self.scen = load_scenario(scenario).first(num_agents)
        if map_path is None:
            map_path = find_map_for(scenario, self.scen)
            if map_path is None:
                raise ValueError(f"cannot find {self.scen.map_name} for {scenario}; "
                                 f"set EnvConfig.map to its .map path")
        self.scen.check_map_file(map_path, "EnvConfig.map")
        self.grid = make_map(str(map_path))
        self.scen.check_against(self.grid)

    def build_pool(self, seed: int) -> list[GridMap]:
        return [self.grid]

    def sample(self, rng: np.random.Generator, pool: list[GridMap]) -> Task:
        return Task(0, self.scen.starts.copy(), self.scen.goals.copy())


class FixedInstances(InstanceGenerator):
    """Explicit starts and goals on one map, every episode.

    Args:
        grid: a GridMap, or a family name / ``.map`` path (built with the pool seed).
        starts, goals: (N, 2) int (row, col).
    """

    def __init__(self, grid: GridMap | str, starts: np.ndarray, goals: np.ndarray) -> None:
        starts = np.asarray(starts, dtype=np.int64).reshape(-1, 2)
        goals = np.asarray(goals, dtype=np.int64).reshape(-1, 2)
        super().__init__(len(starts))
        self.grid, self.starts, self.goals = grid, starts, goals
        if isinstance(grid, GridMap):
            _check_task(grid, starts, goals, self.num_agents)

    def build_pool(self, seed: int) -> list[GridMap]:
        grid = self.grid if isinstance(self.grid, GridMap) else make_map(self.grid, seed=seed)
        _check_task(grid, self.starts, self.goals, self.num_agents)
        return [grid]

    def sample(self, rng: np.random.Generator, pool: list[GridMap]) -> Task:
        return Task(0, self.starts.copy(), self.goals.copy())


def make_generator(cfg: EnvConfig) -> InstanceGenerator:
    """The generator the config asks for (scenario, explicit starts/goals, or random)."""
    if cfg.scenario is not None:
        return ScenarioInstances(cfg.scenario, cfg.num_agents,
                                 cfg.map if _is_path(cfg.map) else None)
    if cfg.starts is not None:
        return FixedInstances(cfg.map, np.asarray(cfg.starts), np.asarray(cfg.goals))
    return RandomInstances(cfg.map, cfg.num_agents, cfg.map_pool_size, cfg.swap_fraction,
                           cfg.uniform_fraction)


__all__ = ["FixedInstances", "InstanceGenerator", "RandomInstances", "ScenarioInstances", "Task",
           "make_generator", "pool_map_seeds"]
