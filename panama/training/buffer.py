"""Prioritized replay of per-agent transitions (TorchRL ``TensorDictPrioritizedReplayBuffer``).

Every agent's step is one transition (parameter sharing): a collector batch ``[*B, T]`` with
agents ``[*B, T, N]`` becomes ``[B*T*N]`` items with the same nested keys, so DQNLoss, the
importance weights and the priorities are all per agent. Each agent transition carries its own
priority p = (|delta| + eps) ** alpha: a conflict that only one agent of an episode gets wrong is
replayed for that agent, not for its N-1 teammates.

Termination is the episode's (all agents on their goals), broadcast to every agent; time-limit
truncation bootstraps (terminated stays False); post-arrival transitions are kept.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from tensordict import TensorDict, TensorDictBase
from torchrl.data import (
    LazyMemmapStorage,
    LazyTensorStorage,
    Storage,
    TensorDictPrioritizedReplayBuffer,
)
from torchrl.data.replay_buffers.scheduler import LinearScheduler

from panama.env import keys as K
from panama.models.policy import ObservationShape
from panama.training.compact import CompactObservations

PRIORITY_KEY = "td_error"


@dataclass
class BufferConfig:
    """Prioritized replay (``buffer`` config group).

    Attributes:
        capacity: transitions kept (per-agent items); re-created empty at each graduation.
        alpha: priority exponent, p = (|delta| + eps) ** alpha.
        beta_init: importance-sampling exponent at the start of each stage.
        beta_end: importance-sampling exponent after ``beta_anneal_updates`` learning steps.
        beta_anneal_updates: learning steps over which beta goes linearly from init to end;
            the schedule restarts with each new buffer (each curriculum stage).
        priority_eps: eps added to |delta| so no transition gets zero probability.
        storage: ``memory`` (LazyTensorStorage, RAM) or ``memmap`` (LazyMemmapStorage, disk).
        scratch_dir: memmap directory; empty means ``<run dir>/replay``.
        compact: store observations bit-packed/quantized (see ``panama.training.compact``).
        vector_dtype: storage dtype of the vector observation when compact.
    """

    capacity: int = 2_000_000
    alpha: float = 0.6
    beta_init: float = 0.4
    beta_end: float = 1.0
    beta_anneal_updates: int = 200_000
    priority_eps: float = 1e-6
    storage: str = "memory"
    scratch_dir: str = ""
    compact: bool = True
    vector_dtype: str = "float16"

    def __post_init__(self) -> None:
        if self.capacity < 1:
            raise ValueError("buffer.capacity must be positive")
        if not 0.0 <= self.beta_init <= self.beta_end <= 1.0:
            raise ValueError("need 0 <= buffer.beta_init <= buffer.beta_end <= 1")
        if self.storage not in STORAGES:
            raise ValueError(f"buffer.storage must be one of {sorted(STORAGES)}")
        if self.vector_dtype not in ("float16", "float32"):
            raise ValueError("buffer.vector_dtype must be float16 or float32")


def _memory(capacity: int, scratch_dir: Path) -> Storage:
    return LazyTensorStorage(capacity)


def _memmap(capacity: int, scratch_dir: Path) -> Storage:
    scratch_dir.mkdir(parents=True, exist_ok=True)
    return LazyMemmapStorage(capacity, scratch_dir=str(scratch_dir), existsok=True)


STORAGES: dict[str, Callable[[int, Path], Storage]] = {"memory": _memory, "memmap": _memmap}


def make_replay_buffer(
    cfg: BufferConfig,
    batch_size: int,
    obs: ObservationShape | None = None,
    scratch_dir: Path | str = "replay",
) -> tuple[TensorDictPrioritizedReplayBuffer, LinearScheduler]:
    """A fresh, empty prioritized buffer and its beta schedule (call once per stage)."""
    obs = obs or ObservationShape()
    storage = STORAGES[cfg.storage](cfg.capacity, Path(cfg.scratch_dir or scratch_dir))
    transform = (
        CompactObservations(obs.spatial, vector_dtype=cfg.vector_dtype) if cfg.compact else None
    )
    rb = TensorDictPrioritizedReplayBuffer(
        alpha=cfg.alpha,
        beta=cfg.beta_init,
        eps=cfg.priority_eps,
        priority_key=PRIORITY_KEY,
        storage=storage,
        batch_size=batch_size,
        transform=transform,
    )
    beta = LinearScheduler(rb, "beta", final_value=cfg.beta_end, num_steps=cfg.beta_anneal_updates)
    return rb, beta


def update_priorities(rb: TensorDictPrioritizedReplayBuffer, sample: TensorDictBase) -> None:
    """Set p = (|delta| + eps) ** alpha for the sampled items.

    DQNLoss writes the *squared* TD error into ``sample["td_error"]``; the sampler computes
    ``(value + eps) ** alpha``, so hand it |delta| = sqrt(squared error).
    """
    squared = sample.get(PRIORITY_KEY)  # (M, 1) float32
    sample.set(PRIORITY_KEY, squared.clamp_min(0.0).sqrt())
    rb.update_tensordict_priority(sample)


def per_agent_transitions(batch: TensorDictBase) -> TensorDict:
    """Collector batch ``[*B, T]`` -> per-agent transitions ``[B*T*N]`` (keys under ``agents``).

    Keeps only what the loss reads: observation and action at t; observation, reward and the
    done flags at t+1. The episode's root ``terminated``/``truncated`` (``[..., 1]``) are
    broadcast to every agent, overriding whatever per-agent flags the env reports.
    """
    flat = batch.reshape(-1)  # (E,)
    agents = flat.get(K.AGENTS)  # (E, N)
    nxt = flat.get(("next", K.AGENTS))
    e, n = agents.batch_size
    terminated = flat.get(("next", "terminated")).unsqueeze(1).expand(e, n, 1)  # (E, N, 1) bool
    truncated = flat.get(("next", "truncated")).unsqueeze(1).expand(e, n, 1)
    now = TensorDict(
        observation=agents.get("observation"), action=agents.get("action"), batch_size=(e, n)
    )
    later = TensorDict(
        observation=nxt.get("observation"),
        reward=nxt.get("reward"),
        terminated=terminated.clone(),
        truncated=truncated.clone(),
        done=(terminated | truncated),
        batch_size=(e, n),
    )
    out = TensorDict(
        {K.AGENTS: now, "next": TensorDict({K.AGENTS: later}, batch_size=(e, n))}, batch_size=(e, n)
    )
    return out.reshape(-1)


def bytes_per_transition(rb: TensorDictPrioritizedReplayBuffer) -> float:
    """Storage bytes of one stored item (after the compact encoding), from the live storage."""
    storage = rb.storage
    if not storage.initialized:
        raise RuntimeError("extend the buffer once before measuring it")
    stored = storage._storage  # the preallocated (capacity, ...) TensorDict
    return float(sum(v.element_size() * v[0].numel() for v in stored.values(True, True)))
