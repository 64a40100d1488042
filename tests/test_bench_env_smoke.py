"""benchmarks/bench_env.py runs end to end (no POGEMA) and prints one row per configuration."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_bench_env_prints_a_row_per_configuration():
    out = subprocess.run(
        [sys.executable, str(REPO / "benchmarks" / "bench_env.py"), "--maps", "empty-8-8",
         "--agents", "2", "3", "--batch", "3", "--steps", "4", "--repeats", "1", "--no-pogema",
         "--raw"],
        check=True, capture_output=True, text=True, timeout=240,
    ).stdout.strip().splitlines()
    assert out[0].split() == ["map", "N", "B", "panama/s", "GB/s", "raw/s"]
    rows = [line.split() for line in out[1:]]
    assert [(r[0], r[1], r[2]) for r in rows] == [("empty-8-8", "2", "3"), ("empty-8-8", "3", "3")]
    for r in rows:
        steps_per_s, gbps, raw = float(r[3]), float(r[4]), float(r[5])
        assert steps_per_s > 0 and raw > 0
        # GB/s is the observation bytes: (4*15*15 + 13) float32 per agent-step
        assert abs(gbps - steps_per_s * 4 * (4 * 225 + 13) / 1e9) < 0.006
