"""The PANAMA environment: batched MAPF with priorities, intentions and an optional network.

``from panama.env import PanamaEnv, EnvConfig, make_env``; the Gymnasium adapter lives in
``panama.env.gym`` (imports gymnasium, registers "panama/Panama-v0").
"""

from panama.env import keys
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

__all__ = [
    "EnvConfig", "FixedInstances", "InstanceGenerator", "PanamaEnv", "RandomInstances",
    "RewardConfig", "ScenarioInstances", "keys", "make_env", "make_generator",
    "pool_map_seeds",
]
