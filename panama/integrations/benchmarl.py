"""A BenchMARL task for PanamaEnv (docs/ecosystem.md, "BenchMARL").

BenchMARL is not a dependency: no BenchMARL release works with the TorchRL releases panama supports
(:data:`INCOMPATIBILITY` says exactly why). The task is therefore in two parts:

- :class:`PanamaTaskMethods`: every method BenchMARL's ``TaskClass`` asks for (env factory,
  group map, specs, transforms), written against TorchRL only and tested without BenchMARL;
- :func:`panama_task`: that class mixed into BenchMARL's ``TaskClass``, built when BenchMARL
  imports, for ``Experiment(task=panama_task({...}), ...)``.

The task config is a dict of :class:`~panama.env.EnvConfig` fields plus ``layout`` (an
observation layout of ``panama.env.layouts``: "flat" for BenchMARL's ``Mlp``, "channels_last"
for its ``Cnn``; default "flat") and ``action_encoding`` ("index" or "one_hot").
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Mapping
from typing import Any

import torch
from tensordict import TensorDictBase
from torchrl.data import Composite
from torchrl.envs import EnvBase, Transform

from panama import keys
from panama.env import EnvConfig, make_env
from panama.env.layouts import layout_transform

INCOMPATIBILITY = (
    "no BenchMARL release works with torchrl>=0.14.1 (panama's range): BenchMARL 1.5.2, the "
    "latest, requires torchrl>=0.10,<0.12, so pip falls back to 1.5.1 (torchrl~=0.10), whose "
    "`import benchmarl` fails on `from torchrl.collectors import SyncDataCollector` (the class "
    "is `Collector` since TorchRL 0.12)"
)
TASK_OPTIONS = ("layout", "action_encoding")  # task config keys that are not EnvConfig fields
_ENV_FIELDS = {f.name for f in dataclasses.fields(EnvConfig)}


class PanamaTaskMethods:
    """What BenchMARL's ``TaskClass`` asks of a task, for PanamaEnv (no BenchMARL import).

    Args:
        name: the task name (BenchMARL's enum member name, e.g. "PANAMA").
        config: EnvConfig fields plus ``layout`` and ``action_encoding`` (see the module).
    """

    def __init__(self, name: str = "panama", config: Mapping[str, Any] | None = None) -> None:
        self.name = name
        self.config = dict(config or {})
        unknown = sorted(set(self.config) - _ENV_FIELDS - set(TASK_OPTIONS))
        if unknown:
            raise ValueError(f"unknown PANAMA task options {unknown}; expected EnvConfig fields "
                             f"or {TASK_OPTIONS}")

    @property
    def env_config(self) -> EnvConfig:
        return EnvConfig(**{k: v for k, v in self.config.items() if k in _ENV_FIELDS})

    @property
    def layout(self) -> str:
        return str(self.config.get("layout", "flat"))

    def get_env_fun(self, num_envs: int, continuous_actions: bool, seed: int | None,
                    device: torch.device | str) -> Callable[[], EnvBase]:
        """A picklable factory of one PanamaEnv batched over ``num_envs`` (BenchMARL wraps
        nothing around a batched env)."""
        if continuous_actions:
            raise ValueError("PanamaEnv has discrete actions only")
        return functools.partial(make_env, self.env_config, batch_size=[num_envs], device=device,
                                 seed=seed,
                                 action_encoding=self.config.get("action_encoding", "index"))

    def supports_continuous_actions(self) -> bool:
        return False

    def supports_discrete_actions(self) -> bool:
        return True

    def max_steps(self, env: EnvBase) -> int:
        return self.env_config.max_steps

    def has_render(self, env: EnvBase) -> bool:
        return False  # PanamaEnv.render() returns frames but takes no ``mode`` argument

    def group_map(self, env: EnvBase) -> dict[str, list[str]]:
        return {keys.AGENTS: [f"agent_{i}" for i in range(self.env_config.num_agents)]}

    # BenchMARL reads specs of one env (no batch dims), as its own tasks return them
    def observation_spec(self, env: EnvBase) -> Composite:
        """("agents", "observation", ...) only, in the env's (transformed) layout."""
        return self._group_entry(env.full_observation_spec_unbatched, keys.OBSERVATION)

    def info_spec(self, env: EnvBase) -> Composite | None:
        return self._group_entry(env.full_observation_spec_unbatched, keys.INFO)

    def state_spec(self, env: EnvBase) -> Composite | None:
        return None

    def action_spec(self, env: EnvBase) -> Composite:
        return env.full_action_spec_unbatched

    def action_mask_spec(self, env: EnvBase) -> Composite | None:
        return None

    @staticmethod
    def env_name() -> str:
        return "panama"

    def get_env_transforms(self, env: EnvBase) -> list[Transform]:
        transform = layout_transform(self.layout)
        return [] if transform is None else [transform]

    @staticmethod
    def log_info(batch: TensorDictBase) -> dict[str, float]:
        """Success rate and ISR of the episodes that ended in ``batch``."""
        done = batch.get(("next", keys.DONE)).squeeze(-1)
        if not done.any():
            return {}
        ended = batch.get("next")[done]
        return {"panama/success": ended.get(keys.EP_SUCCESS).float().mean().item(),
                "panama/isr": ended.get(keys.EP_ISR).float().mean().item()}

    @staticmethod
    def _group_entry(spec: Composite, key: tuple[str, str]) -> Composite:
        group = spec[keys.AGENTS]
        inner = Composite({key[-1]: group[key[-1]].clone()}, shape=group.shape,
                          device=group.device)
        return Composite({keys.AGENTS: inner}, shape=spec.shape, device=spec.device)


def task_class() -> type:
    """:class:`PanamaTaskMethods` mixed into BenchMARL's ``TaskClass`` (imports BenchMARL).

    Raises:
        ImportError: BenchMARL is missing or does not import, with :data:`INCOMPATIBILITY`.
    """
    built = globals().get("PanamaTask")
    if built is not None:
        return built
    try:
        from benchmarl.environments.common import TaskClass
    except ImportError as err:
        raise ImportError(f"{INCOMPATIBILITY} ({type(err).__name__}: {err})") from err
    # a module attribute, so that BenchMARL can pickle the task (it saves it with each run)
    built = type("PanamaTask", (PanamaTaskMethods, TaskClass), {"__module__": __name__})
    globals()["PanamaTask"] = built
    return built


def __getattr__(name: str) -> Any:
    """``PanamaTask`` is built on first access (unpickling a saved task in a new process)."""
    if name == "PanamaTask":
        return task_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def panama_task(config: Mapping[str, Any] | None = None, name: str = "PANAMA") -> Any:
    """A BenchMARL task instance for ``Experiment(task=...)`` (see :func:`task_class`)."""
    return task_class()(name=name, config=dict(config or {}))


__all__ = ["INCOMPATIBILITY", "TASK_OPTIONS", "PanamaTaskMethods", "panama_task", "task_class"]
