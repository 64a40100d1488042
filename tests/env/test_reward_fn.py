"""The injectable reward function: named weights, events from both backends, exact rewards."""

from __future__ import annotations

import pickle
from functools import partial

import numpy as np
import pytest
import torch
from env_helpers import DOWN, RIGHT, ascii_env, fake_builder, step
from test_backends import play_both
from torchrl.envs.utils import check_env_specs

from panama import keys
from panama.env import (
    BACKENDS,
    EnvConfig,
    PanamaEnv,
    RewardConfig,
    RewardWeights,
    ShapedReward,
    StepEvents,
    kernels,
    make_env,
)
from panama.env.backends import CompiledBackend, TorchBackend, make_backend

BACKEND_NAMES = ("torch", "compiled")


class ArrivalBonus:
    """A hand-written reward over the events: 10 per first arrival, the config's collision
    weight per blocked move, cells of progress, and the normalized SINR at the new cell."""

    term_names = ("arrival", "bump", "progress", "signal")

    def __call__(self, events: StepEvents, weights: RewardWeights):
        arrival = events.first_arrival.float() * 10.0
        bump = events.blocked.float() * weights.collision
        progress = (events.dist_before - events.dist_after).float()
        signal = (torch.zeros_like(arrival) if events.sinr_after is None
                  else events.sinr_after.clone())
        terms = {"arrival": arrival, "bump": bump, "progress": progress, "signal": signal}
        return terms, arrival + bump + progress + signal


class Doubled(ShapedReward):
    """A subclass changes the terms: the compiled backend must call it, not its fused default."""

    def __call__(self, events: StepEvents, weights: RewardWeights):
        terms, total = super().__call__(events, weights)
        return {k: 2 * v for k, v in terms.items()}, 2 * total


def _terms(nxt) -> dict[str, list[float]]:
    return {k: v.squeeze(-1).tolist() for k, v in nxt["agents", "reward_terms"].items()}


@pytest.mark.parametrize("backend", BACKEND_NAMES)
def test_custom_reward_exact_on_a_hand_built_state(backend):
    # agent 0 steps right onto its goal (d 1 -> 0); agent 1 bumps the bottom edge (d 2 -> 2).
    # FakeNetwork: normalized SINR (col + 1) / 3, so 2/3 at (0, 1) and 1/3 at (1, 0).
    env = ascii_env("...\n...", starts=[(0, 0), (1, 0)], goals=[(0, 1), (1, 2)],
                    network=True, network_builder=fake_builder, backend=backend,
                    reward_fn=ArrivalBonus(), reward=RewardConfig(collision=-3.0))
    assert env.backend == backend
    nxt = step(env, [RIGHT, DOWN])
    third, two_thirds = np.float32(1) / np.float32(3), np.float32(2) / np.float32(3)
    assert _terms(nxt) == {"arrival": [10.0, 0.0], "bump": [0.0, -3.0],
                           "progress": [1.0, 0.0], "signal": [two_thirds, third]}
    expected = [np.float32(11.0) + two_thirds, np.float32(-3.0) + third]
    assert nxt["agents", "reward"].squeeze(-1).tolist() == expected
    # the info and metrics do not depend on the reward function
    assert nxt["agents", "info", "collided"].tolist() == [False, True]
    # a second step: no second arrival bonus, and the weights follow set_stage
    env.set_stage(reward=RewardConfig(collision=-5.0))
    again = _terms(step(env, [RIGHT, DOWN]))  # agent 0 walks off its goal to (0, 2)
    assert again["arrival"] == [0.0, 0.0] and again["bump"] == [0.0, -5.0]
    assert again["progress"] == [-1.0, 0.0]


@pytest.mark.parametrize("backend", BACKEND_NAMES)
def test_custom_reward_terms_are_in_the_specs(backend):
    cfg = EnvConfig(map="empty-8-8", num_agents=3, max_steps=5)
    env = PanamaEnv(cfg, batch_size=[2], backend=backend, reward_fn=ArrivalBonus())
    spec = env.observation_spec["agents", "reward_terms"]
    assert list(spec.keys()) == list(ArrivalBonus.term_names)
    check_env_specs(env)
    assert set(env.reset()["agents", "reward_terms"].keys()) == set(ArrivalBonus.term_names)


@pytest.mark.parametrize("network", [False, True])
def test_custom_reward_identical_on_both_backends(network):
    cfg = EnvConfig(map="random-32-32-10", num_agents=24, max_steps=15, swap_fraction=0.5,
                    network=network, map_pool_size=2)
    acts = torch.randint(0, 5, (40, 3, 24), generator=torch.Generator().manual_seed(2))
    play_both(lambda b: PanamaEnv(cfg, batch_size=[3], seed=1, backend=b,
                                  reward_fn=ArrivalBonus(), network_builder=fake_builder),
              lambda t: acts[t], 40)


