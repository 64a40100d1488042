"""Where the labels come from: instance families at the densities the policy will run at.

A source is a generated map family (any ``panama.maps`` registry name), a number of agents, a
horizon and a number of expert episodes per round. The env settings that shape the observation
(view, waypoints, intentions) come from the policy being trained, so every source gives it
observations of the same size. Starts and goals are drawn MovingAI-style by default
(``uniform_fraction`` 1: N distinct starts and goals at random, as in the field's benchmarks);
a share of planted head-on pairs can be asked for per source.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from panama.env import EnvConfig
from panama.utils.validate import require_int, require_range


@dataclass
class SourceConfig:
    """One instance family of the imitation data (``imitation.sources`` entries).

    Attributes:
        map: a generated map family (``random-20-20-20``, ``maze-20-20-2``, ``city-64-64``...).
        num_agents: agents per instance.
        max_steps: the horizon (the field's: 128 on small maps, 256 on 64x64 crops); expert
            plans longer than it are not labels (the policy would fail there anyway).
        episodes: expert episodes from fresh resets in the first round.
        aggregate_episodes: expert episodes per later round that start where the current
            policy leaves an instance (0: this source gets none).
        uniform_fraction: share of MovingAI-style episodes (the rest plant head-on pairs).
    """

    map: str
    num_agents: int
    max_steps: int = 128
    episodes: int = 256
    aggregate_episodes: int = 64
    uniform_fraction: float = 1.0

    def __post_init__(self) -> None:
        require_int("imitation.sources[].num_agents", self.num_agents, 1)
        require_int("imitation.sources[].max_steps", self.max_steps, 1)
        require_int("imitation.sources[].episodes", self.episodes, 1)
        require_int("imitation.sources[].aggregate_episodes", self.aggregate_episodes, 0)
        require_range("imitation.sources[].uniform_fraction", self.uniform_fraction, 0.0, 1.0)

    @property
    def name(self) -> str:
        return f"{self.map}-n{self.num_agents}"

    def env_config(self, base: EnvConfig, seed: int) -> EnvConfig:
        """``base`` (the policy's observation settings) on this family, N and horizon."""
        return dataclasses.replace(
            base, map=self.map, num_agents=self.num_agents, max_steps=self.max_steps,
            uniform_fraction=self.uniform_fraction, scenario=None, starts=None, goals=None,
            seed=seed,
        )


__all__ = ["SourceConfig"]
