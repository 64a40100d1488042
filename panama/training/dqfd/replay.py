"""Planner episodes replayed through the env: plans become actions, the env's outputs the data.

A demonstration is not a planner's path written into the buffer: the planner's path becomes
per-step actions (``path_actions``), and those actions are stepped in the stage's ``PanamaEnv``
(``replay_plans``), so every observation, reward and flag is the env's own. After every step the
env's agent cells must equal the plan's (plans are conflict-free and the env applies the standard
MAPF rules, so they always do; a mismatch raises, it is never papered over).

The planners live in ``panama.mapf`` (below training); they are imported
lazily, only when episodes are planned.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase

from panama import keys
from panama.env import PanamaEnv
from panama.maps import ACTION_DELTAS
from panama.training.dqfd.starts import EpisodeStarts, next_step

# Planners that take the episode's tie-break permutation and order agents by the env's rule.
ENV_PRIORITY_PLANNERS = frozenset({"pibt_swap_env"})
# (drow + 1) * 3 + (dcol + 1) -> action, -1 for moves that are not one of the five actions
_ACTION_OF_CODE = np.full(9, -1, dtype=np.int64)
_ACTION_OF_CODE[(ACTION_DELTAS[:, 0] + 1) * 3 + ACTION_DELTAS[:, 1] + 1] = np.arange(5)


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
class PlanBatch:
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


def plan_batch(
    env: PanamaEnv,
    planner: str,
    need: int,
    seeds: np.random.Generator,
    time_limit_s: float,
    start: EpisodeStarts,
) -> PlanBatch:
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
    return PlanBatch(pos, goal, length, unsolved)


def check_step(env: PanamaEnv, plan: PlanBatch, t: int, first: int) -> None:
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


def replay_plans(
    env: PanamaEnv,
    td: TensorDictBase,
    plan: PlanBatch,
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
    check_step(env, plan, 0, first)
    for t in range(actions.shape[1]):
        td.set(keys.ACTION, actions[:, t])
        td = env.step(td)
        check_step(env, plan, t + 1, first)
        frames.append(td)
        td = next_step(env, td)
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


__all__ = ["ENV_PRIORITY_PLANNERS", "PlanBatch", "check_step", "path_actions", "plan_batch",
           "replay_plans"]
