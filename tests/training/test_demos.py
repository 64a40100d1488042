"""Expert demonstrations: plans become actions, the env replays them exactly, layout and mask."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.envs.utils import step_mdp

from panama import keys
from panama.env import EnvConfig, make_env
from panama.mapf import PlanResult, get_planner, register_planner
from panama.models import ObservationShape, QNetConfig, build_qnet, make_qvalue_policy
from panama.training.dqfd.demos import (
    DEADLOCK_STEPS,
    MASK,
    DemoConfig,
    expert_rollouts,
    path_actions,
    resolve_planner,
)

# agents 0 and 1 trade ends of a 4-cell stretch of row 0: one must side-step
SWAP = EnvConfig(
    map="empty-8-8",
    num_agents=2,
    max_steps=20,
    map_pool_size=1,
    starts=[[0, 0], [0, 3]],
    goals=[[0, 3], [0, 0]],
)
RANDOM = EnvConfig(map="random-32-32-10", num_agents=2, max_steps=200, map_pool_size=2)


class Recorder:
    """A registry planner that delegates to ``inner`` and keeps every call and result."""

    def __init__(self, inner: str = "pibt_swap", fail_every: int = 0) -> None:
        self.inner, self.fail_every = get_planner(inner), fail_every
        self.calls: list[dict] = []

    def __call__(self, grid, starts, goals, **kwargs) -> PlanResult:
        res = self.inner(grid, starts, goals, **kwargs)
        if self.fail_every and len(self.calls) % self.fail_every == 0:
            res = PlanResult(res.paths, False, res.wall_s)
        self.calls.append(
            dict(starts=np.asarray(starts), goals=np.asarray(goals), result=res, **kwargs)
        )
        return res

    def solved_paths(self) -> list[np.ndarray]:
        return [c["result"].paths for c in self.calls if c["result"].solved]


def _register(planner, name: str):
    register_planner(name, planner, overwrite=True)
    return planner


def _reference(cfg: EnvConfig, seed: int, batch: int, plans: list[np.ndarray]) -> list[TensorDict]:
    """Step a second env by hand with each plan's actions; one [T_e] TensorDict per episode.

    Assumes every row the demos env planned was solved (rows are then used in order)."""
    env = make_env(cfg, batch_size=[batch], seed=seed)
    w, out = env.width, []
    for first in range(0, len(plans), batch):
        chunk = plans[first : first + batch]
        td = env.reset()
        t_max = max(len(p) for p in chunk) - 1
        pos = np.repeat(env.state.cell.numpy()[:, None], t_max + 1, axis=1)  # (B, T+1, N) flat
        for r, p in enumerate(chunk):
            pos[r, : len(p)] = p[..., 0] * w + p[..., 1]
            pos[r, len(p) :] = pos[r, len(p) - 1]
        pos2 = np.stack(np.divmod(pos, w), -1)  # (B, T+1, N, 2)
        act = torch.from_numpy(path_actions(pos2))
        frames = []
        for t in range(t_max):
            td.set(keys.ACTION, act[:, t])
            td = env.step(td)
            assert np.array_equal(env.state.cell.numpy()[: len(chunk)], pos[: len(chunk), t + 1])
            frames.append(td.clone())
            td = step_mdp(
                td,
                keep_other=True,
                exclude_action=True,
                reward_keys=env.reward_keys,
                done_keys=env.done_keys,
                action_keys=env.action_keys,
            )
        steps = torch.stack(frames, 1)
        out += [steps[r, : len(p) - 1] for r, p in enumerate(chunk)]
    return out


def _assert_equal(a: TensorDict, b: TensorDict) -> None:
    assert set(a.keys(True, True)) == set(b.keys(True, True))
    for k in a.keys(True, True):
        assert torch.equal(a.get(k), b.get(k)), k


def test_path_actions_gives_each_action():
    one = np.array([[2, 2], [2, 2], [1, 2], [2, 2], [2, 1], [2, 2]])  # stay up down left right
    two = one[::-1] + 3  # the reverse walk: left right up down stay -> 3 4 1 2 0
    paths = np.stack([one, two], 1)  # (6, 2, 2)
    assert path_actions(paths).tolist() == [[0, 3], [1, 4], [2, 1], [3, 2], [4, 0]]
    assert path_actions(np.stack([paths, paths])).shape == (2, 5, 2)  # leading dims kept
    with pytest.raises(ValueError, match="agent 1 moves by"):
        path_actions(np.array([[[0, 0], [5, 5]], [[0, 1], [6, 6]]]))  # a diagonal move
    with pytest.raises(ValueError, match="at step 1"):
        path_actions(np.array([[[0, 0]], [[0, 2]]]))  # a jump of two cells


def test_hand_instance_replays_the_plan_with_the_envs_own_outputs():
    rec = _register(Recorder(), "test_demos_rec_swap")
    demos, stats = expert_rollouts(SWAP, "test_demos_rec_swap", episodes=1, seed=3)
    (plan,) = rec.solved_paths()
    makespan = len(plan) - 1
    assert makespan > 3  # the swap needs a side-step
    assert rec.calls[0]["max_steps"] == SWAP.max_steps
    assert demos.shape == (1, makespan) and bool(demos.get(MASK).all())
    assert stats["episodes"] == 1 and stats["unsolved"] == 0
    assert stats["transitions"] == 2 * makespan and stats["mean_makespan"] == makespan
    (ref,) = _reference(SWAP, 3, 1, [plan])  # positions checked at every step in there
    _assert_equal(demos[0].exclude(MASK), ref)
    assert torch.equal(demos.get(("next", *keys.REWARD))[0], ref.get(("next", *keys.REWARD)))
    expected = [False] * (makespan - 1) + [True]
    assert demos.get(("next", keys.TERMINATED))[0, :, 0].tolist() == expected
    assert demos.get(("next", *keys.AGENT_TERMINATED))[0, :, :, 0].all(-1).tolist() == expected
    assert not demos.get(("next", keys.TRUNCATED)).any()


def test_layout_is_the_envs_rollout_plus_mask():
    demos, _ = expert_rollouts(SWAP, "pibt_swap", episodes=2, seed=0)
    env = make_env(SWAP, batch_size=[2], seed=0)
    ro = env.rollout(3, break_when_any_done=False)
    assert set(demos.keys(True, True)) == set(ro.keys(True, True)) | {MASK}
    for k in ro.keys(True, True):
        assert demos.get(k).dtype == ro.get(k).dtype, k
        assert demos.get(k).shape[2:] == ro.get(k).shape[2:], k
    assert demos.get(MASK).dtype == torch.bool and demos.get(MASK).shape == demos.shape


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_swapped_pairs_replay_exactly_and_mask_marks_each_episode(seed: int):
    name = f"test_demos_rec_random_{seed}"
    rec = _register(Recorder(), name)
    demos, stats = expert_rollouts(RANDOM, name, episodes=6, seed=seed, batch=4)
    for call in rec.calls:  # the default generator: agents 0 and 1 form a swapped pair
        assert np.array_equal(call["starts"][0], call["goals"][1])
        assert np.array_equal(call["starts"][1], call["goals"][0])
    plans = rec.solved_paths()
    assert len(plans) == len(rec.calls) == 6 and stats["unsolved"] == 0
    lengths = torch.tensor([len(p) - 1 for p in plans])
    steps = torch.arange(demos.shape[1])
    assert demos.shape == (6, int(lengths.max()))
    assert torch.equal(demos.get(MASK), steps < lengths[:, None])
    terminated = demos.get(("next", keys.TERMINATED))[..., 0]
    assert torch.equal(terminated, steps == lengths[:, None] - 1)  # padding is all False
    assert demos.get(("next", *keys.EP_SUCCESS))[terminated].all()
    assert torch.equal(demos.get(("next", *keys.EP_MAKESPAN))[terminated][:, 0], lengths)
    assert stats["transitions"] == 2 * int(lengths.sum())
    assert not demos.get(("next", *keys.REWARD))[~demos.get(MASK)].any()  # zero padding
    if seed == 0:
        for e, ref in enumerate(_reference(RANDOM, seed, 4, plans)):
            _assert_equal(demos[e, : int(lengths[e])].exclude(MASK), ref)


def test_unsolved_rows_are_dropped_and_counted():
    name = "test_demos_flaky"
    rec = _register(Recorder(fail_every=2), name)  # calls 0, 2, 4, ... report unsolved
    demos, stats = expert_rollouts(RANDOM, name, episodes=4, seed=5, batch=4)
    assert len(rec.calls) == 8 and stats["unsolved"] == 4 and stats["episodes"] == 4
    lengths = torch.tensor([len(p) - 1 for p in rec.solved_paths()])
    assert torch.equal(demos.get(MASK).sum(1), lengths)

    short = EnvConfig(map="random-32-32-10", num_agents=2, max_steps=20, map_pool_size=2)
    name = "test_demos_short"
    rec = _register(Recorder(), name)
    demos, stats = expert_rollouts(short, name, episodes=6, seed=1, batch=6)
    too_long = sum(not c["result"].solved for c in rec.calls)
    assert too_long > 0 and stats["unsolved"] == too_long
    assert len(rec.calls) == 6 + too_long and demos.shape[0] == 6
    assert int(demos.get(MASK).sum(1).max()) <= 20


def test_episodes_end_at_the_first_step_all_agents_are_home():
    makespans = []

    def late(grid, starts, goals, **kwargs):  # the plan, then three more steps on the goals
        res = get_planner("pibt_swap")(grid, starts, goals, **kwargs)
        makespans.append(res.makespan)
        return PlanResult(np.concatenate([res.paths] + [res.paths[-1:]] * 3), True, 0.0)

    register_planner("test_demos_late", late, overwrite=True)
    demos, stats = expert_rollouts(SWAP, "test_demos_late", episodes=1, seed=3)
    assert demos.shape == (1, makespans[0]) and stats["mean_makespan"] == makespans[0]
    assert bool(demos.get(("next", keys.TERMINATED))[0, -1].all())


def test_a_planner_that_solves_nothing_is_an_error():
    tight = EnvConfig(
        map="empty-8-8",
        num_agents=2,
        max_steps=2,
        map_pool_size=1,
        starts=SWAP.starts,
        goals=SWAP.goals,
    )  # the swap needs more than 2 steps
    with pytest.raises(RuntimeError, match="solved none of 8 instances"):
        expert_rollouts(tight, "pibt_swap", episodes=2, seed=0)


def test_agents_already_on_their_goals_take_one_stay_step():
    home = EnvConfig(
        map="empty-8-8",
        num_agents=2,
        max_steps=5,
        map_pool_size=1,
        starts=[[0, 0], [0, 3]],
        goals=[[0, 0], [0, 3]],
    )
    demos, _ = expert_rollouts(home, "pibt_swap", episodes=1, seed=0)
    assert demos.shape == (1, 1)
    assert demos.get(keys.ACTION).tolist() == [[[0, 0]]]
    assert bool(demos.get(("next", keys.TERMINATED)).all())


def test_a_plan_the_env_cannot_follow_raises():
    def swap_through(grid, starts, goals, **_):  # a head-on swap: the env blocks both agents
        return PlanResult(np.stack([starts, goals]).astype(np.int64), True, 0.0)

    register_planner("test_demos_swap_through", swap_through, overwrite=True)
    adjacent = EnvConfig(
        map="empty-8-8",
        num_agents=2,
        max_steps=5,
        map_pool_size=1,
        starts=[[0, 0], [0, 1]],
        goals=[[0, 1], [0, 0]],
    )
    with pytest.raises(
        RuntimeError,
        match=r"episode 0\), step 1, agent 0: env at \(0, 0\), "
        r"plan at \(0, 1\)",
    ):
        expert_rollouts(adjacent, "test_demos_swap_through", episodes=1, seed=0)


def test_network_planners_get_the_envs_sinr_map():
    cfg = EnvConfig(map="empty-8-8", num_agents=2, max_steps=20, map_pool_size=1, network=True)
    name = "test_demos_rec_net"
    rec = _register(Recorder("pibt_net"), name)
    expert_rollouts(cfg, name, episodes=2, seed=4)
    env = make_env(cfg, batch_size=[2], seed=4)
    sinr = env.links.exposed[0].numpy()
    assert all(np.array_equal(c["sinr"], sinr) for c in rec.calls)


def test_auto_planner_follows_the_network_switch():
    assert resolve_planner("auto", RANDOM) == "pibt_swap_env"
    assert resolve_planner("auto", EnvConfig(network=True)) == "lacam_net"
    assert resolve_planner("lacam", RANDOM) == "lacam"


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("enabled", 1),
        ("planner", "astar"),
        ("episodes", 0),
        ("episodes", 2.5),
        ("time_limit_s", 0.0),
        ("time_limit_s", float("inf")),
        ("seed", -1),
        ("margin", -0.1),
        ("margin_weight", float("nan")),
        ("priority_bonus", -1.0),
        ("pretrain_updates", -1),
    ],
)
def test_demo_config_errors_name_the_field(field: str, value):
    DemoConfig()  # the defaults are valid
    with pytest.raises(ValueError, match=f"demos.{field}"):
        DemoConfig(**{field: value})


# ---------------------------------------------------------------- recovery demonstrations
# agents 0 and 1 walk towards each other along row 0 (a policy that never side-steps): after
# two steps they stand at (0, 2) and (0, 3) and push head-on into each other for good
HEAD_ON = EnvConfig(
    map="empty-8-8",
    num_agents=2,
    max_steps=20,
    map_pool_size=1,
    starts=[[0, 0], [0, 5]],
    goals=[[0, 5], [0, 0]],
)


class FixedActions(nn.Module):
    """The same action for every row, whatever it observes; counts its calls."""

    def __init__(self, actions: list[int]) -> None:
        super().__init__()
        self.register_buffer("actions", torch.tensor(actions))  # (N,) int64
        self.calls = 0

    def forward(self, vector: torch.Tensor) -> torch.Tensor:  # (B, N, D) -> (B, N) int64
        self.calls += 1
        return self.actions.expand(vector.shape[:-1]).clone()


def _scripted(actions: list[int]) -> TensorDictModule:
    return TensorDictModule(FixedActions(actions), in_keys=[keys.VECTOR], out_keys=[keys.ACTION])


def _replay_from(cfg: EnvConfig, seed: int, starts: np.ndarray, plan: np.ndarray) -> TensorDict:
    """[T] the plan stepped by hand from ``set_state(starts)`` with row 0's reset tie-break."""
    env = make_env(cfg, batch_size=[1], seed=seed)
    env.reset()
    tiebreak = env.state.tiebreak[0].numpy()
    td = env.set_state(starts, np.asarray(cfg.goals), tiebreak=tiebreak)
    act = torch.from_numpy(path_actions(plan[None]))  # (1, T, N)
    frames = []
    for t in range(act.shape[1]):
        td.set(keys.ACTION, act[:, t])
        td = env.step(td)
        assert np.array_equal(env.state.cell.numpy()[0], plan[t + 1, :, 0] * 8 + plan[t + 1, :, 1])
        frames.append(td.clone())
        td = step_mdp(
            td,
            keep_other=True,
            exclude_action=True,
            reward_keys=env.reward_keys,
            done_keys=env.done_keys,
            action_keys=env.action_keys,
        )
    return torch.stack(frames, 1)[0]