@pytest.mark.parametrize("backend", BACKEND_NAMES)
def test_a_shaped_reward_subclass_is_called_on_every_backend(backend):
    cfg = EnvConfig(map="random-32-32-10", num_agents=16, max_steps=30)
    envs = [PanamaEnv(cfg, batch_size=[2], seed=4, backend=backend, reward_fn=fn)
            for fn in (None, Doubled())]
    tds = [e.reset() for e in envs]
    gen = torch.Generator().manual_seed(0)
    for _ in range(10):
        action = torch.randint(0, 5, (2, 16), generator=gen)
        outs = []
        for env, td in zip(envs, tds, strict=True):
            td["agents", "action"] = action.clone()
            outs.append(env.step(td)["next"])
        plain, doubled = (o["agents", "reward"] for o in outs)
        assert torch.equal(doubled, 2 * plain)  # doubling is exact in floating point
        tds = outs


@pytest.mark.parametrize(("network", "on_goal_pays"), [(False, True), (True, True), (True, False)])
def test_fused_bookkeeping_equals_shaped_reward_bit_for_bit(network, on_goal_pays):
    # the compiled backend's one-pass default reward against the torch ShapedReward
    g = torch.Generator().manual_seed(3)
    b, n = 5, 37
    on_goal, on_goal_old, reached, blocked, conflict = (torch.rand(b, n, generator=g) < p
                                                        for p in (0.4, 0.4, 0.5, 0.2, 0.1))
    d_old, d_new = torch.randint(0, 90, (b, n), generator=g), torch.randint(0, 90, (b, n),
                                                                             generator=g)
    arrival = torch.randint(0, 9, (b, n), generator=g)
    t, collisions, conflicts = (torch.randint(0, 9, (b,), generator=g) for _ in range(3))
    sinr = torch.rand(b, n, generator=g) if network else None
    cfg = RewardConfig(goal=1.7, time=-0.013, collision=-0.9, pbrs_beta=0.31, gamma=0.97,
                       path_conflict=-0.7, network=-0.45, network_on_goal=on_goal_pays)
    w = RewardWeights.from_config(cfg, network)
    kept = kernels.bookkeeping(on_goal, on_goal_old, reached, arrival, t, collisions,
                               conflicts, blocked, conflict, d_old, d_new, sinr, w)
    events = StepEvents(on_goal & ~reached, on_goal, blocked, conflict, d_old, d_new, sinr)
    ref_terms, ref_total = ShapedReward()(events, w)
    assert torch.equal(kept.first_arrival, events.first_arrival)
    assert kept.terms is not None and list(kept.terms) == list(ref_terms)
    for name, ref in ref_terms.items():
        assert torch.equal(kept.terms[name], ref), name
    assert kept.total is not None and torch.equal(kept.total, ref_total)
    if network:  # the network term is -0.45 * (1 - sinr), zero on goals unless they pay it
        paid = kept.terms[keys.TERM_NETWORK]
        expected = (sinr * 0.45 - 0.45) * (on_goal_pays | ~on_goal)
        assert torch.allclose(paid, expected, atol=1e-6)
        assert (paid[on_goal] == 0).all() != on_goal_pays
    assert torch.equal(kept.reached, reached | on_goal)
    assert torch.equal(kept.arrival,
                       torch.where(on_goal & ~on_goal_old, (t + 1)[:, None], arrival))
    assert torch.equal(kept.t, t + 1)
    assert torch.equal(kept.collisions, collisions + blocked.sum(-1))
    assert torch.equal(kept.path_conflicts, conflicts + conflict.sum(-1))
    # without weights: the counters only
    out = kernels.bookkeeping(on_goal, on_goal_old, reached, arrival, t, collisions, conflicts,
                              blocked, conflict, d_old, d_new, sinr, None)
    assert out.terms is None and out.total is None
    assert torch.equal(out.first_arrival, kept.first_arrival)


def test_reward_weights_are_named_and_network_off_zeroes_the_network_weight():
    cfg = RewardConfig(goal=5.0, network=-0.3)
    on, off = RewardWeights.from_config(cfg, True), RewardWeights.from_config(cfg, False)
    assert on.goal == 5.0 and on.network == -0.3 and on.gamma == cfg.gamma
    assert off.network == 0.0 and off._replace(network=-0.3) == on
    assert RewardWeights._fields == ("goal", "time", "collision", "pbrs_beta", "gamma",
                                     "path_conflict", "network", "network_on_goal")
    assert on.network_on_goal == 1.0
    assert RewardWeights.from_config(RewardConfig(network_on_goal=False), True).network_on_goal == 0


def test_reward_config_rejects_a_non_bool_network_on_goal():
    with pytest.raises(ValueError, match=r"RewardConfig\.network_on_goal"):
        RewardConfig(network_on_goal="no")


def test_backends_registry_and_env_factory_with_a_reward_fn():
    cpu = torch.device("cpu")
    assert list(BACKENDS) == ["torch", "compiled"]
    assert isinstance(make_backend("auto", cpu), CompiledBackend)
    assert isinstance(make_backend("torch", cpu), TorchBackend)
    factory = partial(make_env, EnvConfig(map="empty-8-8", num_agents=2), reward_fn=ArrivalBonus())
    env = pickle.loads(pickle.dumps(factory))()
    assert isinstance(env.reward_fn, ArrivalBonus) and env.backend == "compiled"
