"""Evaluation jobs: what one unit of work is, how jobs are made, and how one runs.

A :class:`Job` is a policy on one instance (planners) or on a batch of same-map, same-N
instances (env-based policies), with the run's settings; it pickles, so a spawned worker can run
it. :func:`run_job` turns its outcomes into checked rows (:func:`outcome_to_row`, the
validation path every solution goes through); :func:`failed_job` gives the rows of a job that
produced nothing; :func:`job_digest` names a job by its content, for the journal.
"""

from __future__ import annotations

import functools
import hashlib
import json
import logging
from collections.abc import Iterator, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from panama.evaluation.config import EvalConfig
from panama.evaluation.instances import Instance
from panama.evaluation.links import link_stats
from panama.evaluation.metrics import make_row
from panama.evaluation.policies import POLICY_RUNNERS
from panama.evaluation.types import LinkStats, Outcome, PolicySpec, ResultRow, Settings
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
    """A job's checked rows and solutions; ``retry``: rows that only record a failure of the
    job itself (its worker died, it raised), which the journal leaves for a resumed run."""

    index: int
    rows: list[ResultRow]
    solutions: list[SavedSolution]
    retry: bool = False


@functools.lru_cache(maxsize=64)
def _file_digest(path: str, mtime_ns: int, size: int) -> str:
    return hashlib.sha1(Path(path).read_bytes()).hexdigest()[:20]


def weights_digest(spec: PolicySpec) -> str | None:
    """Digest of the checkpoint file a learned policy runs (None for planners, or when the
    file cannot be found: the run then fails on it with its own message). A policy name or
    path is not its weights: a policy shipped again under the same name, or a checkpoint
    overwritten by a later run, must not inherit the old results on resume."""
    if not spec.learned:
        return None
    from panama.training.checkpoint import find_checkpoint

    try:
        file = find_checkpoint(spec.target)
    except (FileNotFoundError, OSError):
        return None
    stat = file.stat()
    return _file_digest(str(file.resolve()), stat.st_mtime_ns, stat.st_size)


def job_digest(job: Job) -> str:
    """What makes a job's result (policy and its weights, settings, instances), hashed: its
    name in the journal, independent of its position in the job list."""
    settings = asdict(job.settings)
    if not settings["shield_swap"] or job.policy.kind != "shielded":
        del settings["shield_swap"]  # added later: older journals match where it changes nothing
    for name in ("shield_distance_prior", "shield_tie_noise", "shield_sinr_weight",
                 "shield_blackout_cost"):  # likewise
        if not settings[name] or job.policy.kind != "shielded":
            del settings[name]
    if settings["blackout_cost"] is None or not job.policy.learned:  # added later, likewise
        del settings["blackout_cost"]
    if job.policy.kind != "sampled":  # only sampled entries depend on it
        del settings["sample_temperature"]
    spec = {
        "policy": asdict(job.policy),
        "settings": settings,
        "link_metrics": job.link_metrics,
        "instances": [
            [i.key, i.map_source, i.map_seed, i.starts.tolist(), i.goals.tolist()]
            for i in job.instances
        ],
    }
    weights = weights_digest(job.policy)
    if weights is not None:  # planners keep the digests of older journals
        spec["weights"] = weights
    return hashlib.sha1(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:20]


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
                cfg.max_steps, float(cfg.time_limit_s), seed, network, cfg.wireless_seed,
                cfg.device, cfg.shield_stall_steps, shield_swap=cfg.shield_swap,
                shield_distance_prior=float(cfg.shield_distance_prior),
                shield_tie_noise=float(cfg.shield_tie_noise),
                sample_temperature=float(cfg.sample_temperature),
                shield_sinr_weight=float(cfg.shield_sinr_weight),
                shield_blackout_cost=int(cfg.shield_blackout_cost),
                blackout_cost=None if cfg.blackout_cost is None else int(cfg.blackout_cost),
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


def failed_job(job: Job, reason: str) -> JobResult:
    """Error rows for every instance of a job that produced nothing (``retry`` set)."""
    rows, sols = [], []
    for inst in job.instances:
        outcome = Outcome(inst.starts[None].astype(np.int64), 0.0, error=reason)
        row, sol = outcome_to_row(inst, job.policy, job.settings, outcome, link_metrics=False)
        rows.append(row)
        sols.append(sol)
    log.error("job %d (%s on %d instance(s)): %s", job.index, job.policy.name,
              len(job.instances), reason)
    return JobResult(job.index, rows, sols, retry=True)


__all__ = [
    "Job",
    "JobResult",
    "failed_job",
    "job_digest",
    "make_jobs",
    "outcome_to_row",
    "run_job",
]