@pytest.mark.parametrize(
    ("start_steps", "calls", "deadlock"),
    [((2, 2), 2, 0), ((4, 4), 4, 0), ((5, 5), 5, 1), ((12, 12), 5, 1)],
)
def test_recovery_starts_where_the_policy_deadlocks(start_steps, calls: int, deadlock: int):
    """Two steps of walking, then no one moves: at step 2 + DEADLOCK_STEPS it is a deadlock."""
    assert DEADLOCK_STEPS == 3
    name = "test_demos_rec_head_on"
    rec = _register(Recorder(), name)
    policy = _scripted([4, 3])  # right, left: towards each other
    demos, stats = expert_rollouts(
        HEAD_ON, name, episodes=1, seed=3, start_policy=policy, start_steps=start_steps
    )
    assert policy.module.calls == calls  # stopped at the drawn step or at the deadlock
    assert stats["recovery_starts"] == 1 and stats["deadlock_starts"] == deadlock
    (call,) = rec.calls
    stuck = np.array([[0, 2], [0, 3]])
    assert np.array_equal(call["starts"], stuck) and np.array_equal(call["goals"], HEAD_ON.goals)
    (plan,) = rec.solved_paths()
    makespan = len(plan) - 1
    assert demos.shape == (1, makespan) and stats["mean_makespan"] == makespan
    ref = _replay_from(HEAD_ON, 3, stuck, plan)  # seed 3: tie-break (1, 0), not the default
    _assert_equal(demos[0].exclude(MASK), ref)  # first observation = set_state's, then exact
    terminated = demos.get(("next", keys.TERMINATED))[0, :, 0]
    assert terminated.tolist() == [False] * (makespan - 1) + [True]
    assert demos.get(("next", *keys.EP_MAKESPAN))[0, -1, 0] == makespan  # a new episode


