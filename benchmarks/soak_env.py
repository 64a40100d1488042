"""Soak test of the env's transition: many agent-steps, every step checked against the rules.

For each map family, PanamaEnv (network on by default, the step backend "auto" picks) runs with
two kinds of actions, uniform random and greedy (every agent steps to the next cell of its
shortest path: dense head-on traffic where priorities decide), with partial resets as episodes
end. After every step an independent check, written from the rules of docs/env.md and not
from the env's code, compares the cells before and after:

- ``vertex``: two agents on one cell;
- ``swap``: two agents traded cells;
- ``obstacle``: an agent on an obstacle (or off its map);
- ``move``: an agent ended neither where it stood nor on the cell its action names (bumps into
  walls and the map edge applied);
- ``priority``: an agent moved onto a cell that a higher-priority agent (lower rank before the
  step) also moved for and did not get.

It prints one row per (family, actions) with the agent-steps checked, the violations of each
kind and ``contested`` (agent-steps in which another agent moved for the same cell: how often the
priority rule was put to the test), and exits 1 if any rule was broken.

    .venv/bin/python benchmarks/soak_env.py                          # 10^6 agent-steps/family
    .venv/bin/python benchmarks/soak_env.py --agent-steps 10000 --families empty-8-8
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from torchrl.envs.utils import step_mdp

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from panama import keys  # noqa: E402
from panama.env import EnvConfig, PanamaEnv  # noqa: E402
from panama.maps import ACTION_DELTAS  # noqa: E402

FAMILIES = (
    "random-32-32-10",
    "random-32-32-20",
    "room-32-32-4",
    "maze-32-32-2",
    "empty-32-32",
    "warehouse-10-20-10-2-1",
)
KINDS = ("vertex", "swap", "obstacle", "move", "priority")
POLICIES = ("random", "greedy")


@dataclass
class Tally:
    """Agent-steps checked, violations found per kind, and contested agent-steps."""

    agent_steps: int = 0
    contested: int = 0
    violations: dict[str, int] = field(default_factory=lambda: dict.fromkeys(KINDS, 0))

    def add(self, step: dict[str, int], agent_steps: int) -> None:
        self.agent_steps += agent_steps
        self.contested += step.get("contested", 0)
        for kind in KINDS:
            self.violations[kind] += step[kind]


def wanted_cells(cell: torch.Tensor, action: torch.Tensor, blocked: torch.Tensor,
                 width: int) -> torch.Tensor:
    """(B, N) flat targets of the actions, a move off the map or into an obstacle staying.

    Args:
        cell, action: (B, N) int64; blocked: (B, H*W) bool obstacles of each env's map.
    """
    height = blocked.shape[1] // width
    delta = torch.tensor(ACTION_DELTAS, dtype=torch.int64)[action]  # (B, N, 2)
    row, col = cell // width + delta[..., 0], cell % width + delta[..., 1]
    inside = (row >= 0) & (row < height) & (col >= 0) & (col < width)
    target = torch.where(inside, row * width + col, cell)
    return torch.where(blocked.gather(1, target.clamp(0, blocked.shape[1] - 1)), cell, target)


def check_step(before: torch.Tensor, after: torch.Tensor, action: torch.Tensor,
               rank: torch.Tensor, blocked: torch.Tensor, width: int) -> dict[str, int]:
    """Violations of the transition rules in one step of B envs (counts per kind), plus
    ``contested``: agents that moved for a cell another mover wanted too.

    Args:
        before, after: (B, N) int64 flat cells before and after the step.
        action: (B, N) int64 actions taken.
        rank: (B, N) int64 priorities before the step (0 = highest).
        blocked: (B, H*W) bool obstacles of each env's map.
        width: W.
    """
    n = before.shape[1]
    target = wanted_cells(before, action, blocked, width)
    same = after.unsqueeze(2) == after.unsqueeze(1)  # (B, N, N)
    pair = ~torch.eye(n, dtype=torch.bool)
    vertex = int((same & pair).any(-1).sum())
    moved = after != before
    traded = (after.unsqueeze(2) == before.unsqueeze(1)) & (after.unsqueeze(1) ==
                                                            before.unsqueeze(2))
    swap = int((traded & pair & moved.unsqueeze(2)).any(-1).sum())
    on_map = (after >= 0) & (after < blocked.shape[1])
    obstacle = int((~on_map).sum() + blocked.gather(1, after.clamp(0, blocked.shape[1] - 1))
                   [on_map].sum())
    move = int(((after != before) & (after != target)).sum())
    # a (moved onto t) and b (wanted t, moved for it, stayed): b must not outrank a
    wants = (target != before).unsqueeze(1) & (target.unsqueeze(1) == after.unsqueeze(2))
    lost = wants & (after == before).unsqueeze(1) & moved.unsqueeze(2)  # [a, b]
    outranked = rank.unsqueeze(1) < rank.unsqueeze(2)  # rank[b] < rank[a]
    priority = int((lost & outranked & pair).sum())
    movers = target != before
    rivals = (target.unsqueeze(2) == target.unsqueeze(1)) & movers.unsqueeze(1) & pair
    contested = int((rivals.any(-1) & movers).sum())
    return {"vertex": vertex, "swap": swap, "obstacle": obstacle, "move": move,
            "priority": priority, "contested": contested}


def greedy_actions(env: PanamaEnv) -> torch.Tensor:
    """(B, N) actions towards the next cell of each agent's shortest path (stay on the goal)."""
    s, w = env.state, env.width
    nxt = s.plan[..., 0]  # (B, N) next planned cell
    dr, dc = nxt // w - s.cell // w, nxt % w - s.cell % w
    action = torch.zeros_like(s.cell)
    for a, (r, c) in enumerate(ACTION_DELTAS):
        if a:
            action = torch.where((dr == r) & (dc == c), a, action)
    return torch.where(s.on_goal, 0, action)


