"""The one LRU cache: eviction order, byte accounting, exact contents after each operation."""

from __future__ import annotations

import threading

import numpy as np
import pytest
import torch

from panama.utils.cache import LRUCache, one_entry, value_nbytes


def _arr(nbytes: int, fill: int = 0) -> np.ndarray:
    return np.full(nbytes, fill, dtype=np.uint8)


def test_value_nbytes_of_arrays_tensors_and_tuples():
    assert value_nbytes(np.zeros((3, 4), np.int32)) == 48
    assert value_nbytes(torch.zeros(5, dtype=torch.int16)) == 10
    assert value_nbytes((np.zeros(2, np.float64), torch.zeros(3, dtype=torch.bool))) == 19
    assert one_entry(object()) == 1


def test_eviction_is_least_recently_used_first_and_bytes_add_up():
    cache: LRUCache[str, np.ndarray] = LRUCache(100)
    for key in "abc":
        cache.put(key, _arr(30))
    assert cache.keys() == ["a", "b", "c"] and cache.size == 90
    assert cache.get("a") is not None  # "a" is now the most recent
    assert cache.keys() == ["b", "c", "a"]
    cache.put("d", _arr(30))  # 120 > 100: the least recently used ("b") goes
    assert cache.keys() == ["c", "a", "d"] and cache.size == 90
    cache.put("e", _arr(50))  # 140 -> drop "c" (110), then "a" (80)
    assert cache.keys() == ["d", "e"] and cache.size == 80
    assert "b" not in cache and "d" in cache and len(cache) == 2


def test_an_oversized_value_is_kept_alone():
    cache: LRUCache[str, np.ndarray] = LRUCache(100)
    cache.put("small", _arr(10))
    big = cache.put("big", _arr(500))
    assert cache.keys() == ["big"] and cache.size == 500 and cache.get("big") is big


def test_put_keeps_the_first_value_and_counts_hits_and_misses():
    cache: LRUCache[str, np.ndarray] = LRUCache(1000)
    first, second = _arr(8, 1), _arr(8, 2)
    assert cache.put("k", first) is first
    assert cache.put("k", second) is first  # present: the cached value wins, size unchanged
    assert cache.size == 8
    assert cache.get("missing") is None and cache.get("k") is first
    assert (cache.hits, cache.misses) == (1, 1)
    cache.clear()
    assert len(cache) == 0 and cache.size == 0 and (cache.hits, cache.misses) == (0, 0)


def test_get_or_create_builds_once():
    cache: LRUCache[int, list[int]] = LRUCache(3, sizeof=one_entry)
    calls = []

    def make(i: int) -> list[int]:
        calls.append(i)
        return [i]

    for i in (1, 2, 1, 3, 4, 1):
        assert cache.get_or_create(i, lambda i=i: make(i)) == [i]
    # 1 built once (still cached at its third use), 4 evicted 2, the last 1 refreshed it
    assert calls == [1, 2, 3, 4]
    assert cache.keys() == [3, 4, 1] and cache.size == 3


def test_raising_the_bound_at_run_time_is_honoured_on_the_next_insert():
    cache: LRUCache[str, np.ndarray] = LRUCache(20)
    cache.put("a", _arr(20))
    cache.max_size = 40
    cache.put("b", _arr(20))
    assert cache.keys() == ["a", "b"]
    cache.max_size = 20
    cache.put("c", _arr(20))
    assert cache.keys() == ["c"]


def test_concurrent_puts_keep_the_accounting_exact():
    cache: LRUCache[int, np.ndarray] = LRUCache(10_000)

    def work(offset: int) -> None:
        for i in range(200):
            cache.put((offset + i) % 300, _arr(10))
            cache.get((offset + 2 * i) % 300)

    threads = [threading.Thread(target=work, args=(o,)) for o in (0, 100, 200)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert cache.size == 10 * len(cache) and len(cache) == 300


def test_a_bound_below_one_is_rejected():
    with pytest.raises(ValueError, match="max_size"):
        LRUCache(0)


def test_content_hash_is_the_grid_maps_key():
    from panama.maps import GridMap
    from panama.utils.cache import content_hash

    blocked = np.zeros((2, 3), dtype=bool)
    blocked[0, 1] = True
    assert content_hash(blocked) == GridMap(blocked).content_hash
    assert content_hash(blocked.astype(np.uint8)) == content_hash(blocked)
    assert content_hash(blocked) != content_hash(blocked.reshape(3, 2))  # the shape counts
