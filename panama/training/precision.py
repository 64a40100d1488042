"""Which arithmetic the learner's forward passes use: bf16 autocast where it is native.

On CPUs with AVX512-BF16 or AMX-BF16 (Intel Cooper Lake / Sapphire Rapids and later, AMD Zen 4)
oneDNN runs bf16 convolutions and matrix products several times faster than fp32; elsewhere bf16
is emulated and slower, so ``auto`` falls back to fp32. On CUDA, ``auto`` uses bf16 where the GPU
supports it (Ampere and later). Autocast keeps the weights, the optimizer and the loss in fp32;
only the convolutions and matrix products run in bf16.
"""

from __future__ import annotations

import contextlib
import functools
from contextlib import AbstractContextManager
from pathlib import Path

import torch

_CPU_BF16_FLAGS = ("avx512_bf16", "amx_bf16")


@functools.cache
def cpu_has_native_bf16() -> bool:
    """True when /proc/cpuinfo lists a native bf16 instruction set (Linux; False elsewhere)."""
    try:
        flags = Path("/proc/cpuinfo").read_text()
    except OSError:
        return False
    return any(flag in flags.split() for flag in _CPU_BF16_FLAGS)


def resolve_precision(device: torch.device | str, precision: str) -> str:
    """``bf16`` or ``fp32`` for ``precision`` in {auto, bf16, fp32} on ``device``."""
    if precision not in ("auto", "bf16", "fp32"):
        raise ValueError(f"precision must be auto, bf16 or fp32, got {precision!r}")
    if precision != "auto":
        return precision
    device = torch.device(device)
    if device.type == "cuda":
        return "bf16" if torch.cuda.is_bf16_supported() else "fp32"
    if device.type == "cpu":
        return "bf16" if cpu_has_native_bf16() else "fp32"
    return "fp32"


def autocast(device: torch.device | str, precision: str) -> AbstractContextManager[object]:
    """The autocast context for ``precision`` on ``device`` (a no-op for fp32)."""
    device = torch.device(device)
    if resolve_precision(device, precision) == "fp32":
        return contextlib.nullcontext()
    return torch.autocast(device_type=device.type, dtype=torch.bfloat16)
