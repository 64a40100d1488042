"""Actors: TorchRL collectors over batched PanamaEnvs, the weight push, and episode statistics.

Each worker process builds its own ``PanamaEnv`` with ``batch_size=[B]`` (B episodes stepped as
one tensor batch; cheaper than ParallelEnv on few cores) and runs a *copy* of the learner's
epsilon-greedy actor. The learner pushes ``TensorDict.from_module(actor)`` on a schedule; the
EGreedyModule's ``eps`` is a buffer of that module, so the current epsilon travels with the
weights (docs/training.md). Giving the collector the learner's own module would share its
memory with the workers and bypass the push entirely.

Workers die with the learner (``panama.utils.lifeline``: a SIGKILL of the learner leaves no
orphan), and a collector whose worker fails while starting is taken apart before the error
goes on, so the run ends with the worker's message instead of hanging at exit.

``kind: ray`` runs the same workers as Ray actors (TorchRL's ``RayCollector``, each actor an
in-process ``Collector`` over its batched env) on the cluster that ``panama.utils.ray_runtime``
connected to; the learner stays in this process. Weights travel only when pushed, as above
(TorchRL's Ray weight-sync scheme, which sends contiguous tensors: the actors' copy and each
push are made contiguous). Actors end when the collector is shut down or the driver exits.
"""

from __future__ import annotations

import contextlib
import copy
import gc
import inspect
import math
import os
import signal
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.envs import EnvBase, RewardSum, TransformedEnv

from panama import keys
from panama.env import EnvConfig, make_env
from panama.keys import EPISODE_REWARD
from panama.training import liveness
from panama.utils.compat import (
    BaseCollector,
    Collector,
    MultiAsyncCollector,
    MultiSyncCollector,
    extend_ray_connect_timeout,
    ray_collector_class,
)
from panama.utils.lifeline import die_with_parent
from panama.utils.validate import require_in, require_int, require_number


@dataclass
class CollectorConfig:
    """Actor processes (``collector`` config group).

    Attributes:
        kind: ``async`` (MultiAsyncCollector: workers run ahead while the learner trains),
            ``sync`` (MultiSyncCollector: one batch gathers every worker's share), ``ray``
            (workers are Ray actors on the cluster of the ``ray`` group, run ahead like
            ``async``) or ``single`` (in-process Collector, for debugging).
        num_workers: worker processes (ignored by ``single``).
        envs_per_worker: B, episodes each worker's PanamaEnv steps as one batch.
        frames_per_batch: env-steps (B x T) a worker contributes to one batch; a sync batch
            holds ``num_workers`` times as many. Agent transitions = env-steps x N.
        weight_sync_interval: push fresh weights (and epsilon) every this many batches.
        worker_threads: torch intra-op threads in each worker (1 keeps workers from fighting
            over a few cores; 0 leaves torch's default).
        start_method: how worker processes start: ``spawn`` (TorchRL's default, safe with
            CUDA; each worker re-imports torch, several seconds on a busy 2-core box) or
            ``fork`` (CPU-only learners on Linux; starts in about a second). Not used by
            ``ray`` (Ray starts its own worker processes) or ``single``.
        ray_cpus_per_worker: CPUs each Ray actor reserves on the cluster (``ray`` only).
        worker_timeout_s: the longest the learner waits for a worker (a batch, the
            acknowledgement of a weight push) before it ends the run as hung; a worker that
            dies is noticed within a second whatever this is. Generous, because a busy
            machine slows workers down: a batch takes seconds (``async``, ``sync`` only).
    """

    kind: str = "async"
    num_workers: int = 2
    envs_per_worker: int = 16
    frames_per_batch: int = 256
    weight_sync_interval: int = 1
    worker_threads: int = 1
    start_method: str = "spawn"
    ray_cpus_per_worker: float = 1.0
    worker_timeout_s: float = 300.0

    def __post_init__(self) -> None:
        require_in("collector.kind", self.kind, sorted(COLLECTORS))
        for name in ("num_workers", "envs_per_worker", "weight_sync_interval"):
            require_int(f"collector.{name}", getattr(self, name), 1)
        if self.frames_per_batch < self.envs_per_worker:
            raise ValueError("collector.frames_per_batch must be >= collector.envs_per_worker")
        require_in("collector.start_method", self.start_method, ("spawn", "fork", "forkserver"))
        require_number("collector.ray_cpus_per_worker", self.ray_cpus_per_worker, positive=True)
        require_number("collector.worker_timeout_s", self.worker_timeout_s, positive=True)


def make_train_env(
    cfg: EnvConfig,
    batch_size: int,
    seed: int,
    threads: int = 0,
    worker: bool = False,
    parent_pid: int | None = None,
) -> TransformedEnv:
    """PanamaEnv ``[batch_size]`` plus a RewardSum of each agent's return (picklable factory).

    ``worker=True`` (inside a collector process): set the torch thread count and ignore
    SIGINT, so a terminal's Ctrl-C reaches only the learner, which stops the workers itself;
    with ``parent_pid`` (the learner's pid, taken in the learner), the worker also dies when
    that process does, however it ends.
    """
    if worker:
        if parent_pid is not None:
            die_with_parent(parent_pid)
        if threads > 0:
            torch.set_num_threads(threads)
        with contextlib.suppress(ValueError):  # not the main thread: nothing to do
            signal.signal(signal.SIGINT, signal.SIG_IGN)
    env = make_env(cfg, batch_size=[batch_size], seed=seed)
    return TransformedEnv(env, RewardSum(in_keys=[keys.REWARD], out_keys=[EPISODE_REWARD]))


