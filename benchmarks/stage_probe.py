"""A policy on a curriculum's stages, raw and under the CS-PIBT shield, and the expert's cost.

    python benchmarks/stage_probe.py                                   # panama on the scale stages
    python benchmarks/stage_probe.py --policy outputs/<run> --stages 8 11 --episodes 64
    python benchmarks/stage_probe.py --experiment scale --expert lacam --expert-episodes 0

For each stage: greedy and shielded success on ``--episodes`` episodes of the stage's own env
(generated instances of its training distribution, seed ``--seed`` + stage, none of which the
trainer's evaluations use), and, unless ``--expert-episodes 0``, what ``--expert`` costs to make
that many demonstrations (planner and env seconds, instances it left unsolved). Prints a table.
"""

from __future__ import annotations

import argparse
import time

import torch
from hydra import compose, initialize_config_module
from omegaconf import OmegaConf

import panama.train  # noqa: F401  (registers the train_schema structured config)
from panama.env import make_env
from panama.training import load_policy
from panama.training.curriculum import greedy_evaluation, shielded_evaluation, stage_env_config
from panama.training.dqfd.demos import expert_rollouts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--policy", default="panama", help="shipped name, checkpoint or run dir")
    ap.add_argument("--experiment", default="scale", help="the experiment preset whose stages")
    ap.add_argument("--stages", type=int, nargs="*", default=None, help="default: from start_stage")
    ap.add_argument("--episodes", type=int, default=32)
    ap.add_argument("--expert", default="lacam")
    ap.add_argument("--expert-episodes", type=int, default=8)
    ap.add_argument("--time-limit", type=float, default=0.3, help="the expert's budget (s)")
    ap.add_argument("--seed", type=int, default=12345)
    args = ap.parse_args()
    torch.set_num_threads(1)
    with initialize_config_module("panama.conf", version_base="1.3"):
        cfg = OmegaConf.to_object(compose("config", overrides=[f"experiment={args.experiment}"]))
    policy, _ = load_policy(args.policy)
    cur = cfg.curriculum
    stages = args.stages if args.stages else range(cur.start_stage, len(cur.stages))
    print("| stage | map | N | expert s | unsolved | makespan | raw | shielded | eval s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for k in stages:
        st = cur.stages[k]
        env_cfg = stage_env_config(cfg.env, st)
        expert = ["–", "–", "–"]
        if args.expert_episodes:
            _, stats = expert_rollouts(
                env_cfg,
                args.expert,
                args.expert_episodes,
                seed=99,
                time_limit_s=args.time_limit,
                batch=args.expert_episodes,
            )
            expert = [
                f"{stats['planner_s'] + stats['env_s']:.1f}",
                str(stats["unsolved"]),
                f"{stats['mean_makespan']:.0f}",
            ]
        env = make_env(env_cfg, batch_size=[args.episodes], seed=args.seed + k)
        t0 = time.perf_counter()
        raw = greedy_evaluation(policy, env, args.seed + k)
        shield = shielded_evaluation(policy, env, args.seed + k, stall_steps=cur.shield_stall_steps)
        print(
            f"| {k} {st.name} | {st.map} | {st.num_agents} | "
            + " | ".join(expert)
            + f" | {raw['success']:.2f} | {shield['success']:.2f} | "
            f"{time.perf_counter() - t0:.0f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
