"""Expert demonstrations for DQfD: the project's planners, executed step by step in PanamaEnv.

A demonstration is not a planner's path written into the buffer: the planner's path becomes
per-step actions, and those actions are stepped in a ``PanamaEnv`` built from the stage's own
``EnvConfig``. So the instances are the training distribution (same generator, map family,
starts and goals), and every observation, reward and flag is the env's own. After every step
the env's agent cells must equal the plan's (plans are conflict-free and the env applies the
standard MAPF rules, so they always do; a mismatch raises, it is never papered over).

The result has the layout of ``env.rollout(..., break_when_any_done=False)`` for a bare
PanamaEnv, ``[E, T]`` with E solved episodes and T the longest episode, plus ``"mask"`` (E, T)
bool for the steps that exist. Steps past an episode's terminal step are zeros (done flags
False), like TorchRL's ``split_trajectories`` padding; ``transitions.per_agent_transitions``
reads the mask.

Recovery demonstrations (``start_policy``): a Q-network pretrained on these demonstrations
reaches states the planner never visits, typically static deadlocks (two agents pushing
head-on into each other, an agent pushing into one parked on its goal), and ordinary
demonstrations never show a way out (DAgger's covariate shift). So each row may first play the
policy greedily from its reset for a random number of steps, or until no agent has moved for
``DEADLOCK_STEPS`` steps; the planner then plans from the configuration reached and the replay
starts there through ``PanamaEnv.set_state`` (a new episode: t = 0, first-arrival flags
cleared). Only the expert part is returned; a row the policy solves first becomes an ordinary
demonstration from its reset.

The planners live in ``panama.mapf`` (below training); they are imported lazily, only when
demonstrations are made or a planner name is checked.

Cost (measured once, numba kernels cached, on a 2-core CPU box shared with a training run;
planners take ~1 ms per instance, the time is env stepping and copying):
- random-32-32-10, N=2, 256 episodes, ``pibt_swap``: 0.6 s (mean makespan 22, T = 52).
- warehouse-10-20-10-2-1, N=8, max_steps 1000, 256 episodes, ``pibt_swap``: 5-7 s (mean
  makespan 134, T = 229); the result holds 3.5 GB (float32 spatial observations at t and t+1,
  padding included), the process peaked at 5.8 GB.
- Both with one torch thread. With two threads on that busy box every mid-sized copy stalled
  and the same calls took 6-8 s and ~80 s: make demos with ``torch.set_num_threads(1)`` there.
- ``lacam_net`` (the network-on ``auto``) refines until ``time_limit_s``: 0.3-1 s per instance,
  so minutes for 256 episodes at the default 1 s (0.2 s still solved every instance tried).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.envs.utils import ExplorationType, set_exploration_type, step_mdp

from panama.env import EnvConfig, PanamaEnv, keys, make_env
from panama.env.types import EnvState
from panama.maps import ACTION_DELTAS
from panama.training.transitions import MASK  # (E, T) bool: the step exists

AUTO = "auto"
# "auto" planners: with the network off, PIBT+swap ordered by the env's own dynamic priorities
# (pibt_swap_env): who yields in a demonstration is then what the observation shows (the
# intentions channel marks higher-priority agents). Imitation alone solved 0.77 of the Room-6
# stage (held-out 0.82) against 0.41 (0.49) with PIBT's elapsed-time priorities, which often
# make the agent the env ranks higher give way. It leaves ~0.4% of Room-6 instances unsolved
# (dynamic priorities can livelock). With the network on, LaCAM* with SINR tie-breaks:
# pibt_net (no swap technique) leaves 1-2% of the warehouse N=8 instances unsolved, the hardest
# ones, and dropping them would bias the demonstrations towards easy episodes.
AUTO_PLANNER = {False: "pibt_swap_env", True: "lacam_net"}
# A row whose agents all stood still this many consecutive steps is deadlocked: take its state.
DEADLOCK_STEPS = 3
# Planners that take the episode's tie-break permutation and order agents by the env's rule.
ENV_PRIORITY_PLANNERS = frozenset({"pibt_swap_env"})
# Give up after this many env batches per batch that would suffice if every row were solved.
_MAX_BATCH_FACTOR = 4
# (drow + 1) * 3 + (dcol + 1) -> action, -1 for moves that are not one of the five actions
_ACTION_OF_CODE = np.full(9, -1, dtype=np.int64)
_ACTION_OF_CODE[(ACTION_DELTAS[:, 0] + 1) * 3 + ACTION_DELTAS[:, 1] + 1] = np.arange(5)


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
            (warehouse, N=8) agent-steps. With 256, stage 0 plateaued at 0.5-0.8 greedy success
            once the agent's own data outnumbered the demonstrations 50:1 (docs/training.md).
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
            collection starts, per stage; after 3000 (batch 256) the greedy policy solved 0.87
            of the stage-0 evaluation by imitation alone.
        recovery_episodes: after pretraining, this many more expert episodes that start where
            the pretrained greedy policy leaves a stage instance (after a random number of its
            steps, or as soon as it deadlocks): the planner shows the way out of states the
            planner itself never visits (DAgger's covariate shift). 0 = off.
        recovery_updates: learning steps on all demonstrations after the recovery episodes are
            added, before collection starts.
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

    def __post_init__(self) -> None:
        if not isinstance(self.enabled, bool):
            raise ValueError(f"demos.enabled must be a bool, got {self.enabled!r}")
        if self.planner != AUTO:
            from panama.mapf.registry import available_planners

            if self.planner not in available_planners():
                raise ValueError(
                    f"demos.planner must be 'auto' or one of "
                    f"{available_planners()}, got {self.planner!r}"
                )
        for name, lo in (("episodes", 1), ("seed", 0), ("pretrain_updates", 0),
                         ("recovery_episodes", 0), ("recovery_updates", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < lo:
                raise ValueError(f"demos.{name} must be an int >= {lo}, got {value!r}")
        for name in ("time_limit_s", "margin", "margin_weight", "priority_bonus"):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not (math.isfinite(value) and value >= 0)
            ):
                raise ValueError(f"demos.{name} must be a finite number >= 0, got {value!r}")
        if self.time_limit_s <= 0:
            raise ValueError(f"demos.time_limit_s must be > 0, got {self.time_limit_s}")


def resolve_planner(planner: str, env_cfg: EnvConfig) -> str:
    """The registry name ``planner`` stands for in this env (``auto`` depends on the network)."""
    return AUTO_PLANNER[env_cfg.network] if planner == AUTO else planner


def path_actions(paths: np.ndarray) -> np.ndarray:
    """Actions that follow planned paths: (..., T+1, N, 2) (row, col) -> (..., T, N) int64.

    Raises ValueError naming the first step and agent whose move is not one of the five actions.
    """
    paths = np.asarray(paths, dtype=np.int64)
    delta = np.diff(paths, axis=-3)  # (..., T, N, 2)
    code = (np.clip(delta[..., 0], -2, 2) + 1) * 3 + np.clip(delta[..., 1], -2, 2) + 1
    bad = (np.abs(delta) > 1).any(-1)
    actions = _ACTION_OF_CODE[np.where(bad, 0, code)]  # (..., T, N)
    bad |= actions < 0
    if bad.any():
        *lead, t, agent = np.argwhere(bad)[0].tolist()
        raise ValueError(
            f"path {tuple(lead)} agent {agent} moves by {delta[tuple(lead)][t, agent]}"
            f" at step {t + 1}: not a grid action"
        )
    return actions


@dataclass
class _Starts:
    """Where the episodes of one env batch start: their resets, or where a policy left them.

    Attributes:
        cell: (B, N) int64 flat start cells.
        goal: (B, N) int64 flat goal cells.
        tiebreak: (B, N) int64 the episodes' own tie-break permutations (kept on replay, so
            the env resolves conflicts as it did while the policy played).
        map_id: (B,) int64 pool map of each row.
        recovery: (B,) bool the row starts where the policy left it (else at its reset).
        deadlock: (B,) bool ... because no agent had moved for ``DEADLOCK_STEPS`` steps.
    """

    cell: np.ndarray
    goal: np.ndarray
    tiebreak: np.ndarray
    map_id: np.ndarray
    recovery: np.ndarray
    deadlock: np.ndarray

    @classmethod
    def of(cls, state: EnvState) -> _Starts:
        """The env's current configuration (copied: the env replaces its tensors later)."""
        b = state.cell.shape[0]
        return cls(
            cell=state.cell.cpu().numpy().copy(),
            goal=state.goal.cpu().numpy().copy(),
            tiebreak=state.tiebreak.cpu().numpy().copy(),
            map_id=state.map_id.cpu().numpy().copy(),
            recovery=np.zeros(b, dtype=bool),
            deadlock=np.zeros(b, dtype=bool),
        )

    def install(self, env: PanamaEnv) -> TensorDictBase:
        """Start every row's episode here (one ``set_state`` per pool map); the reset td."""
        w = env.width
        starts = np.stack(np.divmod(self.cell, w), -1)  # (B, N, 2) int64
        goals = np.stack(np.divmod(self.goal, w), -1)  # (B, N, 2) int64
        td = None
        for m in np.unique(self.map_id).tolist():
            rows = np.flatnonzero(self.map_id == m)
            td = env.set_state(
                starts[rows], goals[rows], self.tiebreak[rows], rows.tolist(), map_index=m
            )
        assert td is not None
        return td  # set_state's output covers every row, whatever rows it set


