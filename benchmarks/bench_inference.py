"""Decision latency of a trained policy: per agent in a batch (torch) and for one robot (ONNX).

    python benchmarks/bench_inference.py                  # shipped ``panama`` if present
    python benchmarks/bench_inference.py --policy runs/x/last.pt --repeats 200

1. Batched (what a central evaluator or simulator does): the Q-network's forward pass and argmax
   over N agents' observations at once, N = 8 ... 512, torch on CPU in fp32 and in bf16 autocast
   (where the CPU has bf16 instructions), ``torch.inference_mode``; microseconds per agent.
2. Single robot (how PANAMA is deployed): one observation through the exported ONNX file with
   onnxruntime, one thread; microseconds per decision. Needs ``pip install 'panama[deploy]'``.
3. CS-PIBT (the shield of ``panama_cs``): one joint move settled over N agents' Q-value
   rankings on the policy's map, microseconds per agent.

Observations are real ones, recorded from the policy's own env config, so the numbers include
nothing but inference. Prints a markdown table; median of ``--repeats`` timed calls each.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from panama import keys
from panama.env import PanamaEnv
from panama.env.conflicts import bumped_targets
from panama.mapf.cs_pibt import cs_pibt_batch
from panama.training.checkpoint import load_qnet
from panama.training.precision import cpu_has_native_bf16

SIZES = (8, 16, 32, 64, 128, 256, 512)


def median_us(fn: Callable[[], object], repeats: int) -> float:
    for _ in range(max(3, repeats // 10)):  # warm-up (allocator, oneDNN kernels)
        fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e6 * statistics.median(times)


def recorded(env_cfg, n: int, steps: int = 3) -> tuple[torch.Tensor, torch.Tensor, PanamaEnv]:
    """Observations of n agents after a few random steps: (n, 4, V, V), (n, D) and the env."""
    env = PanamaEnv(dataclasses.replace(env_cfg, num_agents=n), batch_size=[], seed=1)
    td = env.reset()
    gen = torch.Generator().manual_seed(0)
    for _ in range(steps):
        td.set(keys.ACTION, torch.randint(0, 5, (n,), generator=gen))
        td = env.step(td).get("next")
    return td.get(keys.SPATIAL).clone(), td.get(keys.VECTOR).clone(), env


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--policy", default="panama", help="shipped name, checkpoint or run dir")
    ap.add_argument("--repeats", type=int, default=100)
    ap.add_argument("--threads", type=int, default=0, help="torch threads (0 = all cores)")
    args = ap.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    qnet, env_cfg = load_qnet(args.policy)
    bf16 = cpu_has_native_bf16()
    print(f"policy {args.policy}: map {env_cfg.map}, view {env_cfg.view_size}, "
          f"{sum(p.numel() for p in qnet.parameters()):,} parameters, torch threads "
          f"{torch.get_num_threads()}, bf16 {'yes' if bf16 else 'no'}\n")
    print("| N | torch fp32 µs/agent | torch bf16 µs/agent | CS-PIBT µs/agent |")
    print("|---:|---:|---:|---:|")
    for n in SIZES:
        spatial, vector, env = recorded(env_cfg, n)

        def forward(autocast: bool, s=spatial, v=vector) -> torch.Tensor:
            ctx = torch.autocast("cpu", dtype=torch.bfloat16) if autocast else contextlib.nullcontext()
            with torch.inference_mode(), ctx:
                return qnet(s, v).argmax(-1)

        fp32 = median_us(lambda: forward(False), args.repeats) / n
        half = median_us(lambda: forward(True), args.repeats) / n if bf16 else float("nan")
        with torch.inference_mode():
            q = qnet(spatial, vector)
        state = env.state
        targets = torch.stack([bumped_targets(state.cell, torch.full_like(state.cell, a),
                                              state.free, env.width) for a in range(5)], -1)
        ranked = torch.gather(targets, -1, q.argsort(-1, descending=True)[None]).numpy()
        cell, prio = state.cell.numpy(), np.random.default_rng(0).random((1, n))
        cs_pibt_batch(cell, ranked, prio, env.height * env.width)  # compile outside the clock
        cs = median_us(lambda c=cell, r=ranked, p=prio, e=env: cs_pibt_batch(
            c, r, p, e.height * e.width), args.repeats) / n
        print(f"| {n} | {fp32:.1f} | {half:.1f} | {cs:.2f} |")

    try:
        from panama.deploy import OnnxPolicy, export_onnx

        with tempfile.TemporaryDirectory() as tmp:
            path = export_onnx(args.policy, Path(tmp) / "policy.onnx")
            robot = OnnxPolicy(path, threads=1)
            spatial, vector, _ = recorded(env_cfg, 8)
            s, v = spatial[:1].numpy(), vector[:1].numpy()
            one = median_us(lambda: robot.act(s, v), args.repeats * 5)
        print(f"\nsingle robot, onnxruntime (1 thread): {one:.0f} µs per decision")
    except ImportError as exc:
        print(f"\nsingle robot: skipped ({exc})")


if __name__ == "__main__":
    main()
