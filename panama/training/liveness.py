"""A dead collector worker is a failure, not a wait.

TorchRL's multi-process collectors wait on their workers in three places: the next batch (a
queue read that checks the processes once a second, forever by default), the acknowledgement
of a weight push (``SharedMemWeightSyncScheme._wait_for_ack``: a queue read without a timeout,
so a worker killed by the out-of-memory killer hung the learner for good) and shutdown (bounded
by its timeout). And when TorchRL does notice a dead worker it reports ``worker 0 (exit code
-9)`` or, when another worker has not stopped within 0.1 s of its terminate, ``ValueError:
Cannot close a process while it is still running``, which names nobody.

Here every wait gets a timeout and a liveness check, and each failure becomes a
:class:`WorkerDied` (a worker process ended: which one, its pid, its signal or exit code, and
what the learner was waiting for) or a :class:`WorkerHung` (alive, silent past the timeout).
:func:`watch` arms a collector (ack waits and the batch timeout); :func:`batches` iterates it,
translating whatever TorchRL raised once a worker is gone; :func:`check_alive` is the check
before a push.
"""

from __future__ import annotations

import math
import queue
import signal
import time
from collections.abc import Iterator, Sequence
from functools import partial
from pathlib import Path
from typing import Any

from tensordict import TensorDictBase
from torchrl.collectors import BaseCollector

_POLL_S = 0.2  # how often a wait looks at the workers


class WorkerFailure(RuntimeError):
    """A collector worker that died or hung; the run that meets one saves and ends."""

    def add_resume_hint(self, checkpoint: Path, run_dir: Path) -> WorkerFailure:
        """Append where the run was saved and the command that continues it (in place)."""
        self.args = (f"{self.args[0]}. The run saved its checkpoint to {checkpoint}; continue "
                     f"it with: python -m panama.train <the same overrides> resume={run_dir}",)
        return self


class WorkerDied(WorkerFailure):
    """A collector worker process ended (killed, crashed or exited) during the run."""

    def __init__(self, worker: int, pid: int | None, exitcode: int | None, waiting_for: str):
        self.worker, self.pid, self.exitcode, self.waiting_for = worker, pid, exitcode, waiting_for
        super().__init__(f"collector worker {worker} (pid {pid}) {describe_exit(exitcode)} "
                         f"while the learner was waiting for {waiting_for}")


class WorkerHung(WorkerFailure):
    """Collector workers alive but silent for longer than ``collector.worker_timeout_s``."""

    def __init__(self, workers: Sequence[int], timeout_s: float, waiting_for: str):
        self.workers, self.timeout_s, self.waiting_for = list(workers), timeout_s, waiting_for
        super().__init__(f"collector worker(s) {self.workers} sent no {waiting_for} within "
                         f"{timeout_s:g} s (collector.worker_timeout_s) and are still running: "
                         "hung, or too slow for that timeout")


def describe_exit(exitcode: int | None) -> str:
    """``was killed by signal SIGKILL (exit code -9)``, ``exited with code 1``, ..."""
    if exitcode is None:
        return "is still running"
    if exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        return f"was killed by signal {name} (exit code {exitcode})"
    return f"exited with code {exitcode}"


def _procs(collector: object) -> list[Any]:
    return list(getattr(collector, "procs", None) or [])


def dead_worker(collector: BaseCollector | _Procs) -> tuple[int, int | None, int | None] | None:
    """(index, pid, exit code) of a worker process that has ended, else None: the first that
    ended abnormally (a signal or a non-zero code), else the first that ended at all.

    TorchRL closes the *live* workers when it finds a dead one, never the dead one, so the
    dead one can still be asked for its exit code; a worker it already told to stop may have
    ended cleanly (code 0) before the check, and is not the one to name."""
    ended = [
        (i, proc.pid, proc.exitcode)
        for i, proc in enumerate(_procs(collector))
        if not getattr(proc, "_closed", False) and not proc.is_alive()
    ]
    abnormal = [e for e in ended if e[2] != 0]
    return (abnormal or ended or [None])[0]


