"""DQfD's phase before collection: demonstrations into the stage's buffer, then pretraining.

``store_demonstrations`` makes the stage's expert episodes (``panama.training.dqfd.demos``) and
writes them first into the buffer, protected; ``pretrain`` runs learning steps on them alone.
The trainer calls both at the start of a stage and evaluates after each pretraining phase.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import torch
from torchrl._utils import timeit

from panama.env import EnvConfig
from panama.training.config import TrainConfig
from panama.training.dqfd.demos import expert_rollouts, resolve_planner
from panama.training.learner import Learner
from panama.training.progress import RunProgress
from panama.training.run_logger import RunLogger
from panama.training.run_state import StopSignals, TrainState
from panama.training.transitions import per_agent_transitions


@dataclass
class DemoReport:
    """What one call of :func:`store_demonstrations` put into the buffer.

    Attributes:
        planner: the registry planner that made the episodes.
        protected: buffer items now protected (every demonstration of the stage so far).
        added: items this call added.
        totals: ``expert_rollouts`` stats (counts and seconds) summed over the chunks.
    """

    planner: str
    protected: int
    added: int
    totals: dict[str, float] = field(default_factory=dict)


def store_demonstrations(
    rb: Any,
    cfg: TrainConfig,
    env_cfg: EnvConfig,
    k: int,
    start_policy: Any = None,
    chunk_agent_steps: int = 200_000,
    episodes: int | None = None,
    progress: RunProgress | None = None,
    label: str = "demonstrations",
) -> DemoReport:
    """Plan stage ``k``'s instances, replay them in the env, store them first (protected).

    ``start_policy`` given: ``demos.recovery_episodes`` episodes that start where that greedy
    policy leaves an instance (its deadlocks included), instead of ``demos.episodes`` from fresh
    resets (``episodes`` overrides either count). Made in chunks of at most
    ``chunk_agent_steps`` agent-steps (counted at max_steps): observations take ~7 KB per
    agent-step in float32 before the compact encoding, so the whole set is never in memory at
    once. Each chunk's env draws its own map pool. ``progress`` shows a bar over the episodes,
    labelled ``<label> (<planner>)``.
    """
    d, a = cfg.demos, cfg.algo
    recovery = start_policy is not None
    per_episode = env_cfg.max_steps * env_cfg.num_agents
    chunk = max(64, chunk_agent_steps // per_episode)
    planner = resolve_planner(d.planner, env_cfg)
    if episodes is None:
        episodes = d.recovery_episodes if recovery else d.episodes
    totals: dict[str, float] = {}
    before = len(rb)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # the env's small copies stall with 2 threads on a busy box
    bars = progress or RunProgress(bars=False)
    with timeit("demos"), bars.task(f"{label} ({planner})", episodes, "ep") as advance:
        for i, start in enumerate(range(0, episodes, chunk)):
            seed = d.seed + 1009 * k + 100_003 * i + (50_021 if recovery else 0)
            count = min(chunk, episodes - start)
            batch, stats = expert_rollouts(
                env_cfg, planner, count, seed, d.time_limit_s, start_policy=start_policy,
                advance=advance,
            )
            rb.extend(per_agent_transitions(batch, a.n_step, a.gamma, expert=True))
            for name, value in stats.items():  # counts and seconds add up over chunks
                if isinstance(value, int | float) and name != "mean_makespan":
                    totals[name] = totals.get(name, 0.0) + float(value)
            if d.max_agent_steps and len(rb) - before >= d.max_agent_steps:
                break  # the stage's expert budget is spent
        protected = rb.writer.protect()
    torch.set_num_threads(threads)
    return DemoReport(planner, protected, len(rb) - before, totals)


def pretrain(
    learner: Learner,
    rb: Any,
    beta: Any,
    updates: int,
    state: TrainState,
    logger: RunLogger,
    stop: StopSignals,
) -> None:
    """DQfD's pretraining: ``updates`` learning steps on the buffer's demonstrations alone.

    Logged as ``pretrain/*`` every 100 steps, with a bar over the steps (``logger.bars``); a
    stop signal ends it after the current chunk.
    """
    s, chunk = state, 100
    done = 0
    with logger.bars.task("pretraining", updates, "update") as advance:
        while done < updates:
            steps = min(chunk, updates - done)
            with timeit("pretrain"):
                metrics = learner.learn(rb, beta, steps)
            done += steps
            advance(steps)
            s.updates += steps
            s.stage_updates += steps
            s.pretrain_updates += steps
            logger.scalars(
                {f"pretrain/{n.split('/', 1)[1]}": v for n, v in metrics.items()}
                | {"pretrain/updates": float(s.pretrain_updates)},
                step=s.agent_steps,
            )
            if stop.requested:
                return


__all__ = ["DemoReport", "pretrain", "store_demonstrations"]
