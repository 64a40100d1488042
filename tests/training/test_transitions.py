"""n-step per-agent transitions against a direct loop over episodes."""

from __future__ import annotations

import pytest
import torch

from panama.training.transitions import n_step_returns, per_agent_transitions

GAMMA = 0.9


def _direct(batch, n: int, gamma: float):
    """Per (b, t, agent): the k-step return, k, and the window's last step, by plain loops."""
    reward = batch.get(("next", "agents", "reward"))  # (B, T, N, 1)
    done = (batch.get(("next", "terminated")) | batch.get(("next", "truncated"))).squeeze(-1)
    b, t, agents = reward.shape[:3]
    out = {}
    for i in range(b):
        for s in range(t):
            ret, k = torch.zeros(agents), 0
            for j in range(n):
                if s + j >= t:
                    break
                ret += gamma**j * reward[i, s + j, :, 0]
                k += 1
                if done[i, s + j]:
                    break
            out[i, s] = (ret, k, s + k - 1)
    return out


@pytest.mark.parametrize("n", [1, 2, 3, 5])
def test_n_step_items_match_a_direct_loop(make_batch, n: int):
    batch = make_batch(b=3, t=7, n=2, seed=4)
    items = per_agent_transitions(batch, n_step=n, gamma=GAMMA)
    assert items.shape == (3 * 7 * 2,)
    direct = _direct(batch, n, GAMMA)
    term = batch.get(("next", "terminated"))
    trunc = batch.get(("next", "truncated"))
    obs = batch.get(("next", "agents", "observation", "vector"))
    for (i, s), (ret, k, last) in direct.items():
        for a in range(2):
            m = (i * 7 + s) * 2 + a  # agent a of env-step (i, s)
            assert items.get(("next", "agents", "reward"))[m, 0] == pytest.approx(float(ret[a]), abs=1e-6)
            assert items.get(("next", "agents", "discount"))[m, 0] == pytest.approx(GAMMA**k, rel=1e-6)
            assert bool(items.get(("next", "agents", "terminated"))[m, 0]) == bool(term[i, last, 0])
            assert bool(items.get(("next", "agents", "truncated"))[m, 0]) == bool(trunc[i, last, 0])
            assert torch.equal(items.get(("next", "agents", "observation", "vector"))[m], obs[i, last, a])
            assert items.get(("agents", "action"))[m] == batch.get(("agents", "action"))[i, s, a]
    # the batch really has episode ends inside windows and windows cut by the batch end
    assert (term | trunc).any()


def test_one_step_is_td0_layout(make_batch):
    batch = make_batch(b=2, t=4, n=3)
    items = per_agent_transitions(batch)
    torch.testing.assert_close(
        items.get(("next", "agents", "reward")), batch.get(("next", "agents", "reward")).reshape(-1, 1)
    )
    torch.testing.assert_close(items.get(("next", "agents", "discount")), torch.full((24, 1), 0.99))
    term = batch.get(("next", "terminated")).unsqueeze(2).expand(2, 4, 3, 1).reshape(-1, 1)
    assert torch.equal(items.get(("next", "agents", "terminated")), term)
    assert not items.get(("agents", "expert")).any()
    assert set(items.keys()) == {"agents", "next"}  # only what the loss needs


def test_terminal_step_never_bootstraps_across_episodes():
    reward = torch.tensor([1.0, 2.0, 4.0, 8.0]).reshape(1, 4, 1, 1)
    done = torch.tensor([[False, True, False, False]])  # an episode ends with step 1
    ret, k = n_step_returns(reward, done, n=3, gamma=0.5)
    # step 0: 1 + 0.5*2 (stops at the end); step 1: 2; step 2: 4 + 0.5*8 (batch end); step 3: 8
    torch.testing.assert_close(ret.reshape(-1), torch.tensor([2.0, 2.0, 8.0, 8.0]))
    assert k.reshape(-1).tolist() == [2, 1, 2, 1]


def test_mask_drops_padding_and_expert_flag_is_set(make_batch):
    batch = make_batch(b=2, t=5, n=2)
    mask = torch.ones(2, 5, dtype=torch.bool)
    mask[1, 3:] = False
    batch.set("mask", mask)
    items = per_agent_transitions(batch, n_step=2, gamma=GAMMA, expert=True)
    assert items.shape == (int(mask.sum()) * 2,)
    assert items.get(("agents", "expert")).all()


def test_n_step_must_be_positive():
    with pytest.raises(ValueError, match="n_step"):
        n_step_returns(torch.zeros(1, 2, 1, 1), torch.zeros(1, 2, dtype=torch.bool), 0, 0.9)
