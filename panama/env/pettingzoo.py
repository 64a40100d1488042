"""PettingZoo adapter: one episode as a ``ParallelEnv`` (needs the ``pettingzoo`` extra).

As PettingZoo environments do, the module offers a ``parallel_env(**config)`` factory::

    from panama.env.pettingzoo import parallel_env
    env = parallel_env(num_agents=4, max_steps=50)       # EnvConfig fields as keywords
    observations, infos = env.reset(seed=0)
    actions = {agent: env.action_space(agent).sample() for agent in env.agents}
    observations, rewards, terminations, truncations, infos = env.step(actions)

Agents are ``"agent_0" ... "agent_{N-1}"`` (the TorchRL env's ``group_map``). Each observes a dict
``{"spatial": (C, V, V), "vector": (3 + 2k,)}`` and acts in ``Discrete(5)``. Robots stay in the
episode after they reach their goals (they may have to step aside), so every agent terminates
together when all stand on their goals, or truncates together at ``max_steps``; ``agents`` is
then empty. An agent missing from ``actions`` stays. ``infos[agent]`` is a flat dict of numpy
scalars: its per-agent info (``priority``, ``on_goal``, ...), its reward terms as
``reward_<term>`` and the episode metrics as ``episode_<metric>``.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv
from tensordict import TensorDictBase

from panama import keys
from panama.env.actions import NUM_ACTIONS, index_actions
from panama.env.config import EnvConfig
from panama.env.env import PanamaEnv

_SPATIAL, _VECTOR = keys.leaf(keys.SPATIAL), keys.leaf(keys.VECTOR)


class PanamaParallelEnv(ParallelEnv):
    """A single (unbatched) :class:`PanamaEnv` behind PettingZoo's parallel API.

    Args:
        cfg: the env config; keyword overrides of its fields are applied on top.
        render_mode: None or "rgb_array".
        device: torch device of the underlying env.
    """

    metadata: ClassVar[dict[str, Any]] = {"name": "panama_v0", "render_modes": ["rgb_array"],
                                          "render_fps": 8, "is_parallelizable": True}

    def __init__(self, cfg: EnvConfig | None = None, render_mode: str | None = None,
                 device: str = "cpu", **overrides: Any) -> None:
        cfg = EnvConfig(**overrides) if cfg is None else dataclasses.replace(cfg, **overrides)
        self.env = PanamaEnv(cfg, batch_size=(), device=device)
        self.render_mode = render_mode
        self.possible_agents: list[str] = list(self.env.group_map[keys.AGENTS])
        self.agents: list[str] = []
        shape = cfg.observation_shape
        # one space object per agent (PettingZoo seeds each agent's space on its own)
        self._observation_spaces = {a: spaces.Dict({
            _SPATIAL: spaces.Box(0.0, 1.0, shape=shape.spatial, dtype=np.float32),
            _VECTOR: spaces.Box(-1.0, 1.0, shape=(shape.vector,), dtype=np.float32),
        }) for a in self.possible_agents}
        self._action_spaces = {a: spaces.Discrete(NUM_ACTIONS) for a in self.possible_agents}
        self._td: TensorDictBase | None = None

    def observation_space(self, agent: str) -> spaces.Space:
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        return self._action_spaces[agent]

    def _observations(self, td: TensorDictBase) -> dict[str, dict[str, np.ndarray]]:
        spatial, vector = td[keys.SPATIAL].cpu().numpy(), td[keys.VECTOR].cpu().numpy()
        return {a: {_SPATIAL: spatial[i], _VECTOR: vector[i]}
                for i, a in enumerate(self.possible_agents)}

    def _infos(self, td: TensorDictBase) -> dict[str, dict[str, Any]]:
        """Flat dicts of numpy scalars (what TorchRL's PettingZooWrapper turns into specs)."""
        per_agent = {k: v.cpu().numpy() for k, v in td[keys.INFO].items()}
        per_agent.update({f"reward_{k}": v.squeeze(-1).cpu().numpy()
                          for k, v in td[keys.REWARD_TERMS].items()})
        episode = {f"episode_{k}": v.reshape(()).cpu().numpy() for k, v in td[keys.EPISODE].items()}
        return {a: {**{k: v[i] for k, v in per_agent.items()}, **episode}
                for i, a in enumerate(self.possible_agents)}

    def reset(self, seed: int | None = None, options: dict | None = None
              ) -> tuple[dict[str, Any], dict[str, dict]]:
        """Start an episode; ``seed`` replays exactly, None continues the env's stream (an
        unseeded env starts from fresh entropy)."""
        self._td = self.env.reset() if seed is None else self.env.reset(seed=seed)
        self.agents = list(self.possible_agents)
        return self._observations(self._td), self._infos(self._td)

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        if self._td is None or not self.agents:
            raise RuntimeError("call reset() first (the episode has ended)")
        unknown = sorted(set(actions) - set(self.possible_agents), key=str)
        if unknown:
            raise ValueError(f"actions for unknown agents {unknown}; the agents are "
                             f"{self.possible_agents[0]} ... {self.possible_agents[-1]}")
        values = [actions.get(agent, 0) for agent in self.possible_agents]  # 0 = stay
        td = self._td.clone(recurse=False)
        td[keys.ACTION] = index_actions(values, self.possible_agents, self.env.device)
        nxt = self.env.step(td)[keys.NEXT]
        self._td = nxt
        reward = nxt[keys.REWARD].squeeze(-1).cpu().numpy()
        terminated, truncated = bool(nxt[keys.TERMINATED].item()), bool(nxt[keys.TRUNCATED].item())
        names = self.possible_agents
        result = (self._observations(nxt), {a: float(reward[i]) for i, a in enumerate(names)},
                  dict.fromkeys(names, terminated), dict.fromkeys(names, truncated),
                  self._infos(nxt))
        if terminated or truncated:
            self.agents = []
        return result

    def render(self) -> np.ndarray | None:
        if self.render_mode == "rgb_array" and self._td is not None:
            return self.env.render()
        return None

    def close(self) -> None:
        self._td = None


def parallel_env(**config: Any) -> PanamaParallelEnv:
    """A :class:`PanamaParallelEnv`: ``cfg``, ``render_mode``, ``device`` and any
    :class:`EnvConfig` field as keywords (PettingZoo's factory convention)."""
    return PanamaParallelEnv(**config)


def parallel_env_fn(**config: Any) -> functools.partial[PanamaParallelEnv]:
    """A picklable zero-argument factory (for ``parallel_seed_test`` or worker processes)."""
    return functools.partial(parallel_env, **config)


__all__ = ["PanamaParallelEnv", "parallel_env", "parallel_env_fn"]
