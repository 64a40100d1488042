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


DEVICE_TYPES = ("cpu", "cuda", "mps")


def require_device(where: str, value: Any, *, allow_auto: bool = False) -> Any:
    """``value`` as a ``torch.device`` this machine has (``"auto"`` passes through when
    ``allow_auto``); torch's own errors name neither the setting nor what would work."""
    import torch  # here: the configs that call this import no torch themselves

    if allow_auto and value == "auto":
        return value
    expected = "cpu, cuda, cuda:<index> or mps" + (" (or auto)" if allow_auto else "")
    try:
        device = torch.device(value)
    except (RuntimeError, TypeError, ValueError):
        raise ValueError(f"{where} must be a torch device: {expected}; got {value!r}") from None
    if device.type not in DEVICE_TYPES:
        raise ValueError(f"{where} must be a torch device: {expected}; got {value!r}")
    if device.type == "cuda":
        count = torch.cuda.device_count() if torch.cuda.is_available() else 0
        if count == 0:
            raise ValueError(f"{where}={value!r}: no CUDA GPU is available on this machine "
                             f"(torch.cuda.is_available() is False); use {where}=cpu")
        if device.index is not None and device.index >= count:
            raise ValueError(f"{where}={value!r}: this machine has {count} CUDA GPU(s), "
                             f"cuda:0 to cuda:{count - 1}")
    if device.type == "mps" and not torch.backends.mps.is_available():
        raise ValueError(f"{where}={value!r}: MPS is not available on this machine; use "
                         f"{where}=cpu")
    return device


def require_ints(where: str, value: Any) -> list[int]:
    """``value`` (one int or a list) as a list of ints; a YAML string such as ``abc`` or
    ``1.5`` is refused with the setting's name instead of ``invalid literal for int()``."""
    items = value if isinstance(value, list | tuple) else [value]
    out = []
    for item in items:
        ok = isinstance(item, numbers.Integral) and not isinstance(item, bool)
        if isinstance(item, str) and item.strip().lstrip("+-").isdigit():
            item, ok = int(item), True
        if not ok:
            raise ValueError(f"{where} must be an integer or a list of integers, got {item!r} "
                             f"(in {where}={value!r})")
        out.append(int(item))
    return out


__all__ = [
    "DEVICE_TYPES",
    "require_batch_size",
    "require_bool",
    "require_device",
    "require_in",
    "require_int",
    "require_ints",
    "require_number",
    "require_range",
]
