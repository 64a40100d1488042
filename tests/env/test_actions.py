"""Action encodings: indices by default, one-hot on request, and a clear error naming the spec
when a policy writes the other one."""

from __future__ import annotations

import pytest
import torch
from tensordict.nn import TensorDictModule
from torchrl.data import OneHot
from torchrl.envs.utils import check_env_specs
from torchrl.modules import OneHotCategorical, ProbabilisticActor

from panama import keys
from panama.env import EnvConfig, PanamaEnv

CFG = EnvConfig(map="random-16-16-10", num_agents=4, max_steps=6, fov_radius=2, waypoints=1,
                map_pool_size=1, seed=0)


def test_one_hot_action_on_the_index_spec_names_the_spec():
    env = PanamaEnv(CFG, batch_size=[2])
    td = env.reset()
    td[keys.ACTION] = torch.nn.functional.one_hot(torch.zeros(2, 4, dtype=torch.int64), 5)
    with pytest.raises(ValueError, match=r"action spec is Categorical\(5\).*shape \(2, 4\).*"
                                         r"action_encoding='one_hot'"):
        env.step(td)


def test_unknown_encoding_is_refused():
    with pytest.raises(ValueError, match="action_encoding"):
        PanamaEnv(CFG, action_encoding="onehot")


@pytest.mark.parametrize("batch_size", [(), (2,)])
def test_one_hot_encoding_steps_like_indices(batch_size):
    hot = PanamaEnv(CFG, batch_size=batch_size, action_encoding="one_hot")
    assert isinstance(hot.full_action_spec[keys.ACTION], OneHot)
    check_env_specs(hot, seed=0)
    idx = PanamaEnv(CFG, batch_size=batch_size)
    hot.set_seed(1)
    idx.set_seed(1)
    a, b = hot.reset(), idx.reset()
    for _ in range(4):
        actions = torch.randint(0, 5, (*batch_size, 4))
        a[keys.ACTION] = torch.nn.functional.one_hot(actions, 5).bool()
        b[keys.ACTION] = actions
        a, b = hot.step(a)["next"], idx.step(b)["next"]
        assert torch.equal(a[keys.SPATIAL], b[keys.SPATIAL])
        assert torch.equal(a[keys.REWARD], b[keys.REWARD])
    a[keys.ACTION] = torch.randint(0, 5, (*batch_size, 4))  # index actions on the one-hot spec
    with pytest.raises(ValueError, match=r"action spec is OneHot\(5\)"):
        hot.step(a)


def test_a_one_hot_categorical_policy_rolls_out():
    env = PanamaEnv(CFG, batch_size=[2], action_encoding="one_hot")
    head = TensorDictModule(torch.nn.Sequential(torch.nn.Flatten(-3), torch.nn.LazyLinear(5)),
                            in_keys=[keys.SPATIAL], out_keys=[(keys.AGENTS, "logits")])
    policy = ProbabilisticActor(head, in_keys={"logits": (keys.AGENTS, "logits")},
                                out_keys=[keys.ACTION], distribution_class=OneHotCategorical,
                                spec=env.full_action_spec[keys.ACTION])
    td = env.rollout(6, policy)
    assert td[keys.ACTION].shape == (2, 6, 4, 5)
    assert (td[keys.ACTION].sum(-1) == 1).all()
