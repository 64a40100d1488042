"""Checks that config ``__post_init__`` methods share, so every bad value gets the same message.

Each check raises ValueError naming the offending field (``where``, e.g. ``"EnvConfig.num_agents"``
or ``"demos.episodes"``) and the value it got. Bools are rejected where a number is expected:
YAML's ``true`` is no count.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Collection, Sequence
from typing import Any


def require_int(where: str, value: Any, lo: int = 0) -> int:
    """``value`` as an int >= ``lo``."""
    if isinstance(value, bool) or not isinstance(value, int) or value < lo:
        raise ValueError(f"{where} must be an int >= {lo}, got {value!r}")
    return value


def require_number(
    where: str,
    value: Any,
    *,
    positive: bool = False,
    nonneg: bool = False,
    allow_inf: bool = False,
) -> float:
    """``value`` as a finite float (or infinite with ``allow_inf``), > 0 / >= 0 if asked."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{where} must be a number, got {value!r}")
    v = float(value)
    if math.isnan(v) or (math.isinf(v) and not allow_inf):
        raise ValueError(f"{where} must be a finite number, got {value!r}")
    if positive and not v > 0:
        raise ValueError(f"{where} must be > 0, got {value!r}")
    if nonneg and not v >= 0:
        raise ValueError(f"{where} must be >= 0, got {value!r}")
    return v


def require_range(where: str, value: Any, lo: float, hi: float, bounds: str = "[]") -> float:
    """``value`` as a finite float in the interval ``lo, hi``; ``bounds`` is ``"[]"``, ``"[)"``,
    ``"(]"`` or ``"()"`` (which ends are included), and the message writes it that way."""
    if bounds not in ("[]", "[)", "(]", "()"):
        raise ValueError(f"bounds must be one of [], [), (], (), got {bounds!r}")
    v = require_number(where, value)
    above = v >= lo if bounds[0] == "[" else v > lo
    below = v <= hi if bounds[1] == "]" else v < hi
    if not (above and below):
        raise ValueError(f"{where} must be in {bounds[0]}{lo:g}, {hi:g}{bounds[1]}, got {value!r}")
    return v


def require_in(where: str, value: Any, options: Collection[Any]) -> Any:
    """``value`` if it is one of ``options`` (listed in the message as given)."""
    if value not in options:
        raise ValueError(f"{where} must be one of {options}, got {value!r}")
    return value


def require_bool(where: str, value: Any) -> bool:
    """``value`` if it is a real bool (not 0/1 or a string)."""
    if not isinstance(value, bool):
        raise ValueError(f"{where} must be a bool, got {value!r}")
    return value


def require_batch_size(where: str, value: Any) -> tuple[int, ...]:
    """``value`` as a batch shape: ``()`` or sizes that are all ints >= 1 (a 0 or -1 would
    otherwise fail deep inside TensorDict, far from the argument that caused it)."""
    if isinstance(value, numbers.Integral) and not isinstance(value, bool):
        value = (value,)
    if not isinstance(value, Sequence) or isinstance(value, str):
        raise ValueError(f"{where} must be () or a list of sizes >= 1, got {value!r}")
    sizes = tuple(value)
    if any(isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 1 for n in sizes):
        raise ValueError(f"{where} must be () or a list of sizes >= 1, got {list(sizes)!r}")
    return tuple(int(n) for n in sizes)


__all__ = [
    "require_batch_size",
    "require_bool",
    "require_in",
    "require_int",
    "require_number",
    "require_range",
]