def worker_seeds(
    seed: int,
    stage: int,
    generation: int,
    count: int,
    excluded: Callable[[int], bool] | None = None,
) -> list[int]:
    """Distinct env seeds per (run seed, stage, collector generation, worker).

    A seed that repeats an earlier one or that ``excluded`` rejects (the trainer rejects seeds
    whose map pool would share a map with an evaluation env) is skipped and the next value of
    the same stream takes its place, so the seeds stay a function of the arguments and are
    today's seeds whenever nothing is skipped.
    """
    stream = np.random.SeedSequence([seed, stage, generation])
    seeds: list[int] = []
    drawn = count
    while len(seeds) < count:
        if drawn > 1024 * count:  # a predicate that rejects (nearly) everything is a bug
            raise ValueError(f"worker_seeds: no {count} acceptable seeds in {drawn // 2} draws")
        seeds.clear()
        for value in stream.generate_state(drawn):  # a longer draw extends a shorter one
            s = int(value) % (2**31 - 1)
            if s not in seeds and not (excluded is not None and excluded(s)):
                seeds.append(s)
            if len(seeds) == count:
                break
        drawn *= 2
    return seeds


def _env_fns(
    cfg: CollectorConfig, env_cfg: EnvConfig, seeds: list[int], tie_to_parent: bool = True
) -> list[Callable[[], EnvBase]]:
    """One env factory per worker; ``tie_to_parent`` makes each worker die with this process
    (local worker processes; a Ray actor may run on another machine, and Ray ends it)."""
    parent = os.getpid() if tie_to_parent else None
    return [
        partial(
            make_train_env,
            env_cfg,
            cfg.envs_per_worker,
            s,
            cfg.worker_threads,
            worker=True,
            parent_pid=parent,
        )
        for s in seeds
    ]


def _frames(cfg: CollectorConfig) -> int:
    """Per-worker frames rounded up to a multiple of B (whole env rows per step)."""
    return math.ceil(cfg.frames_per_batch / cfg.envs_per_worker) * cfg.envs_per_worker


def guarded(cls: type[BaseCollector], *args: Any, **kwargs: Any) -> BaseCollector:
    """``cls(*args, **kwargs)``, taken apart again if construction fails.

    A multi-process collector whose worker raises while starting re-raises the worker's error
    from its constructor, but keeps what it had built: live pipes, queues and a weight-sync
    scheme whose ``__del__`` then runs only at interpreter exit, where it starts a queue
    feeder thread and waits for it forever. Building the object ourselves keeps a handle on
    the half-built collector, so its workers and schemes are shut down while the error is
    still on its way (and the run ends with the worker's message and exit code 1).
    """
    collector: Any = cls.__new__(cls)  # type: ignore[call-overload]
    try:
        collector.__init__(*args, **kwargs)
    except BaseException:
        dismantle(collector)
        raise
    return collector


def dismantle(collector: BaseCollector, timeout_s: float = 5.0) -> None:
    """Shut down a (possibly half-built) collector: workers, then weight-sync schemes.

    A Ray collector's actors are killed here and forgotten: left to ``RayCollector.__del__``
    at interpreter exit, killing them would start a fresh Ray runtime (Ray connects on any
    call) after ours has shut down.
    """
    kwargs: dict[str, Any] = {"timeout": timeout_s}
    if "raise_on_error" in inspect.signature(collector.shutdown).parameters:
        kwargs["raise_on_error"] = False
    with contextlib.suppress(Exception):
        collector.shutdown(**kwargs)
    actors = getattr(collector, "_remote_collectors", None)
    if actors:
        import ray

        if ray.is_initialized():
            for actor in actors:
                with contextlib.suppress(Exception):
                    ray.kill(actor, no_restart=True)
        actors.clear()
    for scheme in (getattr(collector, "_weight_sync_schemes", None) or {}).values():
        with contextlib.suppress(Exception):
            scheme.shutdown()
    gc.collect()


def _multi_async(cfg: CollectorConfig, env_cfg: EnvConfig, actor, seeds) -> BaseCollector:
    return guarded(
        MultiAsyncCollector,
        _env_fns(cfg, env_cfg, seeds),
        actor,
        frames_per_batch=_frames(cfg),
        total_frames=-1,
    )


def _multi_sync(cfg: CollectorConfig, env_cfg: EnvConfig, actor, seeds) -> BaseCollector:
    return guarded(
        MultiSyncCollector,
        _env_fns(cfg, env_cfg, seeds),
        actor,
        frames_per_batch=_frames(cfg) * len(seeds),
        total_frames=-1,
    )


UNBOUNDED_FRAMES = 2**62  # RayCollector stops at total_frames and has no "forever" value


