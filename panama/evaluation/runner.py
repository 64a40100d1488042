"""Run an evaluation: instances, checked policies, jobs (``panama.evaluation.jobs``) in
optional worker processes, results journaled as they finish, reports.

``run_evaluation(cfg, out_dir)`` is the library entry behind ``python -m panama.evaluate``:
instances -> policies checked (every checkpoint loaded once) -> jobs -> (workers) -> rows +
solutions, journaled as each job finishes (``panama.evaluation.journal``) -> CSV, summary,
paths, plots, animations. A job whose worker dies becomes error rows and the run goes on
(``panama.evaluation.pool``); ``resume=<dir>`` continues an interrupted run.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from pathlib import Path

from panama.evaluation.config import EvalConfig
from panama.evaluation.instances import (
    Instance,
    describe_sizes,
    generated_instances,
    scenario_instances,
    scenario_sizes,
    unserved_counts,
)
from panama.evaluation.jobs import (
    Job,
    JobResult,
    failed_job,
    job_digest,
    make_jobs,
    outcome_to_row,
    run_job,
)
from panama.evaluation.journal import Finished, Journal
from panama.evaluation.metrics import LOWER_BOUND_POLICIES, errored
from panama.evaluation.policies import resolve_policies
from panama.evaluation.pool import run_in_pool
from panama.evaluation.ray_pool import run_on_ray
from panama.evaluation.reports import write_outputs
from panama.evaluation.types import EvalRun, PolicySpec, ResultRow
from panama.mapf.types import SavedSolution
from panama.utils.ray_runtime import ray_runtime_if
from panama.utils.validate import require_device

log = logging.getLogger(__name__)


class EvaluationFailed(RuntimeError):
    """Every run of an evaluation ended with an error: its results hold no solution at all."""


def build_instances(cfg: EvalConfig) -> list[Instance]:
    """Scenario slices (``scenarios=``) or generated instances (``instances.family=``)."""
    if cfg.scenarios:
        found = scenario_instances(
            cfg.scenarios, cfg.agents, map_path=cfg.map, limit_per_map=cfg.scenario_limit
        )
        if not found:
            raise ValueError(f"no instances: {_unserved(cfg, cfg.agents)}")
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


def _unserved(cfg: EvalConfig, counts: Sequence[int]) -> str:
    sizes = scenario_sizes(cfg.scenarios, limit_per_map=cfg.scenario_limit)
    return (f"no scenario has {' or '.join(map(str, counts))} agents (agents={cfg.agents}; "
            f"scenarios: {describe_sizes(sizes)})")


def skipped_note(cfg: EvalConfig, instances: Sequence[Instance]) -> str:
    """The line that lists requested agent counts no scenario can serve ('' when none)."""
    missing = unserved_counts(cfg.agents, instances) if cfg.scenarios else []
    if not missing:
        return ""
    return f"skipped agents={missing}: {_unserved(cfg, missing)}"


def run_jobs(
    jobs: Sequence[Job],
    *,
    workers: int = 0,
    progress: bool = True,
    on_result: Callable[[JobResult], None] | None = None,
    job_fn: Callable[[Job], JobResult] | None = None,
    start_method: str = "spawn",
    executor: str = "local",
) -> list[JobResult]:
    """Run ``jobs`` with a tqdm bar over instances: ``executor="local"`` in this process
    (``workers`` <= 1) or a process pool of ``workers``; ``"ray"`` as tasks on the connected
    Ray cluster, at most ``workers`` at once (0 = its CPUs).

    Every job yields a result, in job order: a job that raises, or whose worker dies, gets
    error rows naming the reason (:func:`failed_job`) and the others go on. ``on_result`` sees
    each result as it arrives (completion order); ``job_fn`` replaces :func:`run_job` (it must
    pickle for workers).
    """
    from tqdm.auto import tqdm

    job_fn = job_fn or run_job
    total = sum(len(j.instances) for j in jobs)
    bar = tqdm(total=total, unit="inst", desc="evaluate", disable=not progress)
    results: list[JobResult] = []

    def deliver(job: Job, result: JobResult) -> None:
        results.append(result)
        if on_result is not None:
            on_result(result)
        bar.update(len(job.instances))

    def fail(job: Job, reason: str) -> None:
        deliver(job, failed_job(job, reason))

    try:
        if executor == "ray":
            run_on_ray(jobs, job_fn, workers=workers, on_done=deliver, on_failed=fail)
        elif workers <= 1:
            for job in jobs:
                try:
                    result = job_fn(job)
                except Exception as exc:  # one broken job is not a broken evaluation
                    fail(job, f"job failed: {type(exc).__name__}: {exc}")
                else:
                    deliver(job, result)
        else:
            run_in_pool(
                jobs, job_fn, workers=workers, on_done=deliver, on_failed=fail,
                start_method=start_method,
            )
    finally:
        bar.close()
    return sorted(results, key=lambda r: r.index)


def report_invalid(rows: Sequence[ResultRow]) -> str:
    """Log every invalid solution loudly; returns the one-line verdict for the summary."""
    failed = [r for r in rows if errored(r)]
    invalid = [r for r in rows if not r.valid and not errored(r)]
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
        f"validation: {len(rows) - len(invalid) - len(failed)}/{len(rows)} solutions valid; "
        f"{len(loud)} invalid solution(s) counted as failures"
    )
    if bounds:
        line += f"; {bounds} conflicting lower-bound plan(s) ({', '.join(LOWER_BOUND_POLICIES)})"
    if failed:
        line += f"; {len(failed)} run(s) ended with an error (see the error column)"
    (log.warning if loud or failed else log.info)(line)
    return line


def check_not_all_failed(rows: Sequence[ResultRow], out_dir: Path) -> None:
    """Raise :class:`EvaluationFailed` when every row records an error (a bad device, a
    policy that cannot run here): such a run has no result, and must not exit 0."""
    if rows and all(errored(r) for r in rows):
        first = rows[0]
        raise EvaluationFailed(
            f"all {len(rows)} run(s) ended with an error, e.g. policy={first.policy} "
            f"instance={first.instance} seed={first.seed}: {first.error} (results.csv and "
            f"summary.md in {out_dir})"
        )


def collect(results: Sequence[JobResult]) -> tuple[list[ResultRow], list[SavedSolution]]:
    rows = [row for res in results for row in res.rows]
    sols = []
    for i, sol in enumerate(s for res in results for s in res.solutions):
        sols.append(SavedSolution({**sol.meta, "id": i}, sol.paths, sol.starts, sol.goals))
    return rows, sols


def check_policies(policies: Sequence[PolicySpec], device: str = "cpu") -> None:
    """Load every checkpoint policy once, before the first job: a bad file ends the run here,
    with its name, instead of failing its jobs after hours of others."""
    for spec in policies:
        if not spec.learned:
            continue
        from panama.evaluation.rollout import load_policy_checkpoint  # torch only when needed

        try:
            load_policy_checkpoint(spec.target, device)
        except Exception as exc:
            raise ValueError(
                f"policy {spec.name!r} ({spec.target}) cannot be loaded: {exc}"
            ) from exc


def _resumed(cfg: EvalConfig, out_dir: Path) -> Finished:
    """The finished jobs of ``cfg.resume``'s run dir (empty without ``resume``)."""
    if not cfg.resume:
        return {}
    journal = Journal(Path(cfg.resume).expanduser())
    if not journal.exists:
        raise FileNotFoundError(
            f"resume={cfg.resume}: no {journal.csv.relative_to(journal.dir.parent)} there "
            "(not an evaluation run dir, or one from before results were journaled)"
        )
    return journal.finished()


