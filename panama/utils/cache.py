"""The one process-wide cache of the package: a thread-safe LRU bounded by the size of its values.

Distance fields, path tables, D-Net twins and the env's link tables are all "compute once per
(map, ...) and keep the recent ones", so they share this class. The bound is in bytes where the
values differ in size (a warehouse field is 10x a 32x32 one) and in entries where a value's
size is not worth computing (``sizeof=one_entry``).
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from collections.abc import Callable, Hashable
from threading import Lock
from typing import Any, Generic, TypeVar

import numpy as np

K = TypeVar("K", bound=Hashable)
V = TypeVar("V")


def content_hash(blocked: np.ndarray) -> str:
    """SHA-1 of an (H, W) bool obstacle grid's shape and bits: the map part of every cache key
    (equal layouts share entries whatever object or name they come with)."""
    arr = np.asarray(blocked, dtype=bool)
    digest = hashlib.sha1(np.asarray(arr.shape, dtype=np.int64).tobytes())
    digest.update(np.packbits(arr).tobytes())
    return digest.hexdigest()


def value_nbytes(value: Any) -> int:
    """Bytes held by a numpy array or torch tensor (``.nbytes``), or a tuple/list of them."""
    if isinstance(value, tuple | list):
        return sum(value_nbytes(v) for v in value)
    return int(value.nbytes)


def one_entry(_value: object) -> int:
    """Size function that counts entries instead of bytes."""
    return 1


class LRUCache(Generic[K, V]):
    """Least-recently-used cache whose values' total ``sizeof`` stays within ``max_size``.

    Inserting evicts the least recently used entries until the total fits again, but never the
    entry just inserted: a single value larger than the bound is still kept (alone), so a big
    map is computed once per call, not once per lookup. Values are shared, not copied; callers
    store read-only arrays.

    Attributes:
        max_size: the bound, in the unit of ``sizeof`` (bytes by default); may be raised at
            run time (the next insert honours it).
        hits, misses: lookup counters since construction or the last ``clear``.
    """

    def __init__(self, max_size: int, sizeof: Callable[[V], int] = value_nbytes) -> None:
        if max_size < 1:
            raise ValueError(f"max_size must be >= 1, got {max_size}")
        self.max_size = max_size
        self._sizeof = sizeof
        self._data: OrderedDict[K, tuple[V, int]] = OrderedDict()
        self._size = 0
        self._lock = Lock()
        self.hits = 0
        self.misses = 0

    def get(self, key: K) -> V | None:
        """The value of ``key`` (now the most recently used), or None."""
        with self._lock:
            entry = self._data.get(key)
            if entry is None:
                self.misses += 1
                return None
            self._data.move_to_end(key)
            self.hits += 1
            return entry[0]

    def put(self, key: K, value: V) -> V:
        """Store ``value`` unless ``key`` is already there; returns the value now cached.

        A present key keeps its first value, so concurrent builders of one entry all end up
        sharing the same object.
        """
        with self._lock:
            entry = self._data.get(key)
            if entry is not None:
                self._data.move_to_end(key)
                return entry[0]
            size = self._sizeof(value)
            self._data[key] = (value, size)
            self._size += size
            while self._size > self.max_size and len(self._data) > 1:
                _, (_, old) = self._data.popitem(last=False)
                self._size -= old
            return value

    def get_or_create(self, key: K, make: Callable[[], V]) -> V:
        """The cached value of ``key``, else ``make()`` stored under it (built outside the lock)."""
        hit = self.get(key)
        return hit if hit is not None else self.put(key, make())

    def clear(self) -> None:
        """Drop every entry and reset the counters."""
        with self._lock:
            self._data.clear()
            self._size = 0
            self.hits = self.misses = 0

    @property
    def size(self) -> int:
        """Total ``sizeof`` of the cached values (bytes by default)."""
        return self._size

    def keys(self) -> list[K]:
        """The cached keys, least recently used first."""
        with self._lock:
            return list(self._data)

    def __contains__(self, key: object) -> bool:
        return key in self._data

    def __len__(self) -> int:
        return len(self._data)


__all__ = ["LRUCache", "content_hash", "one_entry", "value_nbytes"]
