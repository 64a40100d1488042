"""Once-per-process warm-ups: run compiled code on a tiny instance before anything is timed.

numba compiles a kernel (or loads it from its on-disk cache) at its first call, which takes
seconds; a planner timed against a time limit must not pay that inside the limit. Each warm-up
runs once per process and key, the first time anyone asks for it.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from threading import Lock

import numpy as np

_DONE: set[Hashable] = set()
_LOCK = Lock()


def warm_up(key: Hashable, run: Callable[[], object]) -> bool:
    """Call ``run()`` unless ``key`` was warmed up already in this process; True if it ran.

    The key is marked before ``run`` starts, so a warm-up that raises is not retried (the real
    call that follows raises the same error where it is meaningful).
    """
    with _LOCK:
        if key in _DONE:
            return False
        _DONE.add(key)
    run()
    return True


def swap_instance(shape: tuple[int, int] = (2, 3)) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The warm-up instance: an empty ``shape`` grid where two agents swap the ends of row 0
    (small, and it exercises the conflict paths of every planner).

    Returns:
        blocked (H, W) bool, starts (2, 2) int64 and goals (2, 2) int64 (row, col).
    """
    h, w = shape
    blocked = np.zeros((h, w), dtype=bool)
    starts = np.array([[0, 0], [0, w - 1]], dtype=np.int64)
    return blocked, starts, starts[::-1].copy()


__all__ = ["swap_instance", "warm_up"]
