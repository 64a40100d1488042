"""Run policies on instances: picklable jobs, optional spawned workers, checked result rows.

``run_evaluation(cfg, out_dir)`` is the library entry behind ``python -m panama.evaluate``:
instances -> jobs -> (workers) -> rows + solutions -> CSV, summary, paths, plots, animations.
"""

from __future__ import annotations

import concurrent.futures as cf
import logging
import multiprocessing as mp
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from panama.evaluation.config import EvalConfig
from panama.evaluation.instances import Instance, generated_instances, scenario_instances
from panama.evaluation.links import link_stats
from panama.evaluation.metrics import LOWER_BOUND_POLICIES, make_row
from panama.evaluation.policies import POLICY_RUNNERS, resolve_policies
from panama.evaluation.reports import write_outputs
from panama.evaluation.types import EvalRun, LinkStats, Outcome, PolicySpec, ResultRow, Settings
from panama.mapf.types import SavedSolution
from panama.planning import UNREACHABLE, distance_fields

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Job:
    """One unit of work for a worker: a policy on one instance (planners) or a batch (env)."""

    index: int
    policy: PolicySpec
    instances: tuple[Instance, ...]
    settings: Settings
    link_metrics: bool = True


@dataclass
class JobResult:
    index: int
    rows: list[ResultRow]
    solutions: list[SavedSolution]


def build_instances(cfg: EvalConfig) -> list[Instance]:
    """Scenario slices (``scenarios=``) or generated instances (``instances.family=``)."""
    if cfg.scenarios:
        found = scenario_instances(
            cfg.scenarios, cfg.agents, map_path=cfg.map, limit_per_map=cfg.scenario_limit
        )
    else:
        fam = cfg.family or ""
        found = generated_instances(
            fam,
            cfg.agents,
            count=cfg.instances.count,
            seed=cfg.instances.seed,
            swap_fraction=cfg.instances.swap_fraction,
        )
    if not found:
        raise ValueError(f"no instances: no scenario has {min(cfg.agents)} or more agents")
    return found


def _batches(instances: Sequence[Instance], size: int) -> Iterator[tuple[Instance, ...]]:
    """Same-map (by content), same-N groups of at most ``size`` instances (one env per batch)."""
    groups: dict[tuple[str, int], list[Instance]] = {}
    for inst in instances:
        groups.setdefault((inst.grid().content_hash, inst.num_agents), []).append(inst)
    for group in groups.values():
        for k in range(0, len(group), size):
            yield tuple(group[k : k + size])


def make_jobs(
    cfg: EvalConfig, instances: Sequence[Instance], policies: Sequence[PolicySpec]
) -> list[Job]:
    """network x seed x policy x instance (batched for env-based policies)."""
    jobs: list[Job] = []
    for network in cfg.network:
        for seed in cfg.seeds:
            settings = Settings(
                cfg.max_steps, float(cfg.time_limit_s), seed, network, cfg.wireless_seed, cfg.device
            )
            for spec in policies:
                chunks = (
                    _batches(instances, cfg.rollout_batch)
                    if spec.batched
                    else ((inst,) for inst in instances)
                )
                for chunk in chunks:
                    jobs.append(Job(len(jobs), spec, chunk, settings, cfg.link_metrics))
    return jobs


def _soc_lower_bound(inst: Instance) -> int:
    fields = distance_fields(inst.grid(), inst.goals)  # (N, H, W) int32
    d = fields[np.arange(inst.num_agents), inst.starts[:, 0], inst.starts[:, 1]]
    return int(np.where(d == UNREACHABLE, 0, d).sum())


def outcome_to_row(
    inst: Instance,
    spec: PolicySpec,
    settings: Settings,
    outcome: Outcome,
    *,
    link_metrics: bool = True,
) -> tuple[ResultRow, SavedSolution]:
    """The validation path every solution goes through: check, measure, name it."""
    grid = inst.grid()
    paths = np.asarray(outcome.paths, dtype=np.int64)
    links = (
        link_stats(grid, paths, settings.wireless_seed, inst.goals) if link_metrics else LinkStats()
    )
    identity = {
        "map": inst.map_name,
        "scenario": inst.scenario,
        "agents": inst.num_agents,
        "policy": spec.name,
        "network": settings.network,
        "seed": settings.seed,
        "instance": inst.key,
    }
    row = make_row(
        grid=grid,
        starts=inst.starts,
        goals=inst.goals,
        paths=paths,
        identity=identity,
        wall_s=outcome.wall_s,
        first_solution_s=outcome.first_solution_s,
        max_steps=settings.max_steps,
        soc_lower_bound=_soc_lower_bound(inst),
        links=links,
        error=outcome.error,
    )
    meta = {
        "map": inst.map_name,
        "map_source": inst.map_source,
        "map_seed": inst.map_seed,
        "map_hash": grid.content_hash,
        "scenario": inst.scenario,
        "agents": inst.num_agents,
        "policy": spec.name,
        "network": settings.network,
        "seed": settings.seed,
        "solved": row.solved,
        "valid": row.valid,
        "instance": inst.key,
    }
    return row, SavedSolution(meta, paths, inst.starts, inst.goals)


