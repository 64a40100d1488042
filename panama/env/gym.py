"""Gymnasium adapter: one episode, dict observations, MultiDiscrete actions.

Importing this module registers ``"panama/Panama-v0"``; Gymnasium's ``"module:id"`` form imports
it for you, so no prior import is needed::

    import gymnasium as gym
    env = gym.make("panama.env.gym:panama/Panama-v0", cfg=EnvConfig(num_agents=4))
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

The scalar reward is the sum over agents; per-agent rewards, reward terms, the agents' info and
episode metrics are numpy arrays in ``info``. Seeding follows Gymnasium: ``reset(seed=s)``
replays exactly, ``reset()`` continues the stream, and an env made without a seed (in the config
or at reset) starts from fresh entropy, so the sub-envs of ``gym.make_vec`` differ.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium
import numpy as np
from gymnasium import spaces
from tensordict import TensorDictBase

from panama import keys
from panama.env.actions import index_actions
from panama.env.config import EnvConfig
from panama.env.env import PanamaEnv

ENV_ID = "panama/Panama-v0"
_SPATIAL, _VECTOR = keys.leaf(keys.SPATIAL), keys.leaf(keys.VECTOR)  # the observation dict's keys


def _numpy(td: TensorDictBase) -> dict[str, Any]:
    return {k: v.cpu().numpy() for k, v in td.items()}


class PanamaGymEnv(gymnasium.Env):
    """A single (unbatched) :class:`PanamaEnv` behind the Gymnasium API.

    Args:
        cfg: the env config; keyword overrides of its fields are applied on top.
        render_mode: None or "rgb_array".
        device: torch device of the underlying env.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 8}

    def __init__(self, cfg: EnvConfig | None = None, render_mode: str | None = None,
                 device: str = "cpu", **overrides: Any) -> None:
        cfg = EnvConfig(**overrides) if cfg is None else (
            EnvConfig(**{**cfg.__dict__, **overrides}) if overrides else cfg)
        self.env = PanamaEnv(cfg, batch_size=(), device=device)
        self.render_mode = render_mode
        n, shape = cfg.num_agents, cfg.observation_shape
        self.observation_space = spaces.Dict({
            _SPATIAL: spaces.Box(0.0, 1.0, shape=(n, *shape.spatial), dtype=np.float32),
            _VECTOR: spaces.Box(-1.0, 1.0, shape=(n, shape.vector), dtype=np.float32),
        })
        self.action_space = spaces.MultiDiscrete(np.full(n, 5, dtype=np.int64))
        self._td: TensorDictBase | None = None

    def _obs(self, td: TensorDictBase) -> dict[str, np.ndarray]:
        return {_SPATIAL: td[keys.SPATIAL].cpu().numpy(), _VECTOR: td[keys.VECTOR].cpu().numpy()}

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[dict[str, np.ndarray], dict]:
        super().reset(seed=seed)
        self._td = self.env.reset() if seed is None else self.env.reset(seed=seed)
        info = {"episode": _numpy(self._td[keys.EPISODE]), "agents": _numpy(self._td[keys.INFO])}
        return self._obs(self._td), info

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool, dict]:
        if self._td is None:
            raise RuntimeError("call reset() first")
        td = self._td.clone(recurse=False)
        td[keys.ACTION] = index_actions(action, self.env.group_map[keys.AGENTS],
                                        self.env.device)
        nxt = self.env.step(td)[keys.NEXT]
        self._td = nxt
        reward = nxt[keys.REWARD].squeeze(-1)
        info = {
            "agent_rewards": reward.cpu().numpy(),
            "reward_terms": {k: v.squeeze(-1).cpu().numpy()
                             for k, v in nxt[keys.REWARD_TERMS].items()},
            "agents": _numpy(nxt[keys.INFO]),
            "episode": _numpy(nxt[keys.EPISODE]),
        }
        return (self._obs(nxt), float(reward.sum()), bool(nxt[keys.TERMINATED].item()),
                bool(nxt[keys.TRUNCATED].item()), info)

    def render(self) -> np.ndarray | None:
        if self.render_mode == "rgb_array":
            return self.env.render()
        return None


def register() -> None:
    """Register ``ENV_ID`` with Gymnasium (idempotent); also the ``gymnasium.envs`` entry point
    declared in pyproject.toml."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="panama.env.gym:PanamaGymEnv")


register()

__all__ = ["ENV_ID", "PanamaGymEnv", "register"]
