"""D-Net timings per stage and per map on one core (prints a Markdown table).

    python benchmarks/bench_wireless.py [--repeat 5] [--maps warehouse-10-20-10-2-1 ...]

Stages are those of NetworkTwin (geometry, LoS ray-cast, shadowing fields, link budget, CQI/rate);
"total" is one cold build of the full SINR map (default config: ray-cast LoS, 10/10 dB shadowing),
"cached" a cache hit of build_network, "measure" one NetworkView.measure of 64 agents.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import argparse
import statistics
import time
import warnings
from pathlib import Path

import numpy as np
import torch

from panama.maps import make_map
from panama.wireless import NetworkTwin, WirelessConfig, build_network

STAGES = ("geometry", "los", "shadowing", "link_budget", "link")
DEFAULT_MAPS = ["warehouse-10-20-10-2-1", "random-32-32-10", "room-32-32-4", "maze-32-32-2",
                "empty-32-32", "den312d"]  # fmt: skip
DEN = Path(__file__).resolve().parents[1].parent / "shared" / "movingai" / "maps" / "den312d.map"


def _load(name: str):
    if name == "den312d":
        return make_map(DEN) if DEN.is_file() else None
    return make_map(name, seed=0)


def bench_map(name: str, repeat: int) -> dict[str, float] | None:
    grid = _load(name)
    if grid is None:
        return None
    cfg = WirelessConfig()
    runs: list[dict[str, float]] = []
    for seed in range(repeat):
        t0 = time.perf_counter()
        twin = NetworkTwin(grid, cfg, seed)
        t = dict(twin.timings)
        t["total"] = time.perf_counter() - t0
        runs.append(t)
    row = {k: statistics.median(r[k] for r in runs) for k in (*STAGES, "total")}
    net = build_network(grid, cfg, 0)
    t0 = time.perf_counter()
    for _ in range(100):
        build_network(grid, cfg, 0)
    row["cached"] = (time.perf_counter() - t0) / 100
    free = np.argwhere(grid.free)
    pos = torch.as_tensor(free[np.random.default_rng(0).choice(len(free), 64)])
    net.measure(pos)
    t0 = time.perf_counter()
    for _ in range(1000):
        net.measure(pos)
    row["measure"] = (time.perf_counter() - t0) / 1000
    row["cells"] = grid.height * grid.width
    row["sites"] = twin.deployment.num_sites
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="cold builds per map (median)")
    parser.add_argument("--maps", nargs="*", default=DEFAULT_MAPS)
    args = parser.parse_args()
    torch.set_num_threads(1)
    warnings.simplefilter("ignore", UserWarning)
    cols = ("geometry", "los", "shadowing", "link_budget", "link", "total")
    print(f"D-Net timings, median of {args.repeat} cold builds, 1 thread (ms; measure in µs)\n")
    print("| map | H×W | sites | " + " | ".join(cols) + " | cached build_network | measure(64) |")
    print("|---" * (len(cols) + 5) + "|")
    for name in args.maps:
        row = bench_map(name, args.repeat)
        if row is None:
            print(f"| {name} | (map file not found) |")
            continue
        grid = _load(name)
        vals = " | ".join(f"{1e3 * row[c]:.1f}" for c in cols)
        print(
            f"| {name} | {grid.height}×{grid.width} | {row['sites']} | {vals} | "
            f"{1e6 * row['cached']:.0f} µs | {1e6 * row['measure']:.1f} µs |"
        )


if __name__ == "__main__":
    main()
