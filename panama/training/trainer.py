"""The training run: components in TorchRL sota order, then the actor-learner loop per stage.

Order (as in ``sota-implementations/dqn``): model -> loss -> target updater -> optimizer ->
logger (once per run), then per curriculum stage: replay buffer -> evaluation envs ->
demonstrations and pretraining -> collector -> loop. The loop body is
:meth:`Trainer.train_iteration`; evaluation, graduation, logging and checkpoints happen around
it in :meth:`Trainer._after_iteration`. Named timing blocks (``torchrl._utils.timeit``):
``collect`` (waiting for the next batch), ``store``, ``learn``, ``sync``, ``eval``, ``checkpoint``.

The pieces live beside it: ``stage_setup`` (what a stage builds), ``pretraining`` (DQfD's phase
before collection), ``resume`` (what a checkpoint holds and when one is due).
"""

from __future__ import annotations

import logging
import random
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl._utils import timeit
from torchrl.collectors import BaseCollector

from panama.env import EnvConfig
from panama.training import liveness
from panama.training.checkpoint import LAST, initial_weights, observation_shape, save_atomic
from panama.training.collector import close_collector, finished_episodes, push_weights
from panama.training.config import TrainConfig, flat_hparams
from panama.training.curriculum import (
    greedy_evaluation,
    shielded_evaluation,
    stage_env_config,
)
from panama.training.dqfd.pretraining import pretrain, store_demonstrations
from panama.training.learner import Learner
from panama.training.liveness import WorkerFailure
from panama.training.resume import CheckpointClock, read_resume, resume_run, run_payload
from panama.training.run_logger import RunLogger, git_revision
from panama.training.run_state import EpisodeStats, StopSignals, TrainState, resolve_device
from panama.training.stage_setup import (
    StageEnvs,
    check_run,
    make_stage_buffer,
    make_stage_collector,
    make_stage_envs,
)
from panama.training.transitions import per_agent_transitions
from panama.utils.ray_runtime import ray_runtime_if

log = logging.getLogger("panama.training")