def check_alive(collector: BaseCollector | _Procs, waiting_for: str) -> None:
    """Raise :class:`WorkerDied` if any worker process of ``collector`` has ended."""
    dead = dead_worker(collector)
    if dead is not None:
        raise WorkerDied(*dead, waiting_for)


def _wait_for_ack(scheme: Any, collector_procs: list[Any], timeout_s: float,
                  worker_ids: int | list[int] | None = None, timeout: float | None = None) -> None:
    """``SharedMemWeightSyncScheme._wait_for_ack`` with a deadline and a liveness check."""
    acks = scheme._ack_queues
    targets = list(acks) if worker_ids is None else (
        [worker_ids] if isinstance(worker_ids, int) else list(worker_ids))
    limit = timeout_s if timeout is None else min(timeout, timeout_s)
    deadline = time.monotonic() + limit
    holder = _Procs(collector_procs)
    for idx in targets:
        while True:
            try:
                acks[idx].get(timeout=_POLL_S)
                break
            except queue.Empty:
                check_alive(holder, "the acknowledgement of a weight push")
                if time.monotonic() > deadline:
                    raise WorkerHung([idx], limit, "acknowledgement of a weight push") from None


class _Procs:
    """What :func:`check_alive` reads of a collector (the scheme must not hold the collector:
    a reference from the scheme back to it would keep it alive past its shutdown)."""

    def __init__(self, procs: list[Any]) -> None:
        self.procs = procs


def watch(collector: BaseCollector, timeout_s: float) -> BaseCollector:
    """Arm ``collector`` (a multi-process one; others are returned as they are): weight-push
    acks wait at most ``timeout_s`` and check the workers while they wait, and a batch that
    takes longer than ``timeout_s`` raises (TorchRL's own bound, which defaults to forever)."""
    procs = getattr(collector, "procs", None)
    if procs is None:
        return collector
    for scheme in (getattr(collector, "_weight_sync_schemes", None) or {}).values():
        if hasattr(scheme, "_ack_queues"):
            scheme._wait_for_ack = partial(_wait_for_ack, scheme, procs, timeout_s)
    _set_batch_timeout(timeout_s)
    return collector


def _set_batch_timeout(timeout_s: float) -> None:
    """TorchRL's collectors read the bound of a batch wait, in polls of ``_TIMEOUT`` seconds,
    from a module global (default: the largest int64, or the MAX_IDLE_COUNT variable)."""
    try:  # private modules: another TorchRL may lay them out otherwise (then its own bound)
        from torchrl.collectors import _constants, _multi_async, _multi_sync
    except ImportError:
        return
    polls = max(1, math.ceil(timeout_s / getattr(_constants, "_TIMEOUT", 1.0)))
    for module in (_multi_async, _multi_sync):
        if hasattr(module, "_MAX_IDLE_COUNT"):
            module._MAX_IDLE_COUNT = polls


def batches(collector: BaseCollector, timeout_s: float) -> Iterator[TensorDictBase]:
    """``iter(collector)``, but a dead worker raises :class:`WorkerDied` (whatever TorchRL
    raised on its way out is the cause) and a batch over ``timeout_s`` :class:`WorkerHung`."""
    it: Iterator[TensorDictBase] | None = None
    while True:
        check_alive(collector, "a batch")
        try:
            it = iter(collector) if it is None else it
            batch = next(it)
        except StopIteration:
            return
        except Exception as exc:
            failure = _translated(collector, exc, timeout_s)
            if failure is None:
                raise
            raise failure from exc
        yield batch


def _translated(collector: BaseCollector, exc: Exception, timeout_s: float
                ) -> WorkerFailure | None:
    """The :class:`WorkerFailure` behind what TorchRL raised in a batch wait, else None."""
    dead = dead_worker(collector)
    if dead is not None:
        return WorkerDied(*dead, "a batch")
    if "Failed to gather all collector output" in str(exc):
        alive = [i for i, p in enumerate(_procs(collector)) if not getattr(p, "_closed", False)]
        return WorkerHung(alive, timeout_s, "batch")
    return None


__all__ = ["WorkerDied", "WorkerFailure", "WorkerHung", "batches", "check_alive", "dead_worker",
           "describe_exit", "watch"]
