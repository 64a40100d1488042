"""Where demonstrations start: the env's resets, or where a pretrained policy leaves them.

Recovery demonstrations: a Q-network pretrained on demonstrations reaches states the planner
never visits, typically static deadlocks (two agents pushing head-on into each other, an agent
pushing into one parked on its goal), and ordinary demonstrations never show a way out (DAgger's
covariate shift). So each row may first play the policy greedily from its reset for a random
number of steps, or until no agent has moved for ``DEADLOCK_STEPS`` steps; the planner then
plans from the configuration reached (``panama.training.dqfd.replay``) and the replay starts
there through ``PanamaEnv.set_state``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.envs.utils import ExplorationType, set_exploration_type, step_mdp

from panama import keys
from panama.env import PanamaEnv
from panama.env.types import EnvState

# A row whose agents all stood still this many consecutive steps is deadlocked: take its state.
DEADLOCK_STEPS = 3


@dataclass
class EpisodeStarts:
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
    def of(cls, state: EnvState) -> EpisodeStarts:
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


def next_step(env: PanamaEnv, td: TensorDictBase) -> TensorDictBase:
    """The next step's input: ``("next", ...)`` moved up, the env's other root keys kept."""
    return step_mdp(
        td,
        keep_other=True,
        exclude_action=True,
        reward_keys=env.reward_keys,
        done_keys=env.done_keys,
        action_keys=env.action_keys,
    )


def greedy_action(policy: TensorDictModuleBase, td: TensorDictBase) -> torch.Tensor:
    """(B, N) int64 the policy's action, computed on the policy's device (a learner's policy may
    sit on a GPU while the demonstration env runs on the CPU)."""
    param = next(iter(policy.parameters()), None)
    if param is None or param.device == td.device:
        return policy(td).get(keys.ACTION)
    return policy(td.to(param.device)).get(keys.ACTION).to(td.device)


def policy_starts(
    env: PanamaEnv,
    td: TensorDictBase,
    policy: TensorDictModuleBase,
    steps: np.ndarray,
    shield: bool = False,
) -> EpisodeStarts:
    """Play ``policy`` greedily from the reset ``td``; where each row then starts its demo.

    Row r takes the configuration after ``steps[r]`` steps, or earlier, as soon as none of its
    agents has moved for ``DEADLOCK_STEPS`` consecutive steps (a deadlock the policy would
    never leave). A row whose agents all stand on their goals by then keeps its reset
    configuration: an ordinary demonstration rather than an already solved one. ``shield``:
    the policy's moves go through the CS-PIBT shield (as ``panama_cs`` runs), so the starts
    are the states the shielded policy reaches and stalls in.
    """
    if shield:
        from panama.models.shield import CSPIBTShield

        shielded = CSPIBTShield(policy, env)

        def act(td: TensorDictBase) -> torch.Tensor:
            return shielded(td).get(keys.ACTION)
    else:

        def act(td: TensorDictBase) -> torch.Tensor:
            return greedy_action(policy, td)

    start = EpisodeStarts.of(env.state)
    b = len(steps)
    taken = np.zeros(b, dtype=bool)  # (B,) the row's start is decided
    still = np.zeros(b, dtype=np.int64)  # (B,) consecutive steps no agent of the row moved
    cell = start.cell.copy()  # (B, N) int64 flat, before the step
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        for t in range(1, int(steps.max()) + 1):
            td.set(keys.ACTION, act(td))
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
            td = next_step(env, td)
    return start


def start_range(start_steps: tuple[int, int] | None, max_steps: int) -> tuple[int, int]:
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


__all__ = [
    "DEADLOCK_STEPS",
    "EpisodeStarts",
    "greedy_action",
    "next_step",
    "policy_starts",
    "start_range",
]
