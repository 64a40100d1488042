"""Curriculum stages (see docs/training.md), greedy evaluation on held-out seeds, and graduation.

A stage fixes the map family, the number of agents and the episode limit; every other env
setting comes from the base ``env`` config. A new N changes the specs, so each stage gets new
collectors (and a new, empty replay buffer). The policy graduates when its greedy success rate
(epsilon = 0, ``ExplorationType.DETERMINISTIC``) on ``eval_episodes`` held-out episodes reaches
``threshold``. The evaluation env is seeded with ``eval_seed + stage`` at every evaluation, so
each evaluation of a stage sees the same maps and instances, none of which training saw.

Next to it, a held-out evaluation (``heldout_episodes``, seed ``heldout_seed + stage``) plays
MovingAI-style instances (uniform random starts and goals, :func:`heldout_env_config`) on maps
of the stage's family that neither training nor the stage's own evaluation uses: it reports
how the policy does on the instances users evaluate on. Graduation uses only the stage's own
evaluation. Training workers draw their own seeds, and the trainer skips any whose map pool
would share a generator seed with an evaluation env (:func:`evaluation_map_seeds`); seed-free
families (``empty``, ``warehouse``) have a single layout that every env shares.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType, set_exploration_type, step_mdp

from panama import keys
from panama.env import EnvConfig, pool_map_seeds
from panama.utils.validate import require_int, require_range


@dataclass
class StageConfig:
    """One curriculum stage: which episodes the agents train on."""

    name: str = "Random-32x32-2"
    map: str = "random-32-32-10"
    num_agents: int = 2
    max_steps: int = 200


def _paper_stages() -> list[StageConfig]:
    return [
        StageConfig("Random-32x32-2", "random-32-32-10", 2, 200),
        StageConfig("Random-32x32-4", "random-32-32-10", 4, 200),
        StageConfig("Room-32x32-4", "room-32-32-4", 4, 300),
        StageConfig("Room-32x32-6", "room-32-32-4", 6, 300),
        StageConfig("Room-32x32-8", "room-32-32-4", 8, 300),
        StageConfig("Warehouse-161x63-8", "warehouse-10-20-10-2-1", 8, 1000),
    ]


@dataclass
class CurriculumConfig:
    """Stages and graduation (``curriculum`` config group).

    Attributes:
        stages: the stage list, easiest first (default: the six stages of docs/training.md).
        start_stage: index of the first stage to train (a resumed run continues where it was).
        stop_stage: index of the last stage to train (inclusive); -1 = the last stage.
        threshold: graduation when greedy success >= threshold (Gamma_c).
        eval_interval_agent_steps: agent-steps of training between two evaluations.
        eval_episodes: held-out episodes per evaluation (one batched env of that size).
        eval_seed: seed of the evaluation env of stage 0 (stage k uses eval_seed + k).
        heldout_episodes: MovingAI-style held-out episodes per evaluation (uniform random
            starts and goals on maps no other env of the run uses), reported as
            ``eval/heldout_*`` next to the stage's own evaluation and as ``heldout_success`` at
            graduation, which still uses only the stage's own evaluation. 100 like
            ``eval_episodes`` (standard error of a success rate <= 0.05); 0 turns it off.
        heldout_seed: seed of the held-out env of stage 0 (stage k uses heldout_seed + k); its
            range of seeds must not overlap ``eval_seed``'s, else the two would share maps
            (the default is a million away from it).
        max_stage_agent_steps: agent-steps budget of one stage (0 = unlimited).
        advance_on_budget: when a stage's budget runs out without graduation, move on to the
            next stage (True) or end the run (False).
        eval_shield: evaluate each stage also with the CS-PIBT shield over the policy's
            Q-values (the same code path as ``panama_cs``), logged as ``eval/shield_*`` and
            ``eval/heldout_shield_*``, and graduate on the shielded success. With tens of agents
            the shielded policy is how the policy is used; its raw success stays logged.
        shield_stall_steps: the shield's stall fallback (``panama.models.shield``): an agent
            without a new closest approach for this many steps ranks its moves by distance.
    """

    stages: list[StageConfig] = field(default_factory=_paper_stages)
    start_stage: int = 0
    stop_stage: int = -1
    threshold: float = 0.9
    eval_interval_agent_steps: int = 200_000
    eval_episodes: int = 100
    eval_seed: int = 1_000_003
    heldout_episodes: int = 100
    heldout_seed: int = 2_000_003
    max_stage_agent_steps: int = 50_000_000
    advance_on_budget: bool = False
    eval_shield: bool = False
    shield_stall_steps: int = 2

    def __post_init__(self) -> None:
        if not self.stages:
            raise ValueError("curriculum.stages must list at least one stage")
        if not 0 <= self.start_stage <= self.last_stage:
            raise ValueError(
                f"curriculum.start_stage={self.start_stage} must be in [0, {self.last_stage}]"
            )
        require_range("curriculum.threshold", self.threshold, 0.0, 1.0, "(]")
        for name, lo in (("eval_interval_agent_steps", 1), ("eval_episodes", 1),
                         ("heldout_episodes", 0), ("eval_seed", 0), ("heldout_seed", 0),
                         ("shield_stall_steps", 0)):
            require_int(f"curriculum.{name}", getattr(self, name), lo)
        if abs(self.heldout_seed - self.eval_seed) < len(self.stages):
            raise ValueError(
                f"curriculum.heldout_seed={self.heldout_seed} must be at least "
                f"len(stages)={len(self.stages)} away from eval_seed={self.eval_seed}: stage k "
                f"seeds both envs with seed + k, and equal seeds give equal maps"
            )

    @property
    def last_stage(self) -> int:
        """Index of the last stage to train (``stop_stage`` resolved)."""
        last = len(self.stages) - 1
        stop = last if self.stop_stage < 0 else self.stop_stage
        if stop > last:
            raise ValueError(f"curriculum.stop_stage={self.stop_stage} > last stage {last}")
        return stop


def stage_env_config(base: EnvConfig, stage: StageConfig) -> EnvConfig:
    """The env config of ``stage``: ``base`` with the stage's map, N and episode limit."""
    return dataclasses.replace(
        base, map=stage.map, num_agents=stage.num_agents, max_steps=stage.max_steps
    )