def test_recovery_from_pushing_into_an_agent_parked_on_its_goal():
    cfg = EnvConfig(
        map="empty-8-8",
        num_agents=2,
        max_steps=20,
        map_pool_size=1,
        starts=[[0, 0], [0, 3]],
        goals=[[0, 5], [0, 3]],
    )
    name = "test_demos_rec_parked"
    rec = _register(Recorder(), name)
    policy = _scripted([4, 0])  # agent 0 walks right into agent 1, who stays on its goal
    demos, stats = expert_rollouts(cfg, name, episodes=1, seed=0, start_policy=policy)
    assert policy.module.calls == 2 + DEADLOCK_STEPS
    assert stats["recovery_starts"] == stats["deadlock_starts"] == 1
    assert rec.calls[0]["starts"].tolist() == [[0, 2], [0, 3]]
    (plan,) = rec.solved_paths()
    assert demos.shape == (1, len(plan) - 1) and bool(demos.get(MASK).all())
    assert bool(demos.get(("next", keys.TERMINATED))[0, -1].all())


@pytest.mark.parametrize("start_steps", [(1, 1), (2, 3)])
def test_a_policy_that_solves_first_gives_ordinary_demos(start_steps):
    cfg = EnvConfig(
        map="empty-8-8",
        num_agents=2,
        max_steps=20,
        map_pool_size=1,
        starts=[[0, 0], [0, 3]],
        goals=[[1, 0], [1, 3]],
    )
    policy = _scripted([2, 2])  # down, down: solved at step 1
    demos, stats = expert_rollouts(
        cfg, "pibt_swap", episodes=3, seed=1, batch=2, start_policy=policy, start_steps=start_steps
    )
    plain, plain_stats = expert_rollouts(cfg, "pibt_swap", episodes=3, seed=1, batch=2)
    assert policy.module.calls == 2  # one step per env batch: every row solved
    assert stats["recovery_starts"] == stats["deadlock_starts"] == 0
    _assert_equal(demos, plain)
    for k in ("episodes", "transitions", "unsolved", "mean_makespan"):
        assert stats[k] == plain_stats[k], k