@dataclass
class _Batch:
    """The plans of one env reset of B rows, padded to the batch's longest episode T.

    Attributes:
        pos: (B, T+1, N, 2) int64 planned cells; unplanned/unsolved rows stay at their start.
        goal: (B, N) int64 flat goal cells of the env's episodes (to recognise them on replay).
        length: (B,) int64 steps until all agents first stand on their goals, 0 = not replayed.
        unsolved: planned rows the planner did not solve within max_steps.
    """

    pos: np.ndarray
    goal: np.ndarray
    length: np.ndarray
    unsolved: int

    @property
    def kept(self) -> np.ndarray:
        """(E_b,) int64 the rows that are replayed, in order."""
        return np.flatnonzero(self.length)


def _plan_batch(
    env: PanamaEnv,
    planner: str,
    need: int,
    seeds: np.random.Generator,
    time_limit_s: float,
    start: _Starts,
) -> _Batch:
    """Plan the episodes starting at ``start`` on the env's maps, row by row, until ``need``
    are solved."""
    from panama.mapf.registry import get_planner

    plan_fn, w = get_planner(planner), env.width
    goal = start.goal  # (B, N) int64 flat
    starts = np.stack(np.divmod(start.cell, w), -1)  # (B, N, 2) int64
    goals = np.stack(np.divmod(goal, w), -1)  # (B, N, 2) int64
    map_ids = start.map_id  # (B,)
    pool = env.pool
    sinr = None if env.links is None else env.links.exposed.cpu().numpy()  # (P, H, W) float32
    plans: dict[int, np.ndarray] = {}
    unsolved = 0
    for r, m in enumerate(map_ids.tolist()):
        if len(plans) == need:
            break
        extra = {"tiebreak": start.tiebreak[r]} if planner in ENV_PRIORITY_PLANNERS else {}
        res = plan_fn(
            pool[m],
            starts[r],
            goals[r],
            time_limit_s=time_limit_s,
            seed=int(seeds.integers(2**31 - 1)),
            max_steps=env.max_steps,
            sinr=None if sinr is None else sinr[m],
            **extra,
        )
        paths = np.asarray(res.paths, dtype=np.int64)  # (T+1, N, 2)
        on_goal = (paths == goals[r]).all(-1).all(-1)  # (T+1,)
        if res.solved and on_goal[-1] and res.makespan <= env.max_steps:
            plans[r] = paths[: int(on_goal.argmax()) + 1]  # the env ends at the first arrival
        else:
            unsolved += 1
    length = np.zeros(len(map_ids), dtype=np.int64)
    for r, paths in plans.items():
        length[r] = max(1, len(paths) - 1)  # agents that start on their goals take one stay
    pos = np.repeat(starts[:, None], int(length.max(initial=0)) + 1, axis=1)  # (B, T+1, N, 2)
    for r, paths in plans.items():
        pos[r, : len(paths)] = paths
        pos[r, len(paths) :] = paths[-1]  # finished agents stay
    return _Batch(pos, goal, length, unsolved)


