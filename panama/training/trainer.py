"""The training run: components in TorchRL sota order, then the actor-learner loop per stage.

Order (as in ``sota-implementations/dqn``): model -> loss -> target updater -> optimizer ->
logger (once per run), then per curriculum stage: replay buffer -> collector -> loop. The loop
body is :meth:`Trainer.train_iteration`; evaluation, graduation, logging and checkpoints happen
around it in :meth:`Trainer._after_iteration`. Named timing blocks (``torchrl._utils.timeit``):
``collect`` (waiting for the next batch), ``store``, ``learn``, ``sync``, ``eval``, ``checkpoint``.
"""

from __future__ import annotations

import logging
import random
import time
from dataclasses import asdict
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl._utils import timeit
from torchrl.collectors import BaseCollector

from panama.env import EnvConfig, make_env
from panama.training.buffer import make_replay_buffer
from panama.training.checkpoint import (
    LAST,
    load_checkpoint,
    model_payload,
    observation_shape,
    rng_state,
    save_atomic,
    set_rng_state,
)
from panama.training.collector import (
    close_collector,
    finished_episodes,
    make_collector,
    push_weights,
    worker_seeds,
)
from panama.training.config import TrainConfig, flat_hparams
from panama.training.curriculum import (
    evaluation_map_seeds,
    greedy_evaluation,
    heldout_env_config,
    shares_map,
    stage_env_config,
)
from panama.training.demos import expert_rollouts, resolve_planner
from panama.training.learner import Learner
from panama.training.run_logger import RunLogger, git_revision
from panama.training.run_state import EpisodeStats, StopSignals, TrainState, resolve_device
from panama.training.transitions import per_agent_transitions

log = logging.getLogger("panama.training")


