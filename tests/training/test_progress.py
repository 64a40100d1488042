"""Every long phase of a run is announced: the run's bar names its stage and phase, and the
demonstrations, pretraining and evaluation rounds each get a labelled bar with its total."""

from __future__ import annotations

from pathlib import Path

from hydra import compose, initialize_config_module
from omegaconf import OmegaConf

import panama.train  # noqa: F401  (registers the train_schema structured config)
from panama.training import Trainer
from panama.training.dqfd.demos import resolve_planner
from panama.training.progress import ProgressEvent, RunProgress
from panama.training.stage_setup import stage_env_config


def compose_train(*overrides: str):
    with initialize_config_module(config_module="panama.conf", version_base="1.3"):
        return OmegaConf.to_object(compose(config_name="config", overrides=list(overrides)))


def test_a_bar_names_its_phase_and_gives_the_run_bar_its_phase_back():
    progress, events = RunProgress(bars=False), []
    progress.hooks.append(events.append)
    progress.stage("stage 3 Room-32x32-6")
    progress.phase("collecting and learning")
    with progress.task("evaluation", 100, "ep") as advance:
        advance(40)  # no bar drawn: the hooks still see the phase
    assert events == [
        ProgressEvent("phase", "stage 3 Room-32x32-6 · collecting and learning"),
        ProgressEvent("phase", "stage 3 Room-32x32-6 · evaluation"),
        ProgressEvent("start", "stage 3 Room-32x32-6 · evaluation", 100, "ep"),
        ProgressEvent("end", "stage 3 Room-32x32-6 · evaluation", 100, "ep"),
        ProgressEvent("phase", "stage 3 Room-32x32-6 · collecting and learning"),
    ]


def test_a_smoke_run_announces_every_phase(tmp_path: Path, capfd):
    cfg = compose_train("experiment=smoke", "logger.backends=[csv]", "logger.progress_bar=true")
    trainer = Trainer(cfg, tmp_path / "run")
    events: list[ProgressEvent] = []
    trainer.logger.bars.hooks.append(events.append)
    trainer.run()
    err = capfd.readouterr().err
    stage = f"stage 0 {cfg.curriculum.stages[0].name}"
    planner = resolve_planner(cfg.demos.planner, stage_env_config(cfg.env, cfg.curriculum.stages[0]))
    d, rows = cfg.demos, cfg.curriculum.eval_episodes
    evaluation = [
        (f"{stage} · evaluation", rows, "ep"),
        (f"{stage} · held-out evaluation", cfg.curriculum.heldout_episodes, "ep"),
    ]
    bars = [(e.label, e.total, e.unit) for e in events if e.kind == "start"]
    dqfd = [
        (f"{stage} · demonstrations ({planner})", d.episodes, "ep"),
        (f"{stage} · pretraining", d.pretrain_updates, "update"),
        *evaluation,
        (f"{stage} · recovery demonstrations ({planner})", d.recovery_episodes, "ep"),
        (f"{stage} · pretraining", d.recovery_updates, "update"),
        *evaluation,
    ]
    assert bars[: len(dqfd)] == dqfd  # then the evaluations during collection
    assert set(bars[len(dqfd) :]) <= set(evaluation)
    phases = [e.label for e in events if e.kind == "phase"]
    collecting = phases.index(f"{stage} · collecting and learning")
    assert phases[collecting - 1] == f"{stage} · starting the collector workers"
    # what a user sees: the run's bar with its phase, and each phase's own bar with its total
    for text in (
        f"{stage} · demonstrations ({planner})",
        f"/{d.episodes} ep",
        f"{stage} · pretraining",
        f"/{d.pretrain_updates} update",
        f"{stage} · evaluation",
        f"/{rows} ep",
        f"{stage} · collecting and learning",
        "agent-step/s",
    ):
        assert text in err, text


def test_expert_episodes_count_half_when_planned_and_half_when_replayed():
    from panama.env import EnvConfig
    from panama.training.dqfd.demos import expert_rollouts

    env_cfg = EnvConfig(map="random-32-32-10", num_agents=2, max_steps=200, map_pool_size=2)
    done: list[float] = []
    demos, stats = expert_rollouts(env_cfg, "pibt_swap", episodes=6, seed=0, batch=4,
                                   advance=done.append)
    assert sum(done) == stats["episodes"] == 6 == demos.shape[0]
    assert done[: len(done) // 2] == [0.5 * 4, 0.5 * 2]  # planned batches, then replayed ones