def heldout_env_config(stage_env: EnvConfig) -> EnvConfig:
    """The held-out env config of a stage: ``stage_env`` with every episode MovingAI-style."""
    return dataclasses.replace(stage_env, uniform_fraction=1.0)


def evaluation_seeds(cur: CurriculumConfig) -> list[int]:
    """Env seeds of every stage's evaluation envs (the stage's own, then the held-out ones)."""
    stages = range(len(cur.stages))
    heldout = [cur.heldout_seed + k for k in stages] if cur.heldout_episodes else []
    return [cur.eval_seed + k for k in stages] + heldout


def evaluation_map_seeds(cur: CurriculumConfig, pool_size: int) -> frozenset[int]:
    """Generator seeds of every map in an evaluation env's pool, over all stages (a stage's
    family may recur in a later stage, so training avoids every stage's evaluation maps)."""
    return frozenset(m for s in evaluation_seeds(cur) for m in pool_map_seeds(s, pool_size))


def shares_map(reserved: frozenset[int], pool_size: int, env_seed: int) -> bool:
    """Whether an env seeded ``env_seed`` would build a pool map with a seed in ``reserved``."""
    return not reserved.isdisjoint(pool_map_seeds(env_seed, pool_size))


@torch.no_grad()
def greedy_evaluation(
    policy: TensorDictModuleBase,
    env: EnvBase,
    seed: int,
    device: torch.device | str = "cpu",
    progress: Callable[[float], None] | None = None,
) -> dict[str, float]:
    """Run the first episode of every env row greedily; mean episode metrics over the rows.

    ``env`` is a batched PanamaEnv ``[E]``; each of its E rows plays one episode (no auto-reset,
    rows that finished early are stepped but ignored). Returns ``success`` (share of episodes
    with all agents on their goals) and the means of the env's other episode metrics.
    ``progress`` is called with the number of episodes that ended at each step.
    """
    env.set_seed(seed)
    td = env.reset()
    rows = env.batch_size.numel()
    final: TensorDictBase | None = None
    finished = torch.zeros(rows, dtype=torch.bool)
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        for _ in range(env.max_steps):
            td.set(keys.ACTION, policy(td.to(device)).get(keys.ACTION).to(td.device))
            td = env.step(td)
            episode = td.get((keys.NEXT, keys.EPISODE))
            if final is None:
                final = episode.clone()
            new = td.get((keys.NEXT, keys.DONE)).reshape(rows) & ~finished
            final[new] = episode[new]
            finished |= new
            if progress is not None:
                progress(int(new.sum()))
            if finished.all():
                break
            td = step_mdp(td)
    assert final is not None
    return episode_means(final)


class _OnDevice:
    """``policy`` run on ``device`` for a caller whose TensorDicts live on the env's device."""

    def __init__(self, policy: TensorDictModuleBase, device: torch.device | str) -> None:
        self.policy, self.device = policy, device

    def __call__(self, td: TensorDictBase) -> TensorDictBase:
        return self.policy(td.to(self.device)).to(td.device)


def shielded_evaluation(
    policy: TensorDictModuleBase,
    env: EnvBase,
    seed: int,
    device: torch.device | str = "cpu",
    stall_steps: int = 2,
    progress: Callable[[float], None] | None = None,
) -> dict[str, float]:
    """:func:`greedy_evaluation` with the joint move settled by CS-PIBT over the policy's
    Q-values (``panama.models.shield.CSPIBTShield``, as ``panama_cs`` runs): same episodes,
    same metrics."""
    from panama.models.shield import CSPIBTShield

    shield = CSPIBTShield(_OnDevice(policy, device), env, stall_steps)
    return greedy_evaluation(shield, env, seed, env.device, progress)  # type: ignore[arg-type]


def episode_means(episodes: TensorDictBase) -> dict[str, float]:
    """Mean of every top-level episode metric over the rows, in float64.

    float64 matters at the threshold: 90 successes of 100 average to 0.8999999762 in float32,
    which would fail ``success >= 0.9``.
    """
    return {
        k: float(v.to(torch.float64).mean())
        for k, v in episodes.items(True, True)
        if isinstance(k, str)
    }