class Trainer:
    """One training run in ``run_dir`` (Hydra's output dir when started by ``panama.train``)."""

    def __init__(self, cfg: TrainConfig, run_dir: Path | str, resolved_yaml: str = "") -> None:
        self.cfg, self.run_dir = cfg, Path(run_dir)
        timeit.erase()
        random.seed(cfg.seed)
        np.random.seed(cfg.seed)
        torch.manual_seed(cfg.seed)
        if cfg.threads:
            torch.set_num_threads(cfg.threads)
        self.device = resolve_device(cfg.device)
        self.state = TrainState(stage=cfg.curriculum.start_stage)
        self.obs = observation_shape(cfg.env)
        # model, loss, target updater, optimizer (panama.training.learner)
        self.learner = Learner(cfg, self.obs, self.device)
        self.policy = self.learner.policy
        # logger
        self.run_dir.mkdir(parents=True, exist_ok=True)
        (self.run_dir / "git_revision.txt").write_text(git_revision() + "\n")
        if resolved_yaml:
            (self.run_dir / "config.yaml").write_text(resolved_yaml)
        self.logger = RunLogger(cfg.logger, self.run_dir, flat_hparams(cfg), cfg.name)
        # per-stage pieces
        self.rb: Any = None
        self.beta: Any = None
        self.collector: BaseCollector | None = None
        self.env_cfg: EnvConfig = stage_env_config(cfg.env, cfg.curriculum.stages[self.state.stage])
        self._beta_state: dict[str, Any] | None = None
        self.episodes = EpisodeStats(cfg.logger.episode_window)
        self.stop = StopSignals()
        self._last_ckpt = (0, time.monotonic())
        self._t_start = time.monotonic()
        if cfg.resume:
            self.restore(cfg.resume)

    # ------------------------------------------------------------------------- the loop
    def train_iteration(self, batch: TensorDictBase) -> dict[str, float]:
        """Store one collector batch, learn from replay, refresh epsilon and the actors."""
        with timeit("store"):
            a = self.cfg.algo
            transitions = per_agent_transitions(batch, a.n_step, a.gamma)  # (B*T*N,) items
            self.rb.extend(transitions)
        s = self.state
        s.batches += 1
        s.env_steps += batch.numel()
        s.agent_steps += transitions.shape[0]
        s.stage_agent_steps += transitions.shape[0]
        due = self._updates_due(transitions.shape[0])
        with timeit("learn"):
            learned = self.learner.learn(self.rb, self.beta, due)
        s.updates += due
        s.stage_updates += due
        self.learner.set_epsilon(s.agent_steps)
        with timeit("sync"):
            if s.batches % self.cfg.collector.weight_sync_interval == 0:
                push_weights(self.collector, self.learner.actor)
        return learned | {
            "train/updates_in_batch": float(due),
            "train/epsilon": self.learner.epsilon,
            "train/beta": float(self.rb.sampler.beta),
        }

    def _updates_due(self, new_transitions: int) -> int:
        """Learning steps owed for ``new_transitions`` at ``algo.replay_ratio`` (after warm-up)."""
        if len(self.rb) < self.cfg.algo.warmup_transitions:
            return 0
        self.state.update_carry += (
            new_transitions * self.cfg.algo.replay_ratio / self.cfg.algo.batch_size
        )
        due = int(self.state.update_carry)
        self.state.update_carry -= due
        return due

    # ------------------------------------------------------------------------ the stages
    def run(self) -> TrainState:
        """Train stage after stage until the stop stage graduates or a budget runs out.

        SIGINT/SIGTERM (Ctrl-C, a scheduler's kill) ask for a stop: the current iteration
        ends, workers shut down, ``last.pt`` is written. A second signal stops at once.
        """
        self.logger.progress(self.cfg.total_agent_steps, self.state.agent_steps)
        with self.stop:
            try:
                self._run_stages()
            except KeyboardInterrupt:
                self.logger.event("interrupted", self.state.agent_steps, stage=self.state.stage)
            finally:
                close_collector(self.collector)
                self.collector = None
                self.save()
                self.logger.close()
        return self.state

    def _run_stages(self) -> None:
        cur = self.cfg.curriculum
        while True:
            k = self.state.stage
            graduated = any(g["stage"] == k for g in self.state.graduations)
            outcome = "graduated" if graduated else self._run_stage(k)
            if outcome == "interrupted":
                self.logger.event("interrupted", self.state.agent_steps, stage=k)
                return
            advance = outcome == "graduated" or (outcome == "budget" and cur.advance_on_budget)
            if not advance or k >= cur.last_stage:
                self.logger.event("run_end", self.state.agent_steps, reason=outcome, stage=k)
                return
            self._next_stage()

    def _next_stage(self) -> None:
        self.state.enter_next_stage()
        self.episodes.new_stage()
        self.env_cfg = stage_env_config(self.cfg.env, self.cfg.curriculum.stages[self.state.stage])

    def _run_stage(self, k: int) -> str:
        cfg, s = self.cfg, self.state
        stage = cfg.curriculum.stages[k]
        self.env_cfg = stage_env_config(cfg.env, stage)
        kind = "stage_resume" if s.stage_agent_steps else "stage_start"
        self.logger.event(
            kind,
            s.agent_steps,
            stage=k,
            name=stage.name,
            map=stage.map,
            num_agents=stage.num_agents,
            max_steps=stage.max_steps,
        )
        self.logger.scalars({"curriculum/stage": float(k)}, step=s.agent_steps)
        if self._budget_left() is not None:
            return self._budget_left()
        # replay buffer: new and empty for each stage; beta restarts with it
        self.rb, self.beta = make_replay_buffer(
            cfg.buffer, cfg.algo.batch_size, self.obs, self.run_dir / "replay"
        )
        if self._beta_state is not None:  # resumed mid-stage: continue the beta schedule
            self.beta.load_state_dict(self._beta_state)
            self.rb.sampler.beta = float(self.beta._step())
            self._beta_state = None
        eval_env = make_env(
            self.env_cfg,
            batch_size=[cfg.curriculum.eval_episodes],
            seed=cfg.curriculum.eval_seed + k,
        )
        heldout_env = None
        if cfg.curriculum.heldout_episodes:  # MovingAI-style instances on maps nobody else uses
            heldout_env = make_env(
                heldout_env_config(self.env_cfg),
                batch_size=[cfg.curriculum.heldout_episodes],
                seed=cfg.curriculum.heldout_seed + k,
            )
        if cfg.demos.enabled:  # DQfD: demonstrations first (protected), then pretraining
            self._add_demonstrations(k)
            if s.stage_updates < cfg.demos.pretrain_updates:
                self._pretrain(cfg.demos.pretrain_updates - s.stage_updates)
                if self.stop.requested:
                    return "interrupted"
                if self._evaluate(k, eval_env, heldout_env):  # imitation alone may suffice
                    return "graduated"
            d = cfg.demos
            if d.recovery_episodes and s.stage_updates < d.pretrain_updates + d.recovery_updates:
                self._add_demonstrations(k, recovery=True)  # DAgger-style: the policy's states
                self._pretrain(d.pretrain_updates + d.recovery_updates - s.stage_updates)
                if self.stop.requested:
                    return "interrupted"
                if self._evaluate(k, eval_env, heldout_env):
                    return "graduated"
        # collector: workers get a copy of the actor; fresh env seeds per (stage, generation),
        # none whose map pool would hold an evaluation map
        s.collector_generation += 1
        pool = self.env_cfg.map_pool_size
        on_eval_map = partial(shares_map, evaluation_map_seeds(cfg.curriculum, pool), pool)
        seeds = worker_seeds(
            cfg.seed, k, s.collector_generation, cfg.collector.num_workers, on_eval_map
        )
        self.collector = make_collector(cfg.collector, self.env_cfg, self.learner.actor, seeds)
        try:
            batches = iter(self.collector)
            while True:
                with timeit("collect"):
                    batch = next(batches)
                metrics = self.train_iteration(batch)
                outcome = self._after_iteration(batch, metrics, eval_env, k, heldout_env)
                if outcome:
                    return outcome
                if self.stop.requested:
                    return "interrupted"
        finally:
            close_collector(self.collector)
            self.collector = None

    def _add_demonstrations(
        self, k: int, recovery: bool = False, chunk_agent_steps: int = 200_000
    ) -> None:
        """Plan stage instances, replay them in the env, store them first (protected).

        ``recovery``: ``demos.recovery_episodes`` episodes that start where the current greedy
        policy leaves an instance (its deadlocks included), instead of ``demos.episodes`` from
        fresh resets. Made in chunks of at most ``chunk_agent_steps`` agent-steps (counted at
        max_steps): observations take ~7 KB per agent-step in float32 before the compact
        encoding, so the whole set is never in memory at once. Each chunk's env draws its own
        map pool.
        """
        d, a = self.cfg.demos, self.cfg.algo
        per_episode = self.env_cfg.max_steps * self.env_cfg.num_agents
        chunk = max(64, chunk_agent_steps // per_episode)
        planner = resolve_planner(d.planner, self.env_cfg)
        episodes = d.recovery_episodes if recovery else d.episodes
        start_policy = self.policy if recovery else None
        totals: dict[str, float] = {}
        before = len(self.rb)
        threads = torch.get_num_threads()
        torch.set_num_threads(1)  # the env's small copies stall with 2 threads on a busy box
        with timeit("demos"):
            for i, start in enumerate(range(0, episodes, chunk)):
                seed = d.seed + 1009 * k + 100_003 * i + (50_021 if recovery else 0)
                count = min(chunk, episodes - start)
                batch, stats = expert_rollouts(
                    self.env_cfg, planner, count, seed, d.time_limit_s, start_policy=start_policy
                )
                self.rb.extend(per_agent_transitions(batch, a.n_step, a.gamma, expert=True))
                for name, value in stats.items():  # counts and seconds add up over chunks
                    if isinstance(value, int | float) and name != "mean_makespan":
                        totals[name] = totals.get(name, 0.0) + float(value)
            protected = self.rb.writer.protect()
        torch.set_num_threads(threads)
        self.state.demo_transitions += len(self.rb) - before
        self.logger.event(
            "recovery_demonstrations" if recovery else "demonstrations",
            self.state.agent_steps, stage=k, planner=planner, protected=protected,
            **{n: round(v, 2) for n, v in totals.items()},
        )
        log.info("stage %d: %d demonstration transitions from %s", k, protected, planner)

    def _pretrain(self, updates: int) -> None:
        """DQfD's pretraining phase: learning steps on the demonstrations alone."""
        s, chunk = self.state, 100
        done = 0
        while done < updates:
            steps = min(chunk, updates - done)
            with timeit("pretrain"):
                metrics = self.learner.learn(self.rb, self.beta, steps)
            done += steps
            s.updates += steps
            s.stage_updates += steps
            s.pretrain_updates += steps
            self.logger.scalars(
                {f"pretrain/{n.split('/', 1)[1]}": v for n, v in metrics.items()}
                | {"pretrain/updates": float(s.pretrain_updates)},
                step=s.agent_steps,
            )
            if self.stop.requested:
                return

    def _budget_left(self) -> str | None:
        """``budget`` / ``total`` when the stage's / run's agent-step budget is spent."""
        cur, s = self.cfg.curriculum, self.state
        if cur.max_stage_agent_steps and s.stage_agent_steps >= cur.max_stage_agent_steps:
            return "budget"
        if self.cfg.total_agent_steps and s.agent_steps >= self.cfg.total_agent_steps:
            return "total"
        return None

    def _after_iteration(
        self,
        batch: TensorDictBase,
        metrics: dict[str, float],
        eval_env: Any,
        k: int,
        heldout_env: Any = None,
    ) -> str | None:
        cfg, s = self.cfg, self.state
        episodes = finished_episodes(batch)
        s.episodes += episodes.shape[0]
        self.episodes.add(episodes)
        recent = self.episodes.recent_success
        self.logger.advance(
            batch.numel() * self.env_cfg.num_agents,
            eps=f"{self.learner.epsilon:.3f}",
            succ=f"{recent:.2f}",
            stage=k,
            upd=s.updates,
        )
        if s.batches % cfg.logger.log_interval_batches == 0:
            self._log_train(metrics, recent)
        if (
            s.stage_agent_steps - s.last_eval_stage_agent_steps
            >= cfg.curriculum.eval_interval_agent_steps
        ):
            s.last_eval_stage_agent_steps = s.stage_agent_steps
            if self._evaluate(k, eval_env, heldout_env):
                return "graduated"
        if self._checkpoint_due():
            self.save()
        return self._budget_left()

    def _evaluate(self, k: int, eval_env: Any, heldout_env: Any = None) -> bool:
        """Greedy evaluation of stage ``k`` (and the held-out one); True if it graduates."""
        cfg, s = self.cfg, self.state
        with timeit("eval"):
            result = greedy_evaluation(
                self.policy, eval_env, cfg.curriculum.eval_seed + k, self.device
            )
            heldout: dict[str, float] = {}
            if heldout_env is not None:  # reported only; graduation uses the stage's own
                heldout = greedy_evaluation(
                    self.policy, heldout_env, cfg.curriculum.heldout_seed + k, self.device
                )
        self.logger.scalars(
            {f"eval/{n}": v for n, v in result.items()}
            | {f"eval/heldout_{n}": v for n, v in heldout.items()}
            | {"eval/stage": float(k), "eval/updates": float(s.stage_updates)},
            step=s.agent_steps,
        )
        log.info(
            "eval stage %d at %d agent-steps: %s; held-out: %s",
            k, s.agent_steps, result, heldout or "off",
        )
        if result["success"] >= cfg.curriculum.threshold:
            self._graduate(k, result["success"], heldout.get("success"))
            return True
        return False

    def _log_train(self, metrics: dict[str, float], recent: float) -> None:
        s, episode = self.state, self.episodes.flush()
        wall = time.monotonic() - self._t_start
        times = timeit.todict(percall=False, prefix="time")
        self.logger.scalars(
            metrics
            | episode
            | times
            | {
                "train/recent_success": recent,
                "train/agent_steps": float(s.agent_steps),
                "train/updates": float(s.updates),
                "train/episodes": float(s.episodes),
                "train/stage": float(s.stage),
                "train/wall_s": wall,
            },
            step=s.agent_steps,
        )

    def _graduate(self, k: int, success: float, heldout_success: float | None = None) -> None:
        s = self.state
        record = {
            "stage": k,
            "name": self.cfg.curriculum.stages[k].name,
            "success": success,
            "heldout_success": heldout_success,  # None when the held-out evaluation is off
            "agent_steps": s.agent_steps,
            "stage_agent_steps": s.stage_agent_steps,
            "updates": s.updates,
            "wall_s": round(self._wall(), 1),
        }
        s.graduations.append(record)
        self.logger.event("graduated", s.agent_steps, **record)
        self.save(self.run_dir / f"stage{k}.pt")

    def _wall(self) -> float:
        return self.state.wall_s + time.monotonic() - self._t_start

    # ----------------------------------------------------------------------- checkpoints
    def _checkpoint_due(self) -> bool:
        c = self.cfg.checkpoint
        steps, t = self._last_ckpt
        by_steps = (
            c.interval_agent_steps and self.state.agent_steps - steps >= c.interval_agent_steps
        )
        by_time = c.interval_minutes and time.monotonic() - t >= 60.0 * c.interval_minutes
        return bool(by_steps or by_time)

    def state_dict(self) -> dict[str, Any]:
        state = asdict(self.state) | {"wall_s": self._wall()}
        return (
            model_payload(self.cfg.model, self.env_cfg)
            | self.learner.state_dict()
            | {
                "beta_scheduler": None if self.beta is None else self.beta.state_dict(),
                "state": state,
                "rng": rng_state(),
                "config": asdict(self.cfg),
            }
        )

    def save(self, path: Path | None = None) -> Path:
        with timeit("checkpoint"):
            out = save_atomic(self.state_dict(), path or self.run_dir / LAST)
        self._last_ckpt = (self.state.agent_steps, time.monotonic())
        return out

    def restore(self, path: str | Path) -> None:
        """Continue from a checkpoint: weights, optimizer, schedules, counters, stage, RNG."""
        payload = load_checkpoint(path)
        self.learner.load_state_dict(payload)
        self.state = TrainState(**payload["state"])
        self._beta_state = payload["beta_scheduler"] if self.state.stage_agent_steps else None
        set_rng_state(payload["rng"])
        self.env_cfg = stage_env_config(self.cfg.env, self.cfg.curriculum.stages[self.state.stage])
        self._last_ckpt = (self.state.agent_steps, time.monotonic())
        self.logger.event(
            "resumed",
            self.state.agent_steps,
            source=str(path),
            stage=self.state.stage,
            updates=self.state.updates,
        )


def train(cfg: TrainConfig, run_dir: Path | str, resolved_yaml: str = "") -> TrainState:
    """Build a :class:`Trainer` in ``run_dir`` and run it to the end."""
    return Trainer(cfg, run_dir, resolved_yaml).run()
