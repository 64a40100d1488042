"""Expert demonstrations for DQfD: the project's planners, executed step by step in PanamaEnv.

The instances come from a ``PanamaEnv`` built from the stage's own ``EnvConfig``, so they are
the training distribution (same generator, map family, starts and goals); the planner's paths
become actions that the env steps (``panama.training.dqfd.replay``), so every observation,
reward and flag is the env's own. This module holds the ``demos`` config and
:func:`expert_rollouts`, which plans and replays a stream of env batches.

The result has the layout of ``env.rollout(..., break_when_any_done=False)`` for a bare
PanamaEnv, ``[E, T]`` with E solved episodes and T the longest episode, plus ``"mask"`` (E, T)
bool for the steps that exist. Steps past an episode's terminal step are zeros (done flags
False), like TorchRL's ``split_trajectories`` padding; ``transitions.per_agent_transitions``
reads the mask.

Recovery demonstrations (``start_policy``): each row may first play a pretrained policy
greedily from its reset, for a random number of steps or until it deadlocks
(``panama.training.dqfd.starts``); the planner then plans from the configuration reached and
the replay starts there through ``PanamaEnv.set_state`` (a new episode: t = 0, first-arrival
flags cleared). Only the expert part is returned; a row the policy solves first becomes an
ordinary demonstration from its reset.

The planners live in ``panama.mapf`` (below training); they are imported
lazily, only when demonstrations are made or a planner name is checked.

Cost: the PIBT planners take about a millisecond per instance, so the time is env stepping
and copying: under a second for 256 two-agent episodes on random-32-32-10, several seconds for
256 eight-agent warehouse episodes, whose float32 result holds about 3.5 GB (observations at t
and t+1, padding included) before the buffer's compact encoding. Make them with one torch
thread on a busy few-core machine (mid-sized copies stall with two). ``lacam_net`` (the
network-on ``auto``) refines until ``time_limit_s``, so 1,024 episodes cost minutes at 1 s.
Measurements: docs/experiments/2026-12-14-defaults-ablations.md.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModuleBase

from panama.env import EnvConfig, make_env
from panama.training.dqfd.replay import PlanBatch, path_actions, plan_batch, replay_plans
from panama.training.dqfd.starts import DEADLOCK_STEPS, EpisodeStarts, policy_starts, start_range
from panama.training.progress import BAR_FORMAT
from panama.training.transitions import MASK  # (E, T) bool: the step exists
from panama.utils.validate import require_bool, require_in, require_int, require_number

AUTO = "auto"
# "auto" planners: with the network off, PIBT+swap ordered by the env's own dynamic priorities
# (pibt_swap_env): who yields in a demonstration is then what the observation shows (the
# intentions channel marks higher-priority agents), where PIBT's elapsed-time priorities often
# make the agent the env ranks higher give way; imitating it roughly doubles greedy success
# after pretraining on the room stages. It leaves a few instances in a thousand unsolved
# (dynamic priorities can livelock). With the network on, LaCAM* with SINR tie-breaks:
# pibt_net (no swap technique) leaves 1-2% of the warehouse N=8 instances unsolved, the hardest
# ones, and dropping them would bias the demonstrations towards easy episodes.
AUTO_PLANNER = {False: "pibt_swap_env", True: "lacam_net"}
# Give up after this many env batches per batch that would suffice if every row were solved.
_MAX_BATCH_FACTOR = 4


@dataclass
class DemoConfig:
    """Demonstrations and the DQfD knobs (``demos`` config group).

    Attributes:
        enabled: make demonstrations at the start of every curriculum stage (the default:
            with the design's rewards, pure reinforcement learning does not graduate stage 0
            on a 2-core CPU; ``experiment=paper`` turns it off).
        planner: a planner registry name, or ``auto``: ``pibt_swap_env`` with the network off
            (PIBT+swap ordered by the env's priorities, about a millisecond per instance),
            ``lacam_net`` with it on (the network-aware planner that solves reliably; see
            ``AUTO_PLANNER``).
        episodes: solved expert episodes per stage; 1024 gives ~5x10^4 (stage 0) to ~10^6
            (warehouse, N=8) agent-steps. Fewer are drowned out: at 256 the agent's own data
            soon outnumbers the demonstrations 50:1 and greedy success stops rising below the
            graduation level.
        time_limit_s: per-instance limit of anytime planners (LaCAM* refines until then); the
            one-shot PIBT variants finish far sooner.
        seed: seed of the demonstration envs and planners (stage k adds its own offset, so the
            instances differ from the training workers' and the evaluation's).
        margin: the large-margin l(a_E, a) for a != a_E in J_E = max_a [Q(s, a) + l(a_E, a)] -
            Q(s, a_E); 0.8 is DQfD's value (rewards here are of the same order).
        margin_weight: lambda, the weight of J_E in the loss (DQfD uses 1.0).
        priority_bonus: eps_d added to demonstration priorities so they keep being replayed
            once their TD error is small (DQfD's demonstration bonus, same order as |delta|).
        pretrain_updates: learning steps on demonstrations alone before epsilon-greedy
            collection starts, per stage; 3000 (batch 256) bring imitation alone close to stage
            0's graduation level.
        recovery_episodes: after pretraining, this many more expert episodes that start where
            the pretrained greedy policy leaves a stage instance (after a random number of its
            steps, or as soon as it deadlocks): the planner shows the way out of states the
            planner itself never visits (DAgger's covariate shift). 0 = off.
        recovery_updates: learning steps on all demonstrations after the recovery episodes are
            added, before collection starts.
        max_agent_steps: stop making a stage's demonstrations (its own, recovery and
            rehearsal each) once this many expert transitions (agent-steps) are stored; 0 = no
            cap. With tens of agents, ``episodes`` episodes are millions of transitions, more
            than the buffer holds next to the agents' own data.
        rehearsal_episodes: at stage k, this many expert episodes of every earlier stage too
            (its map, N and horizon), protected like the stage's own: the buffer is emptied at
            each graduation, so without them a later stage's graduate forgets the earlier
            stages (the warehouse graduate fails the rooms). 0 = off; ``panama`` used 256.
    """

    enabled: bool = True
    planner: str = AUTO
    episodes: int = 1024
    time_limit_s: float = 1.0
    seed: int = 7
    margin: float = 0.8
    margin_weight: float = 1.0
    priority_bonus: float = 1.0
    pretrain_updates: int = 3000
    recovery_episodes: int = 0
    recovery_updates: int = 1000
    max_agent_steps: int = 0
    rehearsal_episodes: int = 0

    def __post_init__(self) -> None:
        require_bool("demos.enabled", self.enabled)
        if self.planner != AUTO:
            from panama.mapf.registry import available_planners

            require_in("demos.planner", self.planner, [AUTO, *available_planners()])
        for name, lo in (("episodes", 1), ("seed", 0), ("pretrain_updates", 0),
                         ("recovery_episodes", 0), ("recovery_updates", 0),
                         ("max_agent_steps", 0), ("rehearsal_episodes", 0)):
            require_int(f"demos.{name}", getattr(self, name), lo)
        for name in ("margin", "margin_weight", "priority_bonus"):
            require_number(f"demos.{name}", getattr(self, name), nonneg=True)
        require_number("demos.time_limit_s", self.time_limit_s, positive=True)


def resolve_planner(planner: str, env_cfg: EnvConfig) -> str:
    """The registry name ``planner`` stands for in this env (``auto`` depends on the network)."""
    return AUTO_PLANNER[env_cfg.network] if planner == AUTO else planner


def expert_rollouts(
    env_cfg: EnvConfig,
    planner: str,
    episodes: int,
    seed: int,
    time_limit_s: float = 1.0,
    batch: int = 64,
    progress: bool = False,
    start_policy: TensorDictModuleBase | None = None,
    start_steps: tuple[int, int] | None = None,
    advance: Callable[[float], None] | None = None,
    start_shield: bool = False,
) -> tuple[TensorDict, dict[str, float | str]]:
    """Plan episodes of ``env_cfg``'s training distribution and replay them in PanamaEnv.

    Two passes over the same seeded episode stream: the first resets the env batch by batch
    and plans its episodes (so the longest episode T is known), the second resets it again
    (same seed, same episodes; checked) and steps the plans, writing each batch straight into
    the ``[E, T]`` result, so memory peaks at the result plus two batches.

    Args:
        env_cfg: the stage's env config (instances come from its own generator).
        planner: a registry name (``resolve_planner`` turns ``auto`` into one).
        episodes: solved episodes to return.
        seed: seed of the env (its map pool and episodes) and of the planners.
        time_limit_s: per-instance limit of anytime planners.
        batch: env rows reset, planned and stepped together.
        progress: show a tqdm bar over the episodes (when ``advance`` is None).
        start_policy: recovery demonstrations: a greedy policy (reads the env's TensorDict,
            writes ``("agents", "action")``, e.g. ``load_policy(...)[0]``) that each row plays
            from its reset before the planner takes over (see ``policy_starts``). None: every
            demonstration starts at a reset, exactly as without this option.
        start_steps: inclusive range the per-row number of policy steps is drawn from (seeded);
            default ``(1, max(1, max_steps // 2))``. Checked, but unused without
            ``start_policy``.
        advance: called with the work done, in episodes: half an episode when it is planned,
            the other half when it is replayed in the env (which of the two takes longer
            depends on the planner), so a caller's bar over ``episodes`` moves evenly.
        start_shield: ``start_policy`` plays through the CS-PIBT shield (the states the
            shielded policy reaches; ``policy_starts``).

    Returns:
        ``(demos, stats)``. ``demos`` is ``[E, T]`` (E = ``episodes`` unless the bounded number
        of tries ran out first, T = the longest episode) in the env's rollout layout plus
        ``"mask"`` (E, T) bool; ``stats`` has ``planner``, ``episodes``, ``transitions``
        (valid steps x N), ``unsolved`` (planned rows dropped), ``planner_s``, ``env_s``,
        ``mean_makespan``, ``recovery_starts`` (returned episodes that start where
        ``start_policy`` left them) and ``deadlock_starts`` (those of them that start in a
        detected deadlock); with ``start_policy`` also ``policy_s`` (the policy's play, a part
        of ``env_s``).

    Raises:
        ValueError: bad ``episodes``, ``batch`` or ``start_steps``.
        RuntimeError: the planner solved none of the instances, or the env diverged from a plan.
    """
    if episodes < 1 or batch < 1:
        raise ValueError(f"episodes and batch must be >= 1, got {episodes} and {batch}")
    lo, hi = start_range(start_steps, env_cfg.max_steps)
    t0 = time.perf_counter()
    env = make_env(env_cfg, batch_size=[min(batch, episodes)], seed=seed)
    env_s, planner_s, policy_s = time.perf_counter() - t0, 0.0, 0.0
    seeds = np.random.default_rng([seed, 1])  # one planner seed per planned instance
    play = np.random.default_rng([seed, 2])  # the policy's steps per row (recovery only)
    plans: list[PlanBatch] = []
    starts: list[EpisodeStarts] = []
    solved = 0
    bar = None
    if progress and advance is None:
        from tqdm import tqdm

        bar = tqdm(total=episodes, desc=f"demonstrations ({planner})", unit="ep",
                   bar_format=BAR_FORMAT)
        advance = bar.update
    for _ in range(_MAX_BATCH_FACTOR * math.ceil(episodes / env.batch_size[0])):
        if solved == episodes:
            break
        t0 = time.perf_counter()
        td = env.reset()
        if start_policy is None:
            starts.append(EpisodeStarts.of(env.state))
        else:
            t1 = time.perf_counter()
            steps = play.integers(lo, hi + 1, size=env.batch_size[0])  # (B,) int64
            starts.append(policy_starts(env, td, start_policy, steps, start_shield))
            policy_s += time.perf_counter() - t1
        t1 = time.perf_counter()
        plans.append(plan_batch(env, planner, episodes - solved, seeds, time_limit_s, starts[-1]))
        planner_s += time.perf_counter() - t1
        env_s += t1 - t0
        solved += len(plans[-1].kept)
        if advance is not None:
            advance(0.5 * len(plans[-1].kept))
    unsolved = sum(p.unsolved for p in plans)
    if not solved:
        raise RuntimeError(
            f"planner {planner!r} solved none of {unsolved} instances of "
            f"{env_cfg.map} (N={env_cfg.num_agents}, max_steps="
            f"{env_cfg.max_steps})"
        )
    length = np.concatenate([p.length[p.kept] for p in plans])  # (E,)
    t0 = time.perf_counter()
    if start_policy is None:
        env.set_seed(seed)  # the same pool and episode stream again
    out, first = None, 0
    with torch.no_grad():
        for plan, start in zip(plans, starts, strict=True):
            # a policy's state is no reset: install it (the first _check_step verifies it)
            td = env.reset() if start_policy is None else start.install(env)
            if len(plan.kept):
                out = replay_plans(env, td, plan, out, first, (solved, int(length.max())))
                first += len(plan.kept)
                if advance is not None:
                    advance(0.5 * len(plan.kept))
    if bar is not None:
        bar.close()
    assert out is not None
    out.set(MASK, torch.arange(out.shape[1]) < torch.from_numpy(length)[:, None])
    env_s += time.perf_counter() - t0
    kept = [(p.kept, s) for p, s in zip(plans, starts, strict=True)]
    recovery = np.concatenate([s.recovery[k] for k, s in kept])  # (E,) bool
    deadlock = np.concatenate([s.deadlock[k] for k, s in kept])  # (E,) bool
    stats: dict[str, float | str] = {
        "planner": planner,
        "episodes": solved,
        "transitions": int(length.sum()) * env_cfg.num_agents,
        "unsolved": unsolved,
        "planner_s": planner_s,
        "env_s": env_s,
        "mean_makespan": float(length.mean()),
        "recovery_starts": int(recovery.sum()),
        "deadlock_starts": int(deadlock.sum()),
    }
    if start_policy is not None:
        stats["policy_s"] = policy_s
    return out, stats


__all__ = [
    "AUTO_PLANNER",
    "DEADLOCK_STEPS",
    "MASK",
    "DemoConfig",
    "expert_rollouts",
    "path_actions",
    "resolve_planner",
]
