"""Prioritized replay of per-agent transitions (TorchRL ``TensorDictPrioritizedReplayBuffer``).

Items are the per-agent n-step transitions of ``panama.training.transitions``, so the loss, the
importance weights and the priorities are all per agent. Each agent transition carries its own
priority p = (|delta| + eps) ** alpha: a conflict that only one agent of an episode gets wrong is
replayed for that agent, not for its N-1 teammates. Demonstrations (DQfD) are written first and
then protected: the writer wraps around behind them, so the agent's own data never overwrites
them, and their priorities carry a bonus.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import torch
from tensordict import TensorDictBase
from torchrl.data import (
    LazyMemmapStorage,
    LazyTensorStorage,
    Storage,
    TensorDictPrioritizedReplayBuffer,
)
from torchrl.data.replay_buffers.scheduler import LinearScheduler
from torchrl.data.replay_buffers.writers import TensorDictRoundRobinWriter

from panama import keys
from panama.keys import ObservationShape
from panama.training.compact import CompactObservations
from panama.training.transitions import EXPERT
from panama.utils.compat import require_replay_extension
from panama.utils.validate import require_in, require_int

PRIORITY_KEY = keys.PRIORITY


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
        require_int("buffer.capacity", self.capacity, 1)
        if not 0.0 <= self.beta_init <= self.beta_end <= 1.0:
            raise ValueError("need 0 <= buffer.beta_init <= buffer.beta_end <= 1")
        require_in("buffer.storage", self.storage, sorted(STORAGES))
        require_in("buffer.vector_dtype", self.vector_dtype, ("float16", "float32"))


class ProtectedPrefixWriter(TensorDictRoundRobinWriter):
    """Round-robin writer that never overwrites the first ``protected`` slots.

    ``protect()`` after writing the demonstrations freezes everything written so far; later
    writes cycle through slots ``[protected, capacity)``.
    """

    def __init__(self) -> None:
        super().__init__()
        self.protected = 0

    def protect(self) -> int:
        """Freeze the slots written so far; returns how many are protected."""
        if self._write_count != self._cursor:
            raise RuntimeError("protect() must follow the first writes, before any wrap-around")
        self.protected = self._cursor
        return self.protected

    def extend(self, data: TensorDictBase) -> torch.Tensor:  # type: ignore[override]
        size = self._storage._max_size_along_dim0(batched_data=data)
        free = size - self.protected
        if free <= 0:
            raise RuntimeError(f"buffer of {size} holds {self.protected} protected items")
        raw = torch.arange(self._cursor, self._cursor + len(data), dtype=torch.long)
        index = self.protected + (raw - self.protected) % free  # (M,) int64
        self._cursor = int(self.protected + (self._cursor + len(data) - self.protected) % free)
        self._write_count += len(data)
        data.set(keys.INDEX, index)
        self._storage.set(index, data)
        self._mark_update_entities(index)
        return index

    def _empty(self, empty_write_count: bool = True) -> None:
        super()._empty(empty_write_count)
        self.protected = 0

    def state_dict(self) -> dict[str, object]:
        return super().state_dict() | {"protected": self.protected}

    def load_state_dict(self, state_dict: dict[str, object]) -> None:
        self.protected = int(state_dict.pop("protected", 0))  # type: ignore[call-overload]
        super().load_state_dict(state_dict)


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
    """A fresh, empty prioritized buffer and its beta schedule (call once per stage).

    Raises:
        ReplayExtensionError: TorchRL's prioritized-replay extension does not load with the
            installed torch (the message names the versions found and needed).
    """
    require_replay_extension()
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
    rb._writer = ProtectedPrefixWriter()  # the constructor takes no writer argument
    rb._writer.register_storage(rb._storage)
    beta = LinearScheduler(rb, "beta", final_value=cfg.beta_end, num_steps=cfg.beta_anneal_updates)
    return rb, beta


def update_priorities(
    rb: TensorDictPrioritizedReplayBuffer,
    sample: TensorDictBase,
    abs_td: torch.Tensor,
    expert_bonus: float = 0.0,
) -> None:
    """Set p = (|delta| + eps + bonus * expert) ** alpha for the sampled items.

    ``abs_td`` is |delta| (M,) from the loss; DQfD's demonstration bonus eps_d is added for the
    items flagged ``("agents", "expert")`` so demonstrations keep being replayed. The sampler
    adds eps and raises to alpha itself.
    """
    priority = abs_td.detach().float().reshape(-1).cpu()
    expert = sample.get(EXPERT, None)
    if expert_bonus and expert is not None:
        priority = priority + expert_bonus * expert.reshape(-1).float().cpu()
    rb.update_priority(sample.get(keys.INDEX), priority)


def bytes_per_transition(rb: TensorDictPrioritizedReplayBuffer) -> float:
    """Storage bytes of one stored item (after the compact encoding), from the live storage."""
    storage = rb.storage
    if not storage.initialized:
        raise RuntimeError("extend the buffer once before measuring it")
    stored = storage._storage  # the preallocated (capacity, ...) TensorDict
    return float(sum(v.element_size() * v[0].numel() for v in stored.values(True, True)))
