"""Evaluation jobs as Ray tasks: the process pool's contract (``pool.run_in_pool``) on a cluster.

Each job is one Ray task (one CPU); at most ``workers`` are in flight (0 = the cluster's CPUs),
so a sweep of thousands of instances does not flood the object store. Every job ends in exactly
one ``on_done`` or ``on_failed`` call, in completion order, so the runner journals each result
as it arrives and an interrupted or partly failed evaluation keeps everything that finished:

- a job that raises is reported with the job's exception (``job failed: ...``);
- a job whose worker process dies (killed for memory, a crash in compiled code, a node lost)
  is run once more by Ray itself (``max_retries=1``, system failures only); when that worker
  dies too, the job is reported as ``worker died: ...`` and the other jobs go on.

Jobs are the same records and functions the local pool runs, so the rows are identical to a
serial run with the same seeds (tested). Files a job reads (learned policies' checkpoints)
must be reachable at the same path on every node; the shipped policies travel in the package.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, TypeVar

from panama.utils.ray_runtime import cluster_cpus, import_ray

J = TypeVar("J")
R = TypeVar("R")

SYSTEM_RETRIES = 1  # Ray reruns a task whose worker died this many times before giving up


def _death_reason(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    first = next((line for line in text if line.strip()), type(exc).__name__)
    return f"worker died: {type(exc).__name__}: {first} (also when rerun)"


def run_on_ray(
    jobs: Sequence[J],
    job_fn: Callable[[J], R],
    *,
    workers: int,
    on_done: Callable[[J, R], None],
    on_failed: Callable[[J, str], None],
) -> None:
    """``job_fn(job)`` for every job as Ray tasks on the connected cluster (see module doc).

    ``workers``: most tasks in flight; 0 = the cluster's CPU count. ``job_fn`` and the jobs
    must pickle (top-level functions, plain records), as for the local pool.
    """
    ray = import_ray()
    from ray.exceptions import RayTaskError

    task = ray.remote(num_cpus=1, max_retries=SYSTEM_RETRIES, retry_exceptions=False)(job_fn)
    limit = workers if workers > 0 else cluster_cpus()
    pending = list(jobs)[::-1]  # popped from the end: submission in job order
    running: dict[Any, J] = {}
    try:
        while pending or running:
            while pending and len(running) < limit:
                job = pending.pop()
                running[task.remote(job)] = job
            ready, _ = ray.wait(list(running), num_returns=1)
            for ref in ready:
                job = running.pop(ref)
                try:
                    result = ray.get(ref)
                except RayTaskError as exc:  # the job raised: its own error, not the worker's
                    cause = getattr(exc, "cause", None) or exc
                    on_failed(job, f"job failed: {type(cause).__name__}: {cause}")
                except ray.exceptions.RayError as exc:  # worker or node died (twice)
                    on_failed(job, _death_reason(exc))
                else:
                    on_done(job, result)
    finally:
        for ref in running:  # Ctrl-C or a callback's error: stop what is still running
            ray.cancel(ref, force=True)


__all__ = ["SYSTEM_RETRIES", "run_on_ray"]
