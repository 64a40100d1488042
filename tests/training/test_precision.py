"""Which precision ``auto`` picks, and that fp32 really is a no-op context."""

from __future__ import annotations

import pytest
import torch

from panama.training import precision


@pytest.fixture(autouse=True)
def _fresh_cache():
    precision.cpu_has_native_bf16.cache_clear()
    yield
    precision.cpu_has_native_bf16.cache_clear()


@pytest.mark.parametrize(
    ("flags", "native"),
    [
        ("fpu sse avx2 avx512f avx512_bf16", True),
        ("fpu sse avx2 amx_tile amx_bf16", True),
        ("fpu sse avx2 avx512f", False),
        ("fpu avx512_bf16x", False),  # a longer flag name is not the flag
    ],
)
def test_cpu_flags_decide_auto(tmp_path, monkeypatch, flags: str, native: bool):
    info = tmp_path / "cpuinfo"
    info.write_text(f"processor\t: 0\nflags\t\t: {flags}\n")
    monkeypatch.setattr(precision, "Path", lambda _: info)
    assert precision.cpu_has_native_bf16() is native
    assert precision.resolve_precision("cpu", "auto") == ("bf16" if native else "fp32")
    assert precision.resolve_precision("cpu", "fp32") == "fp32"  # explicit choices win
    assert precision.resolve_precision("cpu", "bf16") == "bf16"


def test_missing_cpuinfo_means_fp32(monkeypatch, tmp_path):
    monkeypatch.setattr(precision, "Path", lambda _: tmp_path / "absent")
    assert precision.resolve_precision("cpu", "auto") == "fp32"


def test_autocast_contexts():
    x = torch.randn(4, 8)
    w = torch.randn(8, 3)
    with precision.autocast("cpu", "fp32"):
        assert (x @ w).dtype == torch.float32
    with precision.autocast("cpu", "bf16"):
        assert (x @ w).dtype == torch.bfloat16
    with pytest.raises(ValueError, match="precision"):
        precision.resolve_precision("cpu", "fp16")
