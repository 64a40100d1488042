"""The one warm-up helper: once per process and key, marked before it runs."""

from __future__ import annotations

import numpy as np
import pytest

from panama.utils.warmup import swap_instance, warm_up


def test_each_key_runs_once():
    calls: list[str] = []
    assert warm_up(("test", "a"), lambda: calls.append("a"))
    assert not warm_up(("test", "a"), lambda: calls.append("a again"))
    assert warm_up(("test", "b"), lambda: calls.append("b"))
    assert calls == ["a", "b"]


def test_a_failing_warm_up_is_not_retried():
    def boom() -> None:
        raise RuntimeError("compile failed")

    with pytest.raises(RuntimeError, match="compile failed"):
        warm_up(("test", "boom"), boom)
    assert not warm_up(("test", "boom"), boom)


def test_swap_instance():
    blocked, starts, goals = swap_instance((3, 4))
    assert blocked.shape == (3, 4) and not blocked.any()
    np.testing.assert_array_equal(starts, [[0, 0], [0, 3]])
    np.testing.assert_array_equal(goals, [[0, 3], [0, 0]])
