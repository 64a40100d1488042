"""Env throughput: PanamaEnv agent-steps/s vs POGEMA 1.4.0 on the same maps and agent counts.

Random actions, observations built every step, one process, torch.set_num_threads(1). PanamaEnv
steps B envs at once (B per agent count below, or --batch); POGEMA steps one env (15x15 view,
obs_radius=7, its default "priority" collision system, on_target="nothing" so every agent keeps
acting as in PanamaEnv). Both run the same .map file (the MovingAI map, or the generated
instance written to a temporary file) with no episode reset inside the timed loop. Each number
is the best of --repeats runs (the machine may be shared); "ratio" divides the best runs,
"median" the medians of the runs.

POGEMA runs as a subprocess in its own venv, benchmarks/.venv-pogema, created on first use with
`python3 -m venv` + `pip install pogema==1.4.0` (pogema 1.4.0 pins gymnasium 0.28.1 and
numpy<=1.26.4, which is why it cannot share panama's venv).

"GB/s" is the observation bytes PanamaEnv writes: (4*V*V + 3 + 2k) float32 per agent-step.
With --action-check, "check us" is what reading the action costs beyond the reshape it used
to be (the range check against the action spec: one aminmax over the B*N indices and two
scalar reads; best of many calls) and "check %" its share of one step at the best rate.

    .venv/bin/python benchmarks/bench_env.py                # full table
    .venv/bin/python benchmarks/bench_env.py --agents 64 --no-pogema
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path

import torch
from tensordict import TensorDict

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from panama.env import EnvConfig, PanamaEnv  # noqa: E402
from panama.env.actions import action_indices  # noqa: E402
from panama.maps import make_map, save_map  # noqa: E402

POGEMA_VENV = REPO / "benchmarks" / ".venv-pogema"
POGEMA_PEER = REPO / "benchmarks" / "pogema_peer.py"
DEFAULT_MAPS = ("random-32-32-10", "warehouse-10-20-10-2-1")


def default_batch(agents: int, cells: int) -> int:
    """Envs per PanamaEnv: about 2048 agent-steps per call (the per-call overhead is amortized
    while the step's working set still sits in cache), with at most about 2^20 map cells in all
    (the per-env layers are gathered from)."""
    return max(1, min(2048 // agents, 2**20 // cells))


def movingai_dir() -> Path:
    env = os.environ.get("PANAMA_MOVINGAI_DIR")
    return Path(env) if env else REPO.parent / "shared" / "movingai"


def map_file(name: str, tmp: Path) -> Path:
    """The MovingAI file if present, else the generated instance saved as a .map."""
    cand = movingai_dir() / "maps" / f"{name}.map"
    if cand.is_file():
        return cand
    out = tmp / f"{name}.map"
    save_map(make_map(name, seed=0), out)
    return out


def ensure_pogema_venv() -> Path:
    python = POGEMA_VENV / "bin" / "python"
    if not python.exists():
        print(f"creating {POGEMA_VENV} (pip install pogema==1.4.0) ...", flush=True)
        subprocess.run([sys.executable if sys.platform == "win32" else "python3", "-m", "venv",
                        str(POGEMA_VENV)], check=True)
        subprocess.run([str(python), "-m", "pip", "install", "-q", "pogema==1.4.0"], check=True)
    return python


class PanamaRun:
    """One PanamaEnv with random actions; ``time()`` returns agent-steps/s of one timed chunk."""

    def __init__(self, path: Path, agents: int, batch: int, raw: bool = False) -> None:
        cfg = EnvConfig(map=str(path), num_agents=agents, max_steps=10**9)
        self.env = PanamaEnv(cfg, batch_size=[batch], seed=0)
        self.td = self.env.reset()
        gen = torch.Generator().manual_seed(0)
        self.actions = [torch.randint(0, 5, (batch, agents), generator=gen) for _ in range(32)]
        self.agents, self.batch, self.raw = agents, batch, raw
        self.run(10)  # warm-up

    def run(self, n: int) -> None:
        env, shape = self.env, (self.batch, self.agents)
        for i in range(n):
            if self.raw:
                env._step(TensorDict({"agents": TensorDict({"action": self.actions[i % 32]},
                                                           batch_size=shape)},
                                     batch_size=[self.batch]))
            else:
                self.td["agents", "action"] = self.actions[i % 32]
                self.td = env.step(self.td)["next"]

    def time(self, steps: int) -> float:
        t0 = time.perf_counter()
        self.run(steps)
        return steps * self.batch * self.agents / (time.perf_counter() - t0)


def action_check_s(action: torch.Tensor, batch: int, agents: int) -> float:
    """Seconds the env's action read spends beyond a plain reshape (best of many calls)."""
    def best(fn) -> float:
        return min(timeit.repeat(fn, number=200, repeat=7)) / 200

    checked = best(lambda: action_indices(action, "index", batch, agents, (batch,)))
    return max(0.0, checked - best(lambda: action.reshape(batch, agents)))


def bench_pogema(python: Path, path: Path, agents: int, steps: int, repeats: int) -> float:
    # Without PYTHONPATH: a checkout on it exposes panama's gymnasium entry point, which
    # pogema's older gymnasium would try to load (and panama needs torch, absent there).
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    out = subprocess.run([str(python), str(POGEMA_PEER), "--map-file", str(path), "--agents",
                          str(agents), "--steps", str(steps), "--repeats", str(repeats)],
                         check=True, capture_output=True, text=True, env=env)
    return json.loads(out.stdout.strip().splitlines()[-1])["agent_steps_per_s"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--maps", nargs="+", default=list(DEFAULT_MAPS))
    parser.add_argument("--agents", type=int, nargs="+", default=[8, 64, 256])
    parser.add_argument("--batch", type=int, nargs="+", default=None,
                        help="PanamaEnv batch sizes to try (default: per agent count)")
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--no-pogema", action="store_true")
    parser.add_argument("--raw", action="store_true", help="also time env._step directly")
    parser.add_argument("--action-check", action="store_true",
                        help="also time the action range check and its share of a step")
    args = parser.parse_args()
    torch.set_num_threads(1)
    cfg = EnvConfig()
    shape = cfg.observation_shape
    obs_bytes = 4 * (math.prod(shape.spatial) + shape.vector)  # float32 per agent-step
    python = None if args.no_pogema else ensure_pogema_venv()
    header = f"{'map':24s} {'N':>4s} {'B':>4s} {'panama/s':>10s} {'GB/s':>6s}"
    header += f" {'raw/s':>10s}" if args.raw else ""
    header += f" {'check us':>9s} {'check %':>8s}" if args.action_check else ""
    header += "" if args.no_pogema else f" {'pogema/s':>10s} {'ratio':>6s} {'median':>6s}"
    print(header)
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.maps:
            path = map_file(name, Path(tmp))
            for n in args.agents:
                cells = make_map(str(path)).blocked.size
                for b in args.batch or [default_batch(n, cells)]:
                    # alternate PanamaEnv and POGEMA chunks so both see the same machine load
                    ours, raw = PanamaRun(path, n, b), None
                    if args.raw:
                        raw = PanamaRun(path, n, b, raw=True)
                    mine, mine_raw, peer = [], [0.0], []
                    for _ in range(args.repeats):
                        mine.append(ours.time(args.steps))
                        if raw is not None:
                            mine_raw.append(raw.time(args.steps))
                        if python is not None:
                            peer.append(bench_pogema(python, path, n, args.steps, 1))
                    best = max(mine)
                    line = f"{name:24s} {n:4d} {b:4d} {best:10.0f} {best * obs_bytes / 1e9:6.2f}"
                    if raw is not None:
                        line += f" {max(mine_raw):10.0f}"
                    if args.action_check:
                        cost = action_check_s(ours.actions[0], b, n)
                        line += f" {cost * 1e6:9.1f} {100 * cost * best / (b * n):8.2f}"
                    if python is not None:
                        ratio_med = statistics.median(mine) / statistics.median(peer)
                        line += f" {max(peer):10.0f} {best / max(peer):6.1f} {ratio_med:6.1f}"
                    print(line, flush=True)
                    del ours, raw


if __name__ == "__main__":
    main()
