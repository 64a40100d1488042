"""POGEMA side of benchmarks/bench_env.py; runs inside benchmarks/.venv-pogema (pogema==1.4.0).

Not importable from panama's venv (pogema pins gymnasium 0.28.1 and numpy<=1.26.4).
Prints one JSON line per (map, agents): best agent-steps/s over the repeats.

    benchmarks/.venv-pogema/bin/python benchmarks/pogema_peer.py --map-file M.map --agents 8 64
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path


def movingai_to_pogema(path: Path) -> str:
    """MovingAI .map -> POGEMA map string ('.' free, '#' blocked)."""
    lines = path.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().lower() == "map") + 1
    rows = [line.rstrip("\n") for line in lines[start:] if line.strip()]
    return "\n".join("".join("." if ch in ".G" else "#" for ch in row) for row in rows)


def measure(grid: str, agents: int, steps: int, repeats: int, seed: int) -> dict:
    import numpy as np
    from pogema import GridConfig, pogema_v0

    cfg = GridConfig(map=grid, num_agents=agents, obs_radius=7, seed=seed,
                     max_episode_steps=steps + 1, on_target="nothing")
    env = pogema_v0(grid_config=cfg)
    rng = np.random.default_rng(seed)
    best = 0.0
    for _ in range(repeats):
        env.reset(seed=seed)
        actions = rng.integers(0, 5, size=(steps, agents)).tolist()
        t0 = time.perf_counter()
        for a in actions:
            obs, *_ = env.step(a)
        dt = time.perf_counter() - t0
        best = max(best, steps * agents / dt)
    return {"agents": agents, "agent_steps_per_s": best, "collision_system": cfg.collision_system,
            "obs_shape": list(np.asarray(obs[0]).shape)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--map-file", type=Path, required=True)
    parser.add_argument("--agents", type=int, nargs="+", default=[8, 64, 256])
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    grid = movingai_to_pogema(args.map_file)
    for n in args.agents:
        row = measure(grid, n, args.steps, args.repeats, args.seed)
        row["map"] = args.map_file.stem
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