class Trainer:
    """One training run in ``run_dir`` (Hydra's output dir when started by ``panama.train``)."""

    def __init__(self, cfg: TrainConfig, run_dir: Path | str, resolved_yaml: str = "") -> None:
        self.cfg, self.run_dir = cfg, Path(run_dir)
        check_run(cfg)  # every stage's env, here and before any worker exists
        # a resume is checked before the run dir is touched: a refused one changes nothing there
        self._resume = read_resume(cfg.resume, cfg) if cfg.resume else None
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
        if cfg.init_from and self._resume is None:
            self.learner.start_from(
                initial_weights(cfg.init_from, cfg.model, self.obs, cfg.env.network))
        self.policy = self.learner.policy
        # logger
        self.run_dir.mkdir(parents=True, exist_ok=True)
        (self.run_dir / "git_revision.txt").write_text(git_revision() + "\n")
        if resolved_yaml:
            (self.run_dir / "config.yaml").write_text(resolved_yaml)
        self.logger = RunLogger(cfg.logger, self.run_dir, flat_hparams(cfg), cfg.name, self._wall)
        # per-stage pieces
        self.rb: Any = None
        self.beta: Any = None
        self.collector: BaseCollector | None = None
        self.env_cfg: EnvConfig = stage_env_config(cfg.env, cfg.curriculum.stages[self.state.stage])
        self._beta_state: dict[str, Any] | None = None
        self.episodes = EpisodeStats(cfg.logger.episode_window)
        self.stop = StopSignals()
        self.checkpoint_clock = CheckpointClock(cfg.checkpoint)
        self._t_start = time.monotonic()  # run wall time = state.wall_s (resumed) + since then
        if self._resume is not None:
            self.restore()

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
        ends, workers shut down, ``last.pt`` is written. A second signal stops at once. A
        collector worker that dies or hangs (``panama.training.liveness``) ends the run too:
        ``last.pt`` is written and the error, which then names the command that resumes,
        goes on (exit code 1).
        """
        self.logger.progress(self.cfg.total_agent_steps, self.state.agent_steps)
        with self.stop:
            try:
                self._run_stages()
            except KeyboardInterrupt:
                self.logger.event("interrupted", self.state.agent_steps, stage=self.state.stage)
            except WorkerFailure as exc:  # saved first, so the message can say how to resume
                self.logger.event("worker_failed", self.state.agent_steps,
                                  stage=self.state.stage, error=str(exc))
                close_collector(self.collector)
                self.collector = None
                raise exc.add_resume_hint(self.save(), self.run_dir) from exc.__cause__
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
            if outcome == "budget":  # moving on without graduating: the run's history says so
                self.logger.event("budget_spent", self.state.agent_steps, stage=k,
                                  stage_agent_steps=self.state.stage_agent_steps,
                                  updates=self.state.updates)
            self._next_stage()

    def _next_stage(self) -> None:
        self.state.enter_next_stage()
        self.episodes.new_stage()
        self.env_cfg = stage_env_config(self.cfg.env, self.cfg.curriculum.stages[self.state.stage])

    def _run_stage(self, k: int) -> str:
        """One stage: buffer, evaluation envs, DQfD phase, collector, then the loop."""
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
        self.logger.bars.stage(f"stage {k} {stage.name}")
        if (spent := self._budget_left()) is not None:
            return spent
        self.logger.bars.phase("building the stage's buffer and evaluation envs")
        # replay buffer: new and empty for each stage; beta restarts with it (or continues
        # its schedule when resumed mid-stage)
        self.rb, self.beta = make_stage_buffer(cfg, self.obs, self.run_dir, self._beta_state)
        self._beta_state = None
        envs = make_stage_envs(cfg, self.env_cfg, k)
        if cfg.demos.enabled and (outcome := self._dqfd_phase(k, envs)):
            return outcome
        s.collector_generation += 1
        self.logger.bars.phase("starting the collector workers")
        self.collector = make_stage_collector(
            cfg, self.env_cfg, self.learner.actor, k, s.collector_generation
        )
        self.logger.bars.phase("collecting and learning")
        try:
            batches = liveness.batches(self.collector, cfg.collector.worker_timeout_s)
            while True:
                with timeit("collect"):
                    batch = next(batches)
                metrics = self.train_iteration(batch)
                outcome = self._after_iteration(batch, metrics, envs.own, k, envs.heldout)
                if outcome:
                    return outcome
                if self.stop.requested:
                    return "interrupted"
        finally:
            close_collector(self.collector)
            self.collector = None

    # --------------------------------------------------------------- DQfD before the loop
    def _dqfd_phase(self, k: int, envs: StageEnvs) -> str | None:
        """Demonstrations first (protected), then pretraining, then the stage's evaluation
        (imitation alone may graduate it); with ``demos.recovery_episodes``, DAgger-style
        demonstrations from the pretrained policy's states and more pretraining. A resumed
        stage remakes the same demonstrations and skips the pretraining already done."""
        d, s = self.cfg.demos, self.state
        self.logger.bars.phase("DQfD: demonstrations, then pretraining")
        self._add_demonstrations(k)
        if s.stage_updates < d.pretrain_updates and (
            outcome := self._pretrain_until(d.pretrain_updates, k, envs)
        ):
            return outcome
        recovery_target = d.pretrain_updates + d.recovery_updates
        if d.recovery_episodes and s.stage_updates < recovery_target:
            self._add_demonstrations(k, recovery=True)
            return self._pretrain_until(recovery_target, k, envs)
        return None

    def _add_demonstrations(self, k: int, recovery: bool = False) -> None:
        """Store stage ``k``'s demonstrations (recovery ones start from the current policy)."""
        report = store_demonstrations(
            self.rb, self.cfg, self.env_cfg, k, start_policy=self.policy if recovery else None,
            progress=self.logger.bars,
            label="recovery demonstrations" if recovery else "demonstrations",
        )
        self.state.demo_transitions += report.added
        self.logger.event(
            "recovery_demonstrations" if recovery else "demonstrations",
            self.state.agent_steps, stage=k, planner=report.planner, protected=report.protected,
            **{n: round(v, 2) for n, v in report.totals.items()},
        )
        log.info(
            "stage %d: %d demonstration transitions from %s", k, report.protected, report.planner
        )
        if not recovery and self.cfg.demos.rehearsal_episodes:
            self._rehearse(k)

    def _rehearse(self, k: int) -> None:
        """Demonstrations of every stage before ``k`` (``demos.rehearsal_episodes`` each),
        protected with the stage's own, so what earlier stages taught stays in replay."""
        cfg = self.cfg
        for j in range(k):
            env_j = stage_env_config(cfg.env, cfg.curriculum.stages[j])
            report = store_demonstrations(self.rb, cfg, env_j, j,
                                          episodes=cfg.demos.rehearsal_episodes,
                                          progress=self.logger.bars,
                                          label=f"rehearsal of stage {j}")
            self.state.demo_transitions += report.added
            self.logger.event("rehearsal_demonstrations", self.state.agent_steps, stage=k,
                              of_stage=j, planner=report.planner, protected=report.protected,
                              **{n: round(v, 2) for n, v in report.totals.items()})

    def _pretrain_until(self, stage_updates: int, k: int, envs: StageEnvs) -> str | None:
        """Pretrain up to ``stage_updates`` learning steps in the stage, then evaluate."""
        pretrain(
            self.learner, self.rb, self.beta, stage_updates - self.state.stage_updates,
            self.state, self.logger, self.stop,
        )
        if self.stop.requested:
            return "interrupted"
        return "graduated" if self._evaluate(k, envs.own, envs.heldout) else None

    # ------------------------------------------------------------ around each iteration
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
        """Episode stats, progress, metrics, evaluation, checkpoint after one iteration; the
        stage's outcome (``graduated``, ``budget``, ``total``) when it ends here, else None."""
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
        if self.checkpoint_clock.due(s.agent_steps):
            self.save()
        return self._budget_left()

    def _evaluate(self, k: int, eval_env: Any, heldout_env: Any = None) -> bool:
        """Greedy evaluation of stage ``k`` (and the held-out one); True if it graduates."""
        cfg, s = self.cfg, self.state
        cur = cfg.curriculum
        with timeit("eval"):
            result = self._evaluations(eval_env, cur.eval_seed + k, cur.eval_episodes)
            heldout: dict[str, float] = {}
            if heldout_env is not None:  # reported only; graduation uses the stage's own
                heldout = self._evaluations(
                    heldout_env, cur.heldout_seed + k, cur.heldout_episodes, "held-out"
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
        key = "shield_success" if cur.eval_shield else "success"
        if result[key] >= cur.threshold:
            self._graduate(k, result[key], heldout.get(key))
            return True
        return False

    def _evaluations(
        self, env: Any, seed: int, episodes: int, which: str = ""
    ) -> dict[str, float]:
        """Greedy metrics on ``env``'s ``episodes`` episodes, and with ``curriculum.eval_shield``
        the same episodes under the CS-PIBT shield (``shield_*``); a labelled bar over each."""
        cur, bars = self.cfg.curriculum, self.logger.bars
        label = f"{which} evaluation".strip()
        with bars.task(label, episodes, "ep") as advance:
            out = greedy_evaluation(self.policy, env, seed, self.device, progress=advance)
        if cur.eval_shield:
            with bars.task(f"{label} (shielded)", episodes, "ep") as advance:
                shielded = shielded_evaluation(
                    self.policy, env, seed, self.device, cur.shield_stall_steps, progress=advance
                )
            out |= {f"shield_{n}": v for n, v in shielded.items()}
        return out

    def _log_train(self, metrics: dict[str, float], recent: float) -> None:
        s, episode = self.state, self.episodes.flush()
        wall = self._wall()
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
    def state_dict(self) -> dict[str, Any]:
        """What ``last.pt`` holds (``panama.training.resume.run_payload``)."""
        return run_payload(self.cfg, self.env_cfg, self.learner, self.beta, self.state, self._wall())

    def save(self, path: Path | None = None) -> Path:
        with timeit("checkpoint"):
            out = save_atomic(self.state_dict(), path or self.run_dir / LAST)
        self.checkpoint_clock.mark(self.state.agent_steps)
        return out

    def restore(self) -> None:
        """Continue from the checked checkpoint: weights, optimizer, schedules, counters, stage,
        RNG (``panama.training.resume``)."""
        assert self._resume is not None
        self.state, self._beta_state = resume_run(self._resume, self.learner)
        for note in self._resume.notes:
            log.warning("resume: %s", note)
        self.env_cfg = stage_env_config(self.cfg.env, self.cfg.curriculum.stages[self.state.stage])
        self.checkpoint_clock.mark(self.state.agent_steps)
        self.logger.event(
            "resumed",
            self.state.agent_steps,
            source=str(self._resume.file),
            stage=self.state.stage,
            updates=self.state.updates,
        )


def train(cfg: TrainConfig, run_dir: Path | str, resolved_yaml: str = "") -> TrainState:
    """Build a :class:`Trainer` in ``run_dir`` and run it to the end (``collector=ray``: on the
    Ray cluster of ``cfg.ray``, connected for the whole run and released after it)."""
    with ray_runtime_if(cfg.collector.kind == "ray", cfg.ray):
        return Trainer(cfg, run_dir, resolved_yaml).run()
