"""Training throughput on this machine: collection, learner updates, and the loop's time split.

    python benchmarks/bench_train.py                 # ~5 minutes on a 2-core box
    python benchmarks/bench_train.py --seconds 20 --workers 1 2 4
    python benchmarks/bench_train.py --only collection   # the collector table alone, ~2 minutes

1. Collection: agent-steps/s of MultiAsyncCollector with 1 and 2 workers (and the in-process
   Collector), stage-0 env (random-32-32-10, N=2, B=16 per worker), epsilon-greedy actor with the
   default Q-network, no learning; then ``collector=ray`` (TorchRL's RayCollector, the workers
   as Ray actors on a private local cluster) with the same workers, its ratio to
   MultiAsyncCollector, and the bytes one batch and one weight push carry.
2. Learner: learned transitions/s of the previous default (TorchRL DQNLoss + SoftUpdate, fp32,
   batch 64, TD(0)) and of QLoss at batch 64/256/512 in fp32 and bf16 (3-step + margin), side by
   side in interleaved rounds so every case sees the same machine load. Each update is PRB
   sample + decode, loss, backward, clip, AdamW, soft update, priority update, beta step, on a
   buffer of real stage-0 transitions.
3. Loop: the full Trainer (async collector, 2 workers, stage 0, no demonstrations) for a fixed
   budget, previous and new configuration and learner threads 1 vs 2; share of wall time per
   named timing block (collect = waiting for a batch).
Prints markdown tables (docs/experiments/2026-12-15-learner-throughput.md records a run).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import torch
from torchrl._utils import timeit
from torchrl.objectives import SoftUpdate

from panama.models import build_qnet, make_exploration, make_qvalue_policy
from panama.training import TrainConfig, Trainer
from panama.training.buffer import (
    BufferConfig,
    bytes_per_transition,
    make_replay_buffer,
    update_priorities,
)
from panama.training.checkpoint import CheckpointConfig, observation_shape
from panama.training.collector import (
    CollectorConfig,
    close_collector,
    make_collector,
    make_train_env,
)
from panama.training.curriculum import CurriculumConfig, stage_env_config
from panama.training.dqfd.demos import DemoConfig
from panama.training.loss import (
    AlgoConfig,
    OptimConfig,
    QLoss,
    learn_step,
    make_optimizer,
    torchrl_dqn_loss,
)
from panama.training.precision import resolve_precision
from panama.training.run_logger import LoggerConfig
from panama.training.transitions import per_agent_transitions


def _policy(cfg: TrainConfig):
    return make_qvalue_policy(build_qnet(cfg.model, observation_shape(cfg.env)))


def _stage0(cfg: TrainConfig):
    return stage_env_config(cfg.env, cfg.curriculum.stages[0])


def bench_collection(kind: str, workers: int, seconds: float, start_method: str) -> float:
    rate, _, _ = measure_collection(kind, workers, seconds, start_method)
    return rate


def tensor_bytes(td) -> int:
    """Bytes of every tensor leaf of a TensorDict (what pickling it sends, give or take)."""
    return sum(t.numel() * t.element_size() for t in td.values(True, True))


def measure_collection(
    kind: str, workers: int, seconds: float, start_method: str
) -> tuple[float, int, int]:
    """(agent-steps/s, bytes of one batch, bytes of one weight push)."""
    from tensordict import TensorDict

    cfg = TrainConfig()
    actor, egreedy = make_exploration(_policy(cfg))
    egreedy.eps.fill_(0.5)
    ccfg = CollectorConfig(kind=kind, num_workers=workers, start_method=start_method)
    col = make_collector(ccfg, _stage0(cfg), actor, seeds=list(range(1, workers + 1)))
    n_agents = _stage0(cfg).num_agents
    try:
        it = iter(col)
        for _ in range(3):  # warm-up (process start, first resets)
            next(it)
        frames, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            batch = next(it)
            frames += batch.numel()
        rate = frames * n_agents / (time.perf_counter() - t0)
        return rate, tensor_bytes(batch), tensor_bytes(TensorDict.from_module(actor))
    finally:
        close_collector(col)


def _learner_case(name: str, rb_items, batch_size: int, precision: str, n_step: int):
    """One learner configuration: a prepared step function over its own buffer."""
    cfg = TrainConfig()
    torch.manual_seed(0)
    qnet = build_qnet(cfg.model, observation_shape(cfg.env))
    rb, beta = make_replay_buffer(
        BufferConfig(capacity=50_000), batch_size, observation_shape(cfg.env)
    )
    rb.extend(rb_items[n_step])
    if name == "torchrl":  # the previous default: TorchRL DQNLoss + SoftUpdate, fp32
        policy = make_qvalue_policy(qnet)
        loss = torchrl_dqn_loss(policy, AlgoConfig(batch_size=batch_size, n_step=1))
        updater = SoftUpdate(loss, tau=0.005)
        opt = torch.optim.AdamW(loss.parameters(), lr=1e-4)

        def step() -> None:
            sample = rb.sample()
            value = loss(sample)["loss"]
            opt.zero_grad(set_to_none=True)
            value.backward()
            torch.nn.utils.clip_grad_norm_(loss.parameters(), 1.0)
            opt.step()
            updater.step()
            abs_td = sample.get("td_error").clamp_min(0).sqrt()
            update_priorities(rb, sample, abs_td)
            beta.step()

        return step
    algo = AlgoConfig(batch_size=batch_size, precision=precision, n_step=n_step)
    qloss = QLoss(qnet, algo, margin=0.8, margin_weight=1.0)
    opt = make_optimizer(qnet.parameters(), OptimConfig(), batch_size)

    def step() -> None:
        sample = rb.sample()
        abs_td, _ = learn_step(sample, qloss, opt, 1.0)
        update_priorities(rb, sample, abs_td, 1.0)
        beta.step()

    return step


LEARNER_CASES = [  # (label, loss, batch, precision, n_step)
    ("previous default: TorchRL DQNLoss, fp32, batch 64, TD(0)", "torchrl", 64, "fp32", 1),
    ("QLoss fp32, batch 64, 3-step + margin", "qloss", 64, "fp32", 3),
    ("QLoss bf16, batch 64, 3-step + margin", "qloss", 64, "bf16", 3),
    ("QLoss fp32, batch 256, 3-step + margin", "qloss", 256, "fp32", 3),
    ("new default: QLoss bf16, batch 256, 3-step + margin", "qloss", 256, "bf16", 3),
    ("QLoss bf16, batch 512, 3-step + margin", "qloss", 512, "bf16", 3),
]


def bench_learner(seconds: float, rounds: int = 3) -> list[tuple[str, int, float]]:
    """Learned transitions/s of each case, interleaved in ``rounds`` so all see the same load."""
    cfg = TrainConfig()
    env = make_train_env(_stage0(cfg), 16, seed=7)
    with torch.no_grad():
        rollout = env.rollout(200, break_when_any_done=False)
    items = {n: per_agent_transitions(rollout, n, 0.99, expert=True) for n in (1, 3)}
    steps = [_learner_case(c[1], items, c[2], c[3], c[4]) for c in LEARNER_CASES]
    for step in steps:  # warm-up: oneDNN builds its kernels per shape and precision
        for _ in range(10):
            step()
    rates: list[list[float]] = [[] for _ in LEARNER_CASES]
    for _ in range(rounds):
        for i, step in enumerate(steps):
            n, t0 = 0, time.perf_counter()
            while time.perf_counter() - t0 < seconds / rounds:
                step()
                n += 1
            rates[i].append(n / (time.perf_counter() - t0))
    return [(c[0], c[2], float(np.median(r))) for c, r in zip(LEARNER_CASES, rates, strict=True)]


def bench_memory() -> tuple[float, float]:
    """Bytes per stored transition (compact and float32) on real stage-0 transitions."""
    cfg = TrainConfig()
    env = make_train_env(_stage0(cfg), 8, seed=3)
    with torch.no_grad():
        items = per_agent_transitions(env.rollout(32, break_when_any_done=False))
    out = []
    for compact in (True, False):
        rb, _ = make_replay_buffer(
            BufferConfig(capacity=len(items), compact=compact), 64, observation_shape(cfg.env)
        )
        rb.extend(items)
        out.append(bytes_per_transition(rb))
    return out[0], out[1]


LOOP_CASES = [  # (label, algo overrides, learner threads); demonstrations off in all
    (
        "previous default: TD(0), batch 64, fp32",
        {"n_step": 1, "batch_size": 64, "precision": "fp32"},
        0,
    ),
    ("new default: 3-step, batch 256, bf16, learner 2 threads", {}, 2),
    ("new default: 3-step, batch 256, bf16, learner 1 thread", {}, 1),
]


def bench_loop(
    agent_steps: int, workers: int, start_method: str, algo: dict, threads: int
) -> dict[str, float]:
    """The whole Trainer loop on stage 0 (no demonstrations, so only the loop is timed)."""
    cfg = TrainConfig(
        total_agent_steps=agent_steps,
        threads=threads,
        algo=AlgoConfig(**algo),
        demos=DemoConfig(enabled=False),
        collector=CollectorConfig(num_workers=workers, start_method=start_method),
        logger=LoggerConfig(backends=["csv"], progress_bar=False),
        curriculum=CurriculumConfig(eval_interval_agent_steps=agent_steps // 2),
        checkpoint=CheckpointConfig(interval_agent_steps=0, interval_minutes=0),
    )
    threads_before = torch.get_num_threads()
    timeit.erase()
    with tempfile.TemporaryDirectory() as tmp:
        trainer = Trainer(cfg, Path(tmp))
        t0 = time.perf_counter()
        state = trainer.run()
        wall = time.perf_counter() - t0
    torch.set_num_threads(threads_before)
    totals = timeit.todict(percall=False)
    out = {k: v / wall for k, v in totals.items()}
    out["wall_s"] = wall
    out["agent_steps/s"] = state.agent_steps / wall
    out["updates/s"] = state.updates / wall
    out["transitions/s"] = state.updates * cfg.algo.batch_size / wall
    return out


def bench_ray_collection(args: argparse.Namespace, multi: dict[int, float]) -> None:
    """``collector=ray`` rows on a private local Ray cluster with this machine's CPUs."""
    from panama.utils.ray_runtime import RayConfig, ray_runtime

    sizes = (0, 0)
    with ray_runtime(RayConfig()):
        for w in args.workers:
            rate, batch_b, weights_b = measure_collection("ray", w, args.seconds, "spawn")
            sizes = (batch_b, weights_b)
            print(f"| RayCollector (collector=ray) | {w} | {rate:,.0f} | {rate / multi[w]:.2f}x |",
                  flush=True)
    batch_b, weights_b = sizes
    ccfg = CollectorConfig()
    print(f"\nPer batch of one worker ({ccfg.frames_per_batch} env-steps x N=2 agents, "
          f"stage 0): {batch_b / 2**20:.2f} MiB of transitions up; per weight push: "
          f"{weights_b / 2**20:.2f} MiB of weights (and epsilon) down to each worker", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--seconds", type=float, default=15.0, help="per collection/learner case")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--loop-agent-steps", type=int, default=150_000)
    ap.add_argument("--start-method", default="fork", choices=["fork", "spawn"])
    ap.add_argument("--only", choices=["collection"], help="print this table alone")
    ap.add_argument("--no-ray", action="store_true", help="skip the collector=ray rows")
    args = ap.parse_args()
    print(f"torch threads {torch.get_num_threads()}, start method {args.start_method}\n")

    print("| collector | workers | agent-steps/s | vs MultiAsyncCollector |\n|---|---|---|---|")
    rate = bench_collection("single", 1, args.seconds, args.start_method)
    print(f"| Collector (in-process) | 0 | {rate:,.0f} | |", flush=True)
    multi = {}
    for w in args.workers:
        multi[w] = bench_collection("async", w, args.seconds, args.start_method)
        print(f"| MultiAsyncCollector | {w} | {multi[w]:,.0f} | 1.00x |", flush=True)
    if not args.no_ray:
        bench_ray_collection(args, multi)
    if args.only == "collection":
        return

    compact, full = bench_memory()
    cap = TrainConfig().buffer.capacity
    print(
        f"\n| storage | bytes/transition | {cap / 1e6:.0f}M-transition buffer |\n|---|---|---|\n"
        f"| compact (bits + uint8 SINR + fp16) | {compact:,.0f} | {compact * cap / 2**30:.2f} GiB |\n"
        f"| float32 | {full:,.0f} | {full * cap / 2**30:.2f} GiB |",
        flush=True,
    )

    print(
        f"\nLearner (PRB sample + decode, loss, backward, clip, AdamW, soft update, priorities, "
        f"beta), torch threads {torch.get_num_threads()}, precision auto -> "
        f"{resolve_precision('cpu', 'auto')}; medians of 3 interleaved rounds"
    )
    print("| learner | updates/s | transitions/s | vs previous |\n|---|---|---|---|")
    results = bench_learner(args.seconds * len(LEARNER_CASES) / 2)
    base = results[0][1] * results[0][2]
    for label, batch, ups in results:
        print(f"| {label} | {ups:.1f} | {ups * batch:,.0f} | {ups * batch / base:.2f}x |")

    print(
        f"\nTrainer loop, stage 0, 2 async workers, {args.loop_agent_steps:,} agent-steps each "
        "(wall-time shares of the named blocks; collect = waiting for a batch)"
    )
    print(
        "| loop | agent-steps/s | updates/s | learned transitions/s | vs previous | learn "
        "| store | collect | sync | eval |\n|---|---|---|---|---|---|---|---|---|---|"
    )
    base = 0.0
    for label, algo, threads in LOOP_CASES:
        loop = bench_loop(args.loop_agent_steps, 2, args.start_method, algo, threads)
        base = base or loop["transitions/s"]
        shares = " | ".join(
            f"{loop.get(n, 0.0):.0%}" for n in ("learn", "store", "collect", "sync", "eval")
        )
        print(
            f"| {label} | {loop['agent_steps/s']:,.0f} | {loop['updates/s']:.1f} | "
            f"{loop['transitions/s']:,.0f} | {loop['transitions/s'] / base:.2f}x | {shares} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
