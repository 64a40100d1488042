"""A shielded policy as the imitation expert: ``panama`` through CS-PIBT with a blackout cost.

Why: a network-aware student learns the detours its expert takes, at the expert's makespan.
``pibt_swap_net`` detours around blackout but, at 64 agents on the warehouse, its PIBT ranking
makes the crowd 25 % slower than LaCAM*'s; the shipped ``panama`` (which imitated LaCAM*)
shielded with the coverage cost (``CSPIBTShield(blackout_cost=2)``, as ``panama_cs`` runs with
``shield_blackout_cost=2``) takes the same detours within 3-5 % of LaCAM*'s makespan. This
module makes that shielded policy a planner of the registry (the ``Planner`` signature), so
the imitation's label pipeline replays its paths in the student's env unchanged: the student
sees its own observation (the SINR channel, its own waypoints) and the expert's joint moves,
which the shield makes conflict-free.

The expert plays with the network off, as ``panama`` was trained; only the shield reads the
map's coverage (the ``sinr`` the label pipeline passes: the student env's normalized SINR).
"""

from __future__ import annotations

import dataclasses
import functools
import time
from typing import Any

import numpy as np

from panama.env import EnvConfig, FixedInstances, PanamaEnv
from panama.env.play import play
from panama.mapf.registry import available_planners, register_planner
from panama.mapf.types import PlanResult
from panama.maps.grid import GridMap
from panama.training.imitation.digest import weights_digest

# registry name -> (shipped policy, blackout cost); c0 is the plain shield (no map needed)
EXPERTS = {"panama_cs_c2": ("panama", 2), "panama_cs_c0": ("panama", 0)}


@functools.lru_cache(maxsize=4)
def _policy(name: str) -> tuple[Any, EnvConfig]:
    from panama.training.checkpoint import load_policy

    return load_policy(name)


def expert_weights(planner: str) -> str:
    """Digest of a policy expert's weights ("" for a planner): label caches must not outlive
    the policy that made them."""
    if planner not in EXPERTS:
        return ""
    return weights_digest(_policy(EXPERTS[planner][0])[0])


def plan_shielded_policy(
    grid: GridMap | np.ndarray,
    starts: np.ndarray,
    goals: np.ndarray,
    *,
    policy: str = "panama",
    blackout_cost: int = 2,
    sinr: np.ndarray | None = None,
    max_steps: int | None = None,
    seed: int = 0,
    **_: Any,
) -> PlanResult:
    """Roll out ``policy`` shielded with ``blackout_cost`` on one instance; its paths as a plan.

    Raises:
        ValueError: a blackout cost without an SINR map (the network is off).
    """
    from panama.models.shield import CSPIBTShield

    if blackout_cost and sinr is None:
        raise ValueError(f"the {policy} expert with blackout_cost={blackout_cost} needs the "
                         "SINR map: turn the network on (imitation.network=true)")
    if not isinstance(grid, GridMap):
        grid = GridMap(np.asarray(grid, dtype=bool))
    net, base = _policy(policy)
    starts, goals = np.asarray(starts, dtype=np.int64), np.asarray(goals, dtype=np.int64)
    cfg = dataclasses.replace(base, num_agents=len(starts), network=False, blackout_cost=0,
                              max_steps=max_steps or base.max_steps, scenario=None, starts=None,
                              goals=None, seed=seed)
    t0 = time.perf_counter()
    env = PanamaEnv(cfg, batch_size=[1], seed=seed, generator=FixedInstances(grid, starts, goals))
    shield = CSPIBTShield(net, env, seed=seed, sinr=sinr, blackout_cost=blackout_cost)
    tiebreak = np.random.default_rng(seed).permutation(len(starts))[None]  # as reset draws it
    [paths], _ = play(env, shield, starts[None], goals[None], tiebreak)
    solved = bool((paths[-1] == goals).all())
    return PlanResult(paths, solved, time.perf_counter() - t0, None, 0,
                      {"planner": f"{policy}_cs", "blackout_cost": blackout_cost})


def _expert(policy: str, cost: int) -> Any:
    return functools.partial(plan_shielded_policy, policy=policy, blackout_cost=cost)


def register_experts() -> None:
    """Add :data:`EXPERTS` to the planner registry (once)."""
    for name, (policy, cost) in EXPERTS.items():
        if name not in available_planners():
            register_planner(name, _expert(policy, cost))


register_experts()

__all__ = ["EXPERTS", "expert_weights", "plan_shielded_policy", "register_experts"]