def _next_step(env: PanamaEnv, td: TensorDictBase) -> TensorDictBase:
    """The next step's input: ``("next", ...)`` moved up, the env's other root keys kept."""
    return step_mdp(
        td,
        keep_other=True,
        exclude_action=True,
        reward_keys=env.reward_keys,
        done_keys=env.done_keys,
        action_keys=env.action_keys,
    )


def _greedy_action(policy: TensorDictModuleBase, td: TensorDictBase) -> torch.Tensor:
    """(B, N) int64 the policy's action, computed on the policy's device (a learner's policy may
    sit on a GPU while the demonstration env runs on the CPU)."""
    param = next(iter(policy.parameters()), None)
    if param is None or param.device == td.device:
        return policy(td).get(keys.ACTION)
    return policy(td.to(param.device)).get(keys.ACTION).to(td.device)


def _policy_starts(
    env: PanamaEnv, td: TensorDictBase, policy: TensorDictModuleBase, steps: np.ndarray
) -> _Starts:
    """Play ``policy`` greedily from the reset ``td``; where each row then starts its demo.

    Row r takes the configuration after ``steps[r]`` steps, or earlier, as soon as none of its
    agents has moved for ``DEADLOCK_STEPS`` consecutive steps (a deadlock the policy would
    never leave). A row whose agents all stand on their goals by then keeps its reset
    configuration: an ordinary demonstration rather than an already solved one.
    """
    start = _Starts.of(env.state)
    b = len(steps)
    taken = np.zeros(b, dtype=bool)  # (B,) the row's start is decided
    still = np.zeros(b, dtype=np.int64)  # (B,) consecutive steps no agent of the row moved
    cell = start.cell.copy()  # (B, N) int64 flat, before the step
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        for t in range(1, int(steps.max()) + 1):
            td.set(keys.ACTION, _greedy_action(policy, td))
            td = env.step(td)
            new = env.state.cell.cpu().numpy()  # (B, N) int64 flat
            still = np.where((new != cell).any(1), 0, still + 1)
            solved = env.state.on_goal.all(-1).cpu().numpy()  # (B,) bool
            stuck = ~taken & ~solved & (still >= DEADLOCK_STEPS)
            take = ~taken & ~solved & (stuck | (t == steps))
            start.cell[take] = new[take]
            start.recovery |= take
            start.deadlock |= stuck
            taken |= take | solved
            if taken.all():
                break
            cell = new
            td = _next_step(env, td)
    return start


