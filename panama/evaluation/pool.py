"""Jobs in worker processes that survive a dying worker and never outlive the evaluation.

``concurrent.futures.ProcessPoolExecutor`` fails every unfinished future with
``BrokenProcessPool`` when one worker dies (killed for memory, a crash in compiled code), so one
bad job would take every other result with it. :func:`run_in_pool` keeps at most ``workers``
jobs in flight; when the pool breaks, the jobs that were in flight are suspects: each is rerun
alone in a fresh one-worker pool, and the one whose worker dies again is reported through
``on_failed`` with the reason (killed by which signal, which exit code), while every other job
still delivers its result. Workers die with the evaluation process
(``panama.utils.lifeline``).
"""

from __future__ import annotations

import concurrent.futures as cf
import logging
import multiprocessing as mp
import os
import signal
import time
from collections import deque
from collections.abc import Callable, Sequence
from concurrent.futures.process import BrokenProcessPool
from typing import Any, TypeVar

from panama.utils.lifeline import die_with_parent

log = logging.getLogger(__name__)

J = TypeVar("J")
R = TypeVar("R")


def init_worker(parent_pid: int) -> None:
    """Every evaluation worker: one thread (the workers are the parallelism; torch reads this
    at import), warnings only, and death with the evaluation process."""
    die_with_parent(parent_pid)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    logging.basicConfig(level=logging.WARNING)


def make_pool(workers: int, start_method: str = "spawn") -> cf.ProcessPoolExecutor:
    ctx = mp.get_context(start_method)
    return cf.ProcessPoolExecutor(
        workers, mp_context=ctx, initializer=init_worker, initargs=(os.getpid(),)
    )


def _death_reason(pool: cf.ProcessPoolExecutor) -> str:
    """How the pool's workers ended (best effort: the pool's own process table)."""
    procs: dict[int, Any] = dict(getattr(pool, "_processes", None) or {})
    # The exit code is known once the process is reaped. The pool's manager thread reaps the
    # same processes concurrently: a wait that loses that race sees no child (ECHILD) and no
    # code, though the other thread sets it a moment later; so wait on a deadline, not once.
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline and any(p.exitcode is None for p in procs.values()):
        for proc in procs.values():
            if proc.exitcode is None:
                proc.join(timeout=0.05)
    codes = sorted({p.exitcode for p in procs.values() if p.exitcode not in (None, 0)})
    if len(codes) > 1:  # the pool terminates the others itself once one has died
        codes = [c for c in codes if c != -signal.SIGTERM]
    if not codes:
        return "a worker process ended abruptly"
    named = [f"killed by {signal.Signals(-c).name}" if c < 0 else f"exit code {c}" for c in codes]
    hint = " (out of memory?)" if -signal.SIGKILL in codes else ""
    return "worker " + ", ".join(named) + hint


def _run_until_broken(
    queue: deque[J],
    job_fn: Callable[[J], R],
    workers: int,
    start_method: str,
    on_done: Callable[[J, R], None],
    on_failed: Callable[[J, str], None],
) -> tuple[list[J], str]:
    """Run jobs from ``queue`` until it is empty (returns ``[], ""``) or the pool breaks
    (returns the jobs that were in flight and had no result, and why the pool broke)."""
    pool = make_pool(workers, start_method)
    running: dict[cf.Future[R], J] = {}
    try:
        while queue or running:
            while queue and len(running) < workers:
                job = queue.popleft()
                try:
                    running[pool.submit(job_fn, job)] = job
                except BrokenProcessPool:
                    if not running:  # broke with nothing in flight: this job is the suspect
                        return [job], _death_reason(pool)
                    queue.appendleft(job)
                    break
            done, _ = cf.wait(running, return_when=cf.FIRST_COMPLETED)
            broken = any(isinstance(f.exception(), BrokenProcessPool) for f in done)
            if broken:
                reason = _death_reason(pool)
                cf.wait(running)  # a broken pool fails everything in flight at once
            for fut in list(done if not broken else running):
                job = running.pop(fut)
                exc = fut.exception()
                if exc is None:
                    on_done(job, fut.result())
                elif isinstance(exc, BrokenProcessPool):
                    running[fut] = job  # a suspect; collected below
                else:
                    on_failed(job, f"job failed: {type(exc).__name__}: {exc}")
            if broken:
                return list(running.values()), reason
        return [], ""
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def run_in_pool(
    jobs: Sequence[J],
    job_fn: Callable[[J], R],
    *,
    workers: int,
    on_done: Callable[[J, R], None],
    on_failed: Callable[[J, str], None],
    start_method: str = "spawn",
) -> None:
    """``job_fn(job)`` for every job in ``workers`` processes; each job ends in exactly one
    call of ``on_done(job, result)`` or ``on_failed(job, reason)``, in completion order.

    ``job_fn`` and the jobs must pickle (top-level functions, plain records).
    """
    queue = deque(jobs)
    while queue:
        suspects, reason = _run_until_broken(
            queue, job_fn, workers, start_method, on_done, on_failed
        )
        if suspects:
            log.warning("%s; rerunning its %d job(s) one at a time", reason, len(suspects))
        for job in suspects:  # alone, the job that kills its worker again is the culprit
            again, why = _run_until_broken(
                deque([job]), job_fn, 1, start_method, on_done, on_failed
            )
            if again:
                on_failed(job, f"worker died: {why} (also when rerun alone)")


__all__ = ["init_worker", "make_pool", "run_in_pool"]
