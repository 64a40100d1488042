"""The PANAMA environment: batched MAPF with priorities, intentions and an optional network.

``from panama.env import PanamaEnv, EnvConfig, make_env``; the Gymnasium adapter lives in
``panama.env.gym`` (imports gymnasium, registers "panama/Panama-v0"), the PettingZoo one in
``panama.env.pettingzoo`` (the ``pettingzoo`` extra), layout transforms for stock models in
``panama.env.layouts``. The TensorDict keys are in ``panama.keys`` (``from panama import keys``:
it imports no torch, numba or env).
"""

from panama.env.backends import BACKENDS, StepBackend
from panama.env.config import EnvConfig, RewardConfig
from panama.env.env import PanamaEnv
from panama.env.factory import make_env
from panama.env.generator import (
    FixedInstances,
    InstanceGenerator,
    RandomInstances,
    ScenarioInstances,
    make_generator,
    pool_map_seeds,
)
from panama.env.reward import RewardFunction, RewardWeights, ShapedReward
from panama.env.types import EnvState, StepEvents

__all__ = [
    "BACKENDS", "EnvConfig", "EnvState", "FixedInstances", "InstanceGenerator", "PanamaEnv",
    "RandomInstances", "RewardConfig", "RewardFunction", "RewardWeights", "ScenarioInstances",
    "ShapedReward", "StepBackend", "StepEvents", "make_env", "make_generator",
    "pool_map_seeds",
]