@pytest.fixture
def one_torch_thread():
    """As the trainer makes demos: with two threads on a busy 2-core box the network's small
    forwards stall (this test took 8 s instead of 0.4 s)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.mark.usefixtures("one_torch_thread")
def test_recovery_demos_are_reproducible_with_a_q_network_policy():
    torch.manual_seed(0)
    policy = make_qvalue_policy(build_qnet(QNetConfig(), ObservationShape())).eval()
    runs = [
        expert_rollouts(RANDOM, "pibt_swap", episodes=6, seed=2, batch=4, start_policy=policy)
        for _ in range(2)
    ]
    (a, sa), (b, sb) = runs
    _assert_equal(a, b)
    timings = {"planner_s", "env_s", "policy_s"}
    assert {k: v for k, v in sa.items() if k not in timings} == {
        k: v for k, v in sb.items() if k not in timings
    }
    # an untrained network never solves a swapped pair: every episode starts from its state
    assert sa["recovery_starts"] == 6 and 0 <= sa["deadlock_starts"] <= 6
    assert sa["episodes"] == 6 and set(timings) <= set(sa)
    other, _ = expert_rollouts(
        RANDOM, "pibt_swap", episodes=6, seed=2, batch=4, start_policy=policy, start_steps=(1, 1)
    )
    assert not torch.equal(other.get(keys.SPATIAL)[:, 0], a.get(keys.SPATIAL)[:, 0])


@pytest.mark.parametrize("start_steps", [(0, 5), (5, 4), (1, 21), (1.0, 2), (True, 2), (3,), "15"])
def test_start_steps_errors_name_the_argument(start_steps):
    with pytest.raises(ValueError, match="start_steps"):
        expert_rollouts(
            HEAD_ON,
            "pibt_swap",
            episodes=1,
            seed=0,
            start_policy=_scripted([0, 0]),
            start_steps=start_steps,
        )


@pytest.mark.parametrize("seed", [0, 1])
def test_env_priority_expert_gets_each_episodes_tiebreak_and_replays(seed: int, monkeypatch):
    from panama.mapf import registry
    from panama.mapf.pibt import plan_pibt_swap_env

    seen: list[np.ndarray] = []

    def spy(grid, starts, goals, **kwargs):
        seen.append(np.asarray(kwargs["tiebreak"]))
        return plan_pibt_swap_env(grid, starts, goals, **kwargs)

    monkeypatch.setitem(registry._REGISTRY, "pibt_swap_env", spy)
    four = dataclasses.replace(RANDOM, num_agents=4)
    # expert_rollouts raises if the env ever leaves the plan, so returning is the replay check
    _, stats = expert_rollouts(four, "pibt_swap_env", episodes=5, seed=seed, batch=4)
    assert stats["episodes"] == 5 and len(seen) == 5 + stats["unsolved"]
    for tiebreak in seen:
        assert sorted(tiebreak.tolist()) == [0, 1, 2, 3]
    assert len({tuple(t.tolist()) for t in seen}) > 1  # the episodes' own draws, not 0..N-1
