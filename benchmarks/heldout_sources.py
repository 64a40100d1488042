"""Policies on the imitation recipe's held-out instances, raw (greedy, sampled) and shielded.

    python benchmarks/heldout_sources.py                                  # panama vs panama_net
    python benchmarks/heldout_sources.py --policies panama panama_net --episodes 48 --network
    python benchmarks/heldout_sources.py --config-name imitate_net --blackout-cost panama_net=0
    python benchmarks/heldout_sources.py --network --sources random-20-20-20-n64 --episodes 96

Per source of the recipe (``conf/<config-name>.yaml``): success of each policy on ``--episodes``
generated instances drawn as the imitation run's own evaluation draws them after every round
(seeds no label uses; with the run's ``eval_episodes``, the very same instances), greedy / sampled (softmax(Q / T), as ``_sample`` acts) / shielded
(CS-PIBT, as ``_cs`` acts), and the share of the first policy's successes the others reach in
each mode (a network-aware policy should keep at least 95 % of what the network-off one
solves). With ``--network`` every policy runs with D-Net on, at its own env blackout cost unless
``--blackout-cost name=k`` sets one.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import torch
from hydra import compose, initialize_config_module
from omegaconf import OmegaConf

import panama.imitate  # noqa: F401  (registers the imitate_schema structured config)
from panama.training import load_policy
from panama.training.imitation.run import ImitationConfig, evaluate_sources
from panama.training.progress import RunProgress

MODES = ("raw", "sample", "shield")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--policies", nargs="+", default=["panama", "panama_net"])
    ap.add_argument("--config-name", default="imitate", help="the recipe whose sources")
    ap.add_argument("--episodes", type=int, default=24)
    ap.add_argument("--sources", nargs="*", default=None,
                    help="only these sources (names as in the table, e.g. random-20-20-20-n64)")
    ap.add_argument("--network", action="store_true", help="D-Net on for every policy")
    ap.add_argument("--blackout-cost", nargs="*", default=[], metavar="NAME=K",
                    help="a policy's env blackout cost (network on); default: its own")
    args = ap.parse_args()
    torch.set_num_threads(2)
    with initialize_config_module("panama.conf", version_base="1.3"):
        cfg = OmegaConf.to_object(compose(args.config_name))
    assert isinstance(cfg, ImitationConfig)
    sources = [s for s in cfg.sources if args.sources is None or s.name in args.sources]
    if not sources:
        raise SystemExit(f"--sources: none of {args.sources} in {[s.name for s in cfg.sources]}")
    cfg = dataclasses.replace(cfg, eval_episodes=args.episodes, sources=sources)
    costs = {k: int(v) for k, v in (item.split("=", 1) for item in args.blackout_cost)}
    results, seconds = {}, {}
    for name in args.policies:
        policy, base = load_policy(name)
        base = dataclasses.replace(
            base, network=args.network,
            blackout_cost=costs.get(name, base.blackout_cost) if args.network else 0)
        t0 = time.perf_counter()
        results[name] = evaluate_sources(policy, base, cfg, RunProgress(bars=True))
        seconds[name] = time.perf_counter() - t0
        print(f"{name}: {seconds[name] / 60:.1f} min (env blackout cost {base.blackout_cost})",
              flush=True)
    first = args.policies[0]
    head = " | ".join(f"`{p}` raw / sampled / shielded" for p in args.policies)
    print(f"\n{args.episodes} episodes per source, network {'on' if args.network else 'off'}\n")
    print(f"| source | {head} | share of `{first}`'s |")
    print("|---|" + "---|" * (len(args.policies) + 1))
    for src in cfg.sources:
        cells = [" / ".join(f"{results[p][src.name][f'{m}_success']:.2f}" for m in MODES)
                 for p in args.policies]
        shares = []
        for p in args.policies[1:]:
            ratio = [results[p][src.name][f"{m}_success"] / results[first][src.name][f"{m}_success"]
                     if results[first][src.name][f"{m}_success"] else float("nan") for m in MODES]
            shares.append(f"{p}: " + " / ".join("–" if r != r else f"{r:.2f}" for r in ratio))
        print(f"| {src.name} | " + " | ".join(cells) + f" | {'; '.join(shares)} |")


if __name__ == "__main__":
    main()
