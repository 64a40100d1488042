"""Actions outside the action spec are refused where they enter the env, on every backend, batch
shape and adapter, before any backend reads them (an index past the move table segfaulted the
compiled kernel; 5, -1 or 100 moved agents to arbitrary cells)."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest
import torch

from panama import keys
from panama.env import EnvConfig, PanamaEnv

CFG = EnvConfig(map="empty-8-8", num_agents=2, seed=0, map_pool_size=1)
SPEC = r"\(Categorical\(5\): 0 stay, 1 up, 2 down, 3 left, 4 right\)"
BAD = [5, 6, 100, -1, -10**8, 10**9, 2**62]


def _step(env: PanamaEnv, action: torch.Tensor):
    td = env.reset()
    td[keys.ACTION] = action
    return env.step(td)


@pytest.mark.parametrize("backend", ["torch", "compiled"])
@pytest.mark.parametrize("value", BAD)
def test_out_of_range_index_names_agents_values_and_spec(backend, value):
    env = PanamaEnv(CFG, batch_size=[1], backend=backend)
    td = env.reset()
    before = env.state.cell.clone()
    td[keys.ACTION] = torch.full((1, 2), value, dtype=torch.int64)
    with pytest.raises(ValueError) as err:
        env.step(td)
    assert str(err.value) == (
        "('agents', 'action') is outside the action spec (Categorical(5): 0 stay, 1 up, "
        f"2 down, 3 left, 4 right): agent_0 in env 0 = {value}, agent_1 in env 0 = {value}")
    assert torch.equal(env.state.cell, before)  # nothing moved


@pytest.mark.parametrize("backend", ["torch", "compiled"])
def test_batched_steps_name_the_env_of_each_bad_agent(backend):
    env = PanamaEnv(CFG, batch_size=[2, 3], backend=backend)
    action = torch.zeros(2, 3, 2, dtype=torch.int64)
    action[1, 2, 0] = 7
    action[0, 1, 1] = -3
    with pytest.raises(ValueError, match=SPEC + r": agent_1 in env \(0, 1\) = -3, agent_0 in env "
                                                r"\(1, 2\) = 7$"):
        _step(env, action)
    single = PanamaEnv(CFG, batch_size=[], backend=backend)  # unbatched: no env index
    with pytest.raises(ValueError, match=SPEC + r": agent_1 = 9$"):
        _step(single, torch.tensor([0, 9]))


def test_long_lists_are_cut_with_a_count():
    env = PanamaEnv(CFG, batch_size=[5])
    with pytest.raises(ValueError, match=r"agent_1 in env 2 = 5 and 4 more$"):
        _step(env, torch.full((5, 2), 5))


@pytest.mark.parametrize("value", [1.5, float("nan"), float("inf")])
def test_float_actions_must_be_whole_numbers(value):
    env = PanamaEnv(CFG, batch_size=[1])
    with pytest.raises(ValueError, match=SPEC + rf": agent_1 in env 0 = {value}$"):
        _step(env, torch.tensor([[1.0, value]]))
    _step(env, torch.tensor([[1.0, 2.0]]))  # whole floats in range still step


@pytest.mark.parametrize("row", [[0, 0, 0, 0, 0], [1, 0, 1, 0, 0], [0, 2, 0, 0, 0]])
def test_one_hot_rows_must_hold_exactly_one_one(row):
    env = PanamaEnv(CFG, batch_size=[1], action_encoding="one_hot")
    action = torch.tensor([[[1, 0, 0, 0, 0], row]], dtype=torch.int64)
    with pytest.raises(ValueError) as err:
        _step(env, action)
    assert str(err.value) == ("('agents', 'action') is not one-hot (exactly one 1 and four 0 per "
                              f"agent) (OneHot(5)): agent_1 in env 0 = {row}")


def test_the_issue_command_raises_instead_of_a_segfault():
    """The exact command of the report, in a fresh process (the old code died with signal 11)."""
    code = textwrap.dedent("""
        import torch
        from panama.env import EnvConfig, PanamaEnv
        env = PanamaEnv(EnvConfig(map="empty-8-8", num_agents=2, seed=0), batch_size=[1])
        td = env.reset()
        td["agents", "action"] = torch.full((1, 2), 10**9)
        try:
            env.step(td)
        except ValueError as exc:
            print("refused:", exc)
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "refused: ('agents', 'action') is outside the action spec" in out.stdout


# ------------------------------------------------------------------------------ adapters
@pytest.mark.parametrize("action", [[10**9, 0], [-10**8, 0], [5, 0], [-1, 0], [10**20, 0],
                                    np.array([7, 0]), [1.5, 0], ["up", 0], [None, 0]])
def test_gymnasium_adapter_refuses_actions_outside_its_space(action):
    from panama.env.gym import PanamaGymEnv

    env = PanamaGymEnv(CFG)
    env.reset(seed=0)
    shown = repr(action[0].item() if isinstance(action, np.ndarray) else action[0])
    with pytest.raises(ValueError) as err:
        env.step(action)
    assert str(err.value) == (
        "action is outside the action space (Categorical(5): 0 stay, 1 up, 2 down, 3 left, "
        f"4 right): agent_0 = {shown}")
    with pytest.raises(ValueError, match=r"expected 2 actions \(one per agent: agent_0, "
                                         r"agent_1\), got 3"):
        env.step([0, 0, 0])
    env.step(np.array([1, 2]))  # in-range actions still step


@pytest.mark.parametrize("value", [10**9, -10**8, 5, -1, 10**20, 2.5, "abc"])
def test_pettingzoo_adapter_refuses_actions_outside_its_space(value):
    from panama.env.pettingzoo import parallel_env

    env = parallel_env(cfg=CFG)
    env.reset(seed=0)
    with pytest.raises(ValueError) as err:
        env.step({"agent_0": 1, "agent_1": value})
    assert str(err.value) == (
        "action is outside the action space (Categorical(5): 0 stay, 1 up, 2 down, 3 left, "
        f"4 right): agent_1 = {value!r}")
    with pytest.raises(ValueError, match=r"actions for unknown agents \['agent_9'\]; the agents "
                                         r"are agent_0 \.\.\. agent_1"):
        env.step({"agent_9": 1})
    env.step({"agent_0": np.int64(2)})  # a missing agent stays; numpy integers are fine


def test_adapters_take_the_scalars_policies_return():
    from panama.env.gym import PanamaGymEnv
    from panama.env.pettingzoo import parallel_env

    env = parallel_env(cfg=CFG)
    env.reset(seed=0)
    env.step({"agent_0": torch.tensor(3), "agent_1": np.array(4)})  # 0-d tensor and array
    gym_env = PanamaGymEnv(CFG)
    gym_env.reset(seed=0)
    gym_env.step(torch.tensor([1, 2]))
    gym_env.step((np.int64(0), 2.0))
    with pytest.raises(ValueError, match=r"agent_1 = tensor\(\[1, 2\]\)$"):
        env.step({"agent_1": torch.tensor([1, 2])})
