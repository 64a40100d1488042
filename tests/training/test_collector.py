"""Collectors: weights and epsilon reach the workers only when pushed; episode statistics."""

from __future__ import annotations

import multiprocessing

import pytest
import torch

from panama.env import EnvConfig
from panama.models import (
    ObservationShape,
    QNetConfig,
    build_qnet,
    make_exploration,
    make_qvalue_policy,
)
from panama.training.collector import (
    CollectorConfig,
    close_collector,
    finished_episodes,
    make_collector,
    make_train_env,
    push_weights,
    worker_seeds,
)

TINY = EnvConfig(map="empty-8-8", num_agents=2, max_steps=6, map_pool_size=1)
SMALL_NET = QNetConfig(conv_channels=[8], conv_strides=[2], vector_hidden=[16], head_hidden=[16])


def _actor():
    policy = make_qvalue_policy(build_qnet(SMALL_NET, ObservationShape()))
    actor, egreedy = make_exploration(policy, eps_init=1.0, eps_end=0.0)
    return actor, egreedy, policy


@pytest.mark.parametrize("kind", ["async", "single"])
def test_weights_and_epsilon_travel_only_with_the_push(kind: str):
    actor, egreedy, policy = _actor()
    head = policy[0].module.q_out  # the final Q layer
    cfg = CollectorConfig(
        kind=kind, num_workers=2, envs_per_worker=4, frames_per_batch=24, start_method="fork"
    )
    col = make_collector(cfg, TINY, actor, seeds=[1, 2])
    try:
        it = iter(col)
        with torch.no_grad():  # make action 3 always best and turn exploration off
            head.bias.copy_(torch.tensor([0.0, 0.0, 0.0, 100.0, 0.0]))
        egreedy.eps.fill_(0.0)
        before = [next(it).get(("agents", "action")) for _ in range(2)]
        assert all((b == 3).float().mean() < 0.5 for b in before)  # workers still explore
        push_weights(col, actor)
        after = [next(it).get(("agents", "action")) for _ in range(4)]
        assert (after[-1] == 3).all()  # async: picked up at most a batch or two later
    finally:
        close_collector(col)
    assert not multiprocessing.active_children()


def test_finished_episodes_reports_env_metrics_and_return():
    env = make_train_env(TINY, batch_size=3, seed=0)
    rollout = env.rollout(13, break_when_any_done=False)  # 6-step episodes: 2 per row
    eps = finished_episodes(rollout)
    assert eps.shape == (6,)
    assert {"length", "success", "isr", "collisions", "return"} <= set(eps.keys())
    assert torch.all(eps.get("length") <= 6)
    # the return is the agents' mean summed reward over the episode
    done = rollout.get(("next", "done")).squeeze(-1)[0]
    first_end = int(done.nonzero()[0])
    expected = rollout.get(("next", "agents", "reward"))[0, : first_end + 1].sum(0).mean()
    torch.testing.assert_close(eps.get("return")[0], expected)


def test_finished_episodes_has_link_metrics_with_the_network_on():
    env = make_train_env(
        EnvConfig(map="empty-8-8", num_agents=2, max_steps=4, map_pool_size=1, network=True),
        batch_size=2,
        seed=0,
    )
    eps = finished_episodes(env.rollout(4, break_when_any_done=False))
    assert {"mean_sinr_db", "min_sinr_db", "blackout_agent_steps"} <= set(eps.keys())


def test_worker_seeds_differ_across_workers_stages_and_generations():
    seeds = {s for stage in range(3) for gen in range(3) for s in worker_seeds(0, stage, gen, 4)}
    assert len(seeds) == 36
    assert worker_seeds(0, 1, 2, 4) == worker_seeds(0, 1, 2, 4)


def test_config_validates():
    with pytest.raises(ValueError):
        CollectorConfig(kind="spark")
    with pytest.raises(ValueError):
        CollectorConfig(envs_per_worker=16, frames_per_batch=8)


def test_collector_ray_without_a_runtime_says_how_to_connect():
    ray = pytest.importorskip("ray")  # no module here starts a Ray runtime
    assert not ray.is_initialized()
    cfg = CollectorConfig(kind="ray", num_workers=2, envs_per_worker=4, frames_per_batch=24)
    with pytest.raises(RuntimeError, match="collector=ray needs a connected Ray runtime"):
        make_collector(cfg, TINY, _actor()[0], seeds=[1, 2])
    assert not ray.is_initialized()  # and none was started behind the caller's back