def run_evaluation(cfg: EvalConfig, out_dir: str | Path) -> EvalRun:
    """Evaluate ``cfg.policies`` and write every output under ``out_dir``.

    Results are journaled under ``out_dir/partial`` as jobs finish; with ``cfg.resume`` the
    finished jobs of that run dir are taken as they are (and copied into this run's journal
    when ``out_dir`` is another dir) and only the others run.
    """
    out_dir = Path(out_dir)
    require_device("device", cfg.device)
    instances = build_instances(cfg)
    skipped = skipped_note(cfg, instances)
    if skipped:
        log.warning(skipped)
    policies = resolve_policies(cfg.policies)
    check_policies(policies, cfg.device)
    jobs = make_jobs(cfg, instances, policies)
    digests = [job_digest(job) for job in jobs]
    finished = _resumed(cfg, out_dir)
    journal = Journal(out_dir)
    same_dir = cfg.resume is not None and Path(cfg.resume).expanduser().resolve() == (
        out_dir.resolve()
    )
    journal.start(keep=same_dir)
    done: list[JobResult] = []
    for job, digest in zip(jobs, digests, strict=True):
        if digest in finished:
            rows, sols = finished[digest]
            done.append(JobResult(job.index, rows, sols))
            if not same_dir:
                journal.record(digest, rows, sols)
    todo = [job for job, digest in zip(jobs, digests, strict=True) if digest not in finished]
    log.info(
        "%d instances x %d policies x %d seeds x %d network settings = %d jobs%s",
        len(instances),
        len(policies),
        len(cfg.seeds),
        len(cfg.network),
        len(jobs),
        f" ({len(done)} finished in {cfg.resume})" if cfg.resume else "",
    )

    def record(result: JobResult) -> None:
        if not result.retry:
            journal.record(digests[result.index], result.rows, result.solutions)

    with ray_runtime_if(cfg.executor == "ray", cfg.ray):
        ran = run_jobs(todo, workers=cfg.workers, progress=cfg.progress, on_result=record,
                       executor=cfg.executor)
    rows, sols = collect(sorted(done + ran, key=lambda r: r.index))
    run = EvalRun(rows, sols)
    run.files = write_outputs(run, cfg, out_dir, verdict=report_invalid(rows),
                              notes=[skipped] if skipped else [])
    check_not_all_failed(rows, out_dir)
    return run


__all__ = [
    "EvaluationFailed",
    "Job",
    "JobResult",
    "build_instances",
    "check_policies",
    "collect",
    "failed_job",
    "job_digest",
    "make_jobs",
    "outcome_to_row",
    "report_invalid",
    "run_evaluation",
    "run_job",
    "run_jobs",
    "skipped_note",
]
