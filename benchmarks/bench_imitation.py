"""What the imitation recipe costs on this machine: expert labels per second per source, and
the supervised learner's labels per second by batch size and precision, in one run.

    python benchmarks/bench_imitation.py                       # the recipe's sources, 8 ep each
    python benchmarks/bench_imitation.py --episodes 4 --updates 40 --sources 0 3 10

The expert rows: LaCAM* at the recipe's budget on ``--episodes`` episodes of each source of
conf/imitate.yaml (numba compilation is paid before the first row); labels/s counts every
agent-step of the solved episodes, the env replay included. The learner rows fit the shipped
``panama`` network on those labels; the ratios compare each row with the first (batch 256,
fp32) of the same run. Prints two tables.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch
from hydra import compose, initialize_config_module
from omegaconf import OmegaConf

import panama.imitate  # noqa: F401  (registers the imitate_schema structured config)
from panama.training.checkpoint import load_qnet
from panama.training.imitation.collect import collect_labels
from panama.training.imitation.dataset import LabelledStates
from panama.training.imitation.fit import FitConfig, fit, make_optimizer
from panama.training.imitation.run import ImitationConfig


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--episodes", type=int, default=8)
    ap.add_argument("--updates", type=int, default=60)
    ap.add_argument("--sources", type=int, nargs="*", default=None, help="indices; default all")
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    with initialize_config_module("panama.conf", version_base="1.3"):
        cfg = OmegaConf.to_object(compose("imitate"))
    assert isinstance(cfg, ImitationConfig)
    _, base = load_qnet(cfg.init_from or "panama")
    sources = [cfg.sources[i] for i in (args.sources or range(len(cfg.sources)))]
    torch.set_num_threads(1)
    collect_labels(sources[0], base, 1, seed=99, time_limit_s=cfg.time_limit_s)  # compile
    parts = []
    print("| source | N | episodes | labels | planner s | env s | labels/s |")
    print("|---|---|---|---|---|---|---|")
    for src in sources:
        labels, st = collect_labels(src, base, args.episodes, seed=12_345,
                                    planner=cfg.planner, time_limit_s=cfg.time_limit_s)
        parts.append(labels)
        print(f"| {src.map} | {src.num_agents} | {int(st['episodes'])} | {len(labels):,} | "
              f"{st['planner_s']:.1f} | {st['env_s']:.1f} | {len(labels) / st['wall_s']:,.0f} |")
    data = LabelledStates.concat(parts)
    index = np.arange(len(data))
    torch.set_num_threads(args.threads)
    print(f"\n| learner (torch threads {args.threads}) | labels/s | vs first |\n|---|---|---|")
    first = None
    for batch, precision in ((256, "fp32"), (256, "bf16"), (1024, "fp32"), (1024, "bf16"),
                             (4096, "bf16")):
        fcfg = FitConfig(batch_size=batch, precision=precision)
        net = load_qnet(cfg.init_from or "panama")[0]
        opt = make_optimizer(net, fcfg)
        rng = np.random.default_rng(0)
        fit(net, opt, data, index, 3, fcfg, rng)  # warm-up
        t0 = time.perf_counter()
        fit(net, opt, data, index, args.updates, fcfg, rng)
        rate = args.updates * batch / (time.perf_counter() - t0)
        first = first or rate
        print(f"| batch {batch}, {precision} | {rate:,.0f} | {rate / first:.2f}x |")


if __name__ == "__main__":
    main()