def _start_range(start_steps: tuple[int, int] | None, max_steps: int) -> tuple[int, int]:
    """The checked ``start_steps`` (default: the first half of an episode)."""
    if start_steps is None:
        return 1, max(1, max_steps // 2)
    ok = isinstance(start_steps, tuple | list) and len(start_steps) == 2
    ok = ok and all(isinstance(v, int) and not isinstance(v, bool) for v in start_steps)
    if not ok or not 1 <= start_steps[0] <= start_steps[1] <= max_steps:
        raise ValueError(
            f"start_steps must be two ints lo, hi with 1 <= lo <= hi <= max_steps "
            f"({max_steps}), got {start_steps!r}"
        )
    return int(start_steps[0]), int(start_steps[1])


def _check_step(env: PanamaEnv, plan: _Batch, t: int, first: int) -> None:
    """Raise if, after step t, a replayed row's agents are not on the plan's cells."""
    live = (plan.length >= t) & (plan.length > 0)  # (B,) replayed rows whose step t exists
    cell = env.state.cell.cpu().numpy()  # (B, N) int64 flat
    expect = plan.pos[:, t, :, 0] * env.width + plan.pos[:, t, :, 1]  # (B, N) int64
    wrong = (cell != expect) & live[:, None]
    if t == 0:  # the replay's reset must give the planned episodes back
        wrong |= (env.state.goal.cpu().numpy() != plan.goal) & live[:, None]
    if wrong.any():
        r, a = np.argwhere(wrong)[0].tolist()
        e = first + int(np.searchsorted(plan.kept, r))
        raise RuntimeError(
            f"demonstration diverged from its plan: env row {r} (episode {e}), step {t}, agent "
            f"{a}: env at {divmod(int(cell[r, a]), env.width)}, plan at "
            f"{tuple(plan.pos[r, t, a].tolist())}"
        )


def _replay(
    env: PanamaEnv,
    td: TensorDictBase,
    plan: _Batch,
    out: TensorDict | None,
    first: int,
    shape: tuple[int, int],
) -> TensorDict:
    """Step the plan's actions from the reset ``td``; write the replayed rows into
    ``out[first:first + E_b, :T_b]`` (allocated, zero-filled, from the first batch when None).

    Whole-batch copies (one stack, one write per leaf) rather than per-step ones: on a busy
    machine every mid-sized multi-threaded torch copy can stall for milliseconds.
    """
    actions = torch.from_numpy(path_actions(plan.pos)).to(env.device)  # (B, T_b, N) int64
    frames: list[TensorDictBase] = []
    _check_step(env, plan, 0, first)
    for t in range(actions.shape[1]):
        td.set(keys.ACTION, actions[:, t])
        td = env.step(td)
        _check_step(env, plan, t + 1, first)
        frames.append(td)
        td = _next_step(env, td)
    steps: TensorDictBase = torch.stack(frames, dim=1)  # [B, T_b]
    del frames
    kept = torch.from_numpy(plan.kept)  # (E_b,)
    if len(kept) < steps.shape[0]:
        steps = steps[kept]  # [E_b, T_b]
    length = torch.from_numpy(plan.length)[kept]  # (E_b,)
    t_idx = torch.arange(steps.shape[1])
    mask = t_idx < length[:, None]  # (E_b, T_b) bool
    ended = steps.get(("next", keys.TERMINATED)).squeeze(-1).cpu() & mask  # (E_b, T_b) bool
    wrong = (ended != (t_idx == length[:, None] - 1)).any(1).nonzero().flatten()
    if len(wrong):
        e = int(wrong[0])
        raise RuntimeError(
            f"episode {first + e}: the env's termination does not match the "
            f"plan's makespan {int(length[e])}"
        )
    steps.masked_fill_(~mask.to(steps.device), 0)  # steps after the terminal one are padding
    if out is None:  # the rollout layout, read from the env's own output
        out = steps[0, 0].expand(*shape).clone().zero_()
    out[first : first + len(kept), : steps.shape[1]] = steps
    return out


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
        progress: show a tqdm bar over solved episodes.
        start_policy: recovery demonstrations: a greedy policy (reads the env's TensorDict,
            writes ``("agents", "action")``, e.g. ``load_policy(...)[0]``) that each row plays
            from its reset before the planner takes over (see ``_policy_starts``). None: every
            demonstration starts at a reset, exactly as without this option.
        start_steps: inclusive range the per-row number of policy steps is drawn from (seeded);
            default ``(1, max(1, max_steps // 2))``. Checked, but unused without
            ``start_policy``.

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
    lo, hi = _start_range(start_steps, env_cfg.max_steps)
    t0 = time.perf_counter()
    env = make_env(env_cfg, batch_size=[min(batch, episodes)], seed=seed)
    env_s, planner_s, policy_s = time.perf_counter() - t0, 0.0, 0.0
    seeds = np.random.default_rng([seed, 1])  # one planner seed per planned instance
    play = np.random.default_rng([seed, 2])  # the policy's steps per row (recovery only)
    plans: list[_Batch] = []
    starts: list[_Starts] = []
    solved = 0
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=episodes, desc=f"demos ({planner})", unit="ep")
    for _ in range(_MAX_BATCH_FACTOR * math.ceil(episodes / env.batch_size[0])):
        if solved == episodes:
            break
        t0 = time.perf_counter()
        td = env.reset()
        if start_policy is None:
            starts.append(_Starts.of(env.state))
        else:
            t1 = time.perf_counter()
            steps = play.integers(lo, hi + 1, size=env.batch_size[0])  # (B,) int64
            starts.append(_policy_starts(env, td, start_policy, steps))
            policy_s += time.perf_counter() - t1
        t1 = time.perf_counter()
        plans.append(_plan_batch(env, planner, episodes - solved, seeds, time_limit_s, starts[-1]))
        planner_s += time.perf_counter() - t1
        env_s += t1 - t0
        solved += len(plans[-1].kept)
        if bar is not None:
            bar.update(len(plans[-1].kept))
    if bar is not None:
        bar.close()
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
                out = _replay(env, td, plan, out, first, (solved, int(length.max())))
                first += len(plan.kept)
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
