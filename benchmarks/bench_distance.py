"""Time to build BFS distance fields on the warehouse map (one core).

Usage: python benchmarks/bench_distance.py [--repeats 20]
Prints a Markdown table: goals, best / median build time (cold, no cache) and cached lookup.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch

from panama.maps import make_map
from panama.planning import FieldCache, distance_fields


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", default="warehouse-10-20-10-2-1")
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()
    torch.set_num_threads(1)
    grid = make_map(args.map)
    free = np.argwhere(grid.free)
    rng = np.random.default_rng(0)
    distance_fields(grid, free[:2], cache=None)  # JIT warm-up (numba cache on disk)
    print(f"map {grid.name} {grid.height}x{grid.width}, {len(free)} free cells, one thread\n")
    print("| goals | cold best (ms) | cold median (ms) | cached (ms) | target |")
    print("|---:|---:|---:|---:|---|")
    for n in (8, 64, 256):
        goals = free[rng.choice(len(free), n, replace=False)]
        cold = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            distance_fields(grid, goals, cache=None)
            cold.append((time.perf_counter() - t0) * 1e3)
        cache = FieldCache()
        distance_fields(grid, goals, cache=cache)
        t0 = time.perf_counter()
        distance_fields(grid, goals, cache=cache)
        hot = (time.perf_counter() - t0) * 1e3
        target = "< 50 ms" if n == 256 else ""
        print(f"| {n} | {min(cold):.2f} | {statistics.median(cold):.2f} | {hot:.2f} | {target} |")


if __name__ == "__main__":
    main()