def soak(family: str, policy: str, agent_steps: int, agents: int, batch: int,
         network: bool, seed: int = 0, backend: str = "auto") -> Tally:
    """Step one env until ``agent_steps`` agent-steps are checked; returns the tally."""
    cfg = EnvConfig(map=family, num_agents=agents, max_steps=64, network=network,
                    uniform_fraction=0.5, map_pool_size=4)
    env = PanamaEnv(cfg, batch_size=[batch], seed=seed, backend=backend)
    pool_blocked = torch.as_tensor(np.stack([g.blocked.reshape(-1) for g in env.pool]))
    gen = torch.Generator().manual_seed(seed)
    tally = Tally()
    td = env.reset()
    while tally.agent_steps < agent_steps:
        s = env.state
        before, rank, blocked = s.cell.clone(), s.rank.clone(), pool_blocked[s.map_id]
        if policy == "greedy":
            action = greedy_actions(env)
        else:
            action = torch.randint(0, 5, before.shape, generator=gen)
        td.set(keys.ACTION, action)
        td = env.step(td)
        tally.add(check_step(before, env.state.cell, action, rank, blocked, env.width),
                  before.numel())
        td = env.maybe_reset(step_mdp(td))
    return tally


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--families", default=",".join(FAMILIES), help="comma-separated map names")
    ap.add_argument("--agent-steps", type=int, default=1_000_000,
                    help="agent-steps checked per family (split between the action kinds)")
    ap.add_argument("--agents", type=int, default=16)
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--no-network", action="store_true", help="D-Net off (default on)")
    ap.add_argument("--backend", default="auto", choices=("auto", "torch", "compiled"))
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    print(f"{'family':<24} {'actions':<7} {'agent-steps':>12} "
          + " ".join(f"{k:>8}" for k in KINDS) + f" {'contested':>10} {'s':>7}")
    broken = 0
    for family in [f for f in args.families.split(",") if f]:
        for policy in POLICIES:
            t0 = time.perf_counter()
            tally = soak(family, policy, args.agent_steps // len(POLICIES), args.agents,
                         args.batch, not args.no_network, args.seed, args.backend)
            broken += sum(tally.violations.values())
            print(f"{family:<24} {policy:<7} {tally.agent_steps:>12} "
                  + " ".join(f"{tally.violations[k]:>8}" for k in KINDS)
                  + f" {tally.contested:>10} {time.perf_counter() - t0:>7.1f}", flush=True)
    print("violations: none" if not broken else f"violations: {broken}")
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())