def contiguous_(module: torch.nn.Module) -> torch.nn.Module:
    """Give every parameter and buffer of ``module`` contiguous storage, in place (the
    Q-network keeps its conv weights channels-last; TorchRL's Ray weight sync sends and
    receives contiguous tensors only)."""
    for t in [*module.parameters(), *module.buffers()]:
        t.data = t.data.contiguous()
    return module


def _ray(cfg: CollectorConfig, env_cfg: EnvConfig, actor, seeds) -> BaseCollector:
    import ray

    RayCollector = ray_collector_class()
    extend_ray_connect_timeout()

    if not ray.is_initialized():  # else TorchRL would start a default cluster of its own
        raise RuntimeError("collector=ray needs a connected Ray runtime: train() connects to "
                           "the `ray` group's cluster; elsewhere use "
                           "panama.utils.ray_runtime.ray_runtime(RayConfig(...))")

    collector = guarded(
        RayCollector,
        _env_fns(cfg, env_cfg, seeds, tie_to_parent=False),
        contiguous_(actor),
        frames_per_batch=_frames(cfg),
        total_frames=UNBOUNDED_FRAMES,
        num_collectors=len(seeds),
        sync=False,
        collector_class="single",
        remote_configs={"num_cpus": cfg.ray_cpus_per_worker},
    )
    try:  # connects the weight-sync scheme now (the actors already hold these weights)
        collector.update_policy_weights_(TensorDict.from_module(actor).data)
    except BaseException:
        dismantle(collector)
        raise
    return collector


def _single(cfg: CollectorConfig, env_cfg: EnvConfig, actor, seeds) -> BaseCollector:
    env = make_train_env(env_cfg, cfg.envs_per_worker, seeds[0])
    return Collector(env, actor, frames_per_batch=_frames(cfg), total_frames=-1)


COLLECTORS: dict[str, Callable[..., BaseCollector]] = {
    "async": _multi_async,
    "sync": _multi_sync,
    "ray": _ray,
    "single": _single,
}


def make_collector(
    cfg: CollectorConfig,
    env_cfg: EnvConfig,
    actor: TensorDictModuleBase,
    seeds: list[int],
) -> BaseCollector:
    """A collector running a CPU deep copy of ``actor`` (never the learner's module itself).

    ``seeds`` gives one env seed per worker (``single`` uses the first). ``ray`` needs a
    connected Ray runtime (``panama.utils.ray_runtime``).
    """
    worker_actor = copy.deepcopy(actor).to("cpu")
    count = 1 if cfg.kind == "single" else cfg.num_workers
    if cfg.kind in ("async", "sync"):  # TorchRL uses the global start method when one is set
        torch.multiprocessing.set_start_method(cfg.start_method, force=True)
    if len(seeds) < count:
        raise ValueError(f"need {count} seeds, got {len(seeds)}")
    collector = COLLECTORS[cfg.kind](cfg, env_cfg, worker_actor, seeds[:count])
    return liveness.watch(collector, cfg.worker_timeout_s)


def push_weights(collector: BaseCollector, actor: TensorDictModuleBase) -> None:
    """Send the learner's current parameters and buffers (eps included) to every worker
    (contiguous copies, which every collector kind accepts; see :func:`contiguous_`).

    Raises:
        liveness.WorkerDied: a worker has ended (before the push or while acknowledging it).
        liveness.WorkerHung: a worker did not acknowledge within ``worker_timeout_s``.
    """
    liveness.check_alive(collector, "a weight push")
    weights = TensorDict.from_module(actor).data.to("cpu").apply(torch.Tensor.contiguous)
    collector.update_policy_weights_(weights)


def close_collector(collector: BaseCollector | None, timeout_s: float = 10.0) -> None:
    """Shut workers down within ``timeout_s`` (live ones are terminated, then killed, past
    it); ``gc.collect`` avoids the exit hang of docs/training.md. With a dead worker the
    pieces are taken apart without raising: the run is already ending on its error."""
    if collector is None:
        return
    try:
        if liveness.dead_worker(collector) is not None:
            dismantle(collector, timeout_s)
        else:
            collector.shutdown(timeout=timeout_s)
    finally:
        del collector
        gc.collect()


def finished_episodes(batch: TensorDictBase) -> TensorDict:
    """Metrics of the episodes that ended inside ``batch`` ([*B, T]) -> TensorDict ``[E]``.

    Fields: every ``("episode", ...)`` metric of the env (length, success, makespan,
    sum_of_costs, isr, collisions, path_conflicts, and SINR/blackouts with the network on) plus
    ``return``, the agents' mean undiscounted return. Each is ``(E,)``.
    """
    done = batch.get((keys.NEXT, keys.DONE)).squeeze(-1)  # (*B, T) bool
    ended = batch.get((keys.NEXT, keys.EPISODE))[done]  # (E,) leaves (E, 1)
    out = ended.apply(lambda x: x.squeeze(-1).to(torch.float32))
    ret = batch.get((keys.NEXT, *EPISODE_REWARD))[done]  # (E, N, 1)
    out.set(keys.EPISODE_RETURN, ret.mean(dim=(-2, -1)))
    return out
