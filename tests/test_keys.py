"""panama.keys: the TensorDict contract, importable alone, and the one derivation of shapes."""

from __future__ import annotations

import subprocess
import sys

from panama import keys
from panama.env import EnvConfig, PanamaEnv
from panama.keys import ObservationShape, observation_shape


def test_importing_keys_pulls_in_no_env_numba_or_torch():
    code = ("import sys, panama.keys; print([m for m in ('numba', 'panama.env', 'torch') "
            "if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120)
    assert out.stdout.strip() == "[]"


def test_observation_shape_is_derived_once():
    assert observation_shape(3, 2) == ObservationShape((4, 7, 7), 7)
    assert ObservationShape() == EnvConfig().observation_shape == observation_shape(7, 5)
    cfg = EnvConfig(map="empty-8-8", num_agents=2, fov_radius=2, waypoints=4)
    assert (cfg.view_size, cfg.vector_size) == (5, 11)
    env = PanamaEnv(cfg, batch_size=[3])
    shape = cfg.observation_shape
    assert env.observation_spec[keys.SPATIAL].shape == (3, 2, *shape.spatial)
    assert env.observation_spec[keys.VECTOR].shape == (3, 2, shape.vector)


def test_leaf_and_key_composition():
    assert keys.leaf(keys.SPATIAL) == "spatial" and keys.leaf(keys.DONE) == "done"
    assert keys.SPATIAL[:2] == keys.OBSERVATION and keys.INFO_ON_GOAL[:2] == keys.INFO
    assert keys.AGENT_DONE == (keys.AGENTS, keys.DONE)