def run_job(job: Job) -> JobResult:
    """Run one job (in this process or a worker): policy -> outcomes -> checked rows."""
    outcomes = POLICY_RUNNERS[job.policy.kind](job.policy, job.instances, job.settings)
    rows, sols = [], []
    for inst, outcome in zip(job.instances, outcomes, strict=True):
        row, sol = outcome_to_row(
            inst, job.policy, job.settings, outcome, link_metrics=job.link_metrics
        )
        rows.append(row)
        sols.append(sol)
    return JobResult(job.index, rows, sols)


def _init_worker() -> None:
    # One thread per worker process: the workers are the parallelism (torch reads this at import).
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    logging.basicConfig(level=logging.WARNING)


def run_jobs(jobs: Sequence[Job], *, workers: int = 0, progress: bool = True) -> list[JobResult]:
    """Run ``jobs`` (``workers`` > 1: a spawned process pool) with a tqdm bar over instances."""
    from tqdm.auto import tqdm

    total = sum(len(j.instances) for j in jobs)
    bar = tqdm(total=total, unit="inst", desc="evaluate", disable=not progress)
    results: list[JobResult] = []
    try:
        if workers <= 1:
            for job in jobs:
                results.append(run_job(job))
                bar.update(len(job.instances))
        else:
            ctx = mp.get_context("spawn")
            with cf.ProcessPoolExecutor(workers, mp_context=ctx, initializer=_init_worker) as pool:
                futures = {pool.submit(run_job, job): job for job in jobs}
                for fut in cf.as_completed(futures):
                    results.append(fut.result())
                    bar.update(len(futures[fut].instances))
    finally:
        bar.close()
    return sorted(results, key=lambda r: r.index)


def report_invalid(rows: Sequence[ResultRow]) -> str:
    """Log every invalid solution loudly; returns the one-line verdict for the summary."""
    invalid = [r for r in rows if not r.valid]
    loud = [r for r in invalid if r.policy not in LOWER_BOUND_POLICIES]
    for r in loud:
        log.warning(
            "INVALID solution (counted as a failure): policy=%s instance=%s seed=%d network=%s: %s",
            r.policy,
            r.instance,
            r.seed,
            r.network,
            r.error,
        )
    bounds = len(invalid) - len(loud)
    line = (
        f"validation: {len(rows) - len(invalid)}/{len(rows)} solutions valid; "
        f"{len(loud)} invalid solution(s) counted as failures"
    )
    if bounds:
        line += f"; {bounds} conflicting lower-bound plan(s) ({', '.join(LOWER_BOUND_POLICIES)})"
    (log.warning if loud else log.info)(line)
    return line


def collect(results: Sequence[JobResult]) -> tuple[list[ResultRow], list[SavedSolution]]:
    rows = [row for res in results for row in res.rows]
    sols = []
    for i, sol in enumerate(s for res in results for s in res.solutions):
        sols.append(SavedSolution({**sol.meta, "id": i}, sol.paths, sol.starts, sol.goals))
    return rows, sols


def run_evaluation(cfg: EvalConfig, out_dir: str | Path) -> EvalRun:
    """Evaluate ``cfg.policies`` and write every output under ``out_dir``."""
    instances = build_instances(cfg)
    policies = resolve_policies(cfg.policies)
    jobs = make_jobs(cfg, instances, policies)
    log.info(
        "%d instances x %d policies x %d seeds x %d network settings = %d jobs",
        len(instances),
        len(policies),
        len(cfg.seeds),
        len(cfg.network),
        len(jobs),
    )
    rows, sols = collect(run_jobs(jobs, workers=cfg.workers, progress=cfg.progress))
    run = EvalRun(rows, sols)
    run.files = write_outputs(run, cfg, Path(out_dir), verdict=report_invalid(rows))
    return run


__all__ = [
    "Job",
    "JobResult",
    "build_instances",
    "collect",
    "make_jobs",
    "outcome_to_row",
    "report_invalid",
    "run_evaluation",
    "run_job",
    "run_jobs",
]
