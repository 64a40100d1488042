"""The BenchMARL task: its TaskClass methods work on TorchRL alone; BenchMARL itself runs it only
where a release imports with the pinned TorchRL (skipped, naming the incompatibility, if not)."""

from __future__ import annotations

import importlib.util
import pickle

import pytest
import torch
from torchrl.envs import TransformedEnv

from panama import keys
from panama.integrations.benchmarl import INCOMPATIBILITY, PanamaTaskMethods, task_class

CONFIG = {"map": "random-16-16-10", "num_agents": 3, "max_steps": 4, "fov_radius": 2,
          "waypoints": 1, "map_pool_size": 1}


def _test_env(task):
    """What BenchMARL's Experiment builds: the factory's env under the task's transforms."""
    env = task.get_env_fun(num_envs=2, continuous_actions=False, seed=0, device="cpu")()
    return TransformedEnv(env, *task.get_env_transforms(env))


@pytest.mark.parametrize(("layout", "leaves"), [("flat", {"flat"}),
                                                ("channels_last", {"spatial_hwc", "vector"})])
def test_task_methods_build_env_and_specs(layout, leaves):
    task = PanamaTaskMethods("PANAMA", {**CONFIG, "layout": layout})
    env = _test_env(task)
    assert env.batch_size == (2,) and task.max_steps(env) == 4
    assert task.group_map(env) == env.base_env.group_map
    obs = task.observation_spec(env)
    assert obs.shape == () and obs[keys.AGENTS].shape == (3,)  # one env's specs, as BenchMARL's
    assert set(obs[keys.OBSERVATION].keys()) == leaves
    assert set(task.info_spec(env)[keys.AGENTS].keys()) == {"info"}
    assert task.action_spec(env)[keys.ACTION].shape == (3,)
    assert not task.supports_continuous_actions() and task.supports_discrete_actions()
    pickle.dumps(task.get_env_fun(2, False, 0, "cpu"))  # factories travel to workers


def test_task_options_and_log_info():
    with pytest.raises(ValueError, match="unknown PANAMA task options"):
        PanamaTaskMethods("PANAMA", {"agents": 3})
    task = PanamaTaskMethods("PANAMA", {**CONFIG, "action_encoding": "one_hot"})
    env = _test_env(task)
    assert task.action_spec(env)[keys.ACTION].shape == (3, 5)
    batch = env.rollout(8, break_when_any_done=False)
    info = task.log_info(batch)
    assert set(info) == {"panama/success", "panama/isr"} and 0.0 <= info["panama/isr"] <= 1.0
    first = batch[:, :1]
    if not first["next", "done"].any():
        assert task.log_info(first) == {}  # no episode ended: nothing to log


def test_task_class_is_a_benchmarl_task():
    if importlib.util.find_spec("benchmarl") is None:
        pytest.skip(f"BenchMARL is not installed: {INCOMPATIBILITY}")
    try:
        cls = task_class()
    except ImportError as err:
        pytest.skip(str(err))
    from benchmarl.environments.common import TaskClass

    task = cls(name="PANAMA", config=CONFIG)
    assert isinstance(task, TaskClass)
    assert pickle.loads(pickle.dumps(task)).config == CONFIG
    assert torch.is_tensor(_test_env(task).reset()[keys.FLAT])


def test_without_benchmarl_the_error_names_the_incompatibility(monkeypatch):
    import sys

    import panama.integrations.benchmarl as mod

    # as if BenchMARL were missing (also its submodules a failed import may have left behind)
    for name in {"benchmarl", "benchmarl.environments", "benchmarl.environments.common",
                 *(m for m in sys.modules if m.startswith("benchmarl."))}:
        monkeypatch.setitem(sys.modules, name, None)
    monkeypatch.delitem(mod.__dict__, "PanamaTask", raising=False)
    with pytest.raises(ImportError, match=r"torchrl>=0\.10,<0\.12.*SyncDataCollector"):
        task_class()
