"""Env-based policies (a learned checkpoint, or uniform random actions) rolled out in PanamaEnv.

A batch of same-map, same-N instances runs in one env (``batch_size=[B]``, starts and goals
installed with ``PanamaEnv.set_state``); agents' cells are recorded after every step into
paths (T+1, N, 2). Row b's episode ends at the first step where all its agents stand on their
goals (the env's ``terminated``) or at ``max_steps``; its path is cut there. D-Net inside the env
is built with the evaluation's wireless seed, so the policy sees the same SINR map that the
link metrics measure.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import torch

from panama import keys
from panama.env import EnvConfig, FixedInstances, PanamaEnv
from panama.env.play import play
from panama.evaluation.instances import Instance
from panama.evaluation.types import Outcome, PolicySpec, Settings
from panama.models.sampling import SampledPolicy
from panama.models.shield import CSPIBTShield
from panama.utils.warmup import warm_up

Policy = Callable[[Any], Any]  # TensorDict with observations -> TensorDict with ("agents","action")


@functools.lru_cache(maxsize=4)
def load_policy_checkpoint(path: str, device: str = "cpu") -> tuple[Policy, EnvConfig]:
    """``panama.training.load_policy`` -> (greedy policy, the env config it trained on).

    ``path`` is a checkpoint file or a training run dir (its ``last.pt``); cached per process.
    """
    from panama.training import load_policy  # torch models only when a checkpoint is used

    policy, env_cfg = load_policy(path, device=device)
    return policy, env_cfg


class RandomPolicy:
    """Uniform random actions for every agent (the floor any learned policy must beat)."""

    def __init__(self, seed: int) -> None:
        self.gen = torch.Generator().manual_seed(int(seed))

    def __call__(self, td: Any) -> Any:
        shape = td.get(keys.VECTOR).shape[:-1]  # (*B, N)
        td.set(keys.ACTION, torch.randint(0, 5, shape, generator=self.gen).to(td.device))
        return td


def instance_env(base: EnvConfig, instances: Sequence[Instance], settings: Settings) -> PanamaEnv:
    """A B-row env on the instances' map, with their starts/goals ready to be installed.

    Unlike ``panama.env.make_env`` (an env drawing its own episodes from ``cfg``), this env is
    built for these instances: ``base`` with their map, agent count and the run's settings.
    """
    first = instances[0]
    cfg = dataclasses.replace(
        base,
        map=first.map_source,
        num_agents=first.num_agents,
        max_steps=settings.max_steps,
        network=settings.network,
        # the policy's own coverage cost unless the run sets one; none without the network
        blackout_cost=(base.blackout_cost if settings.blackout_cost is None
                       else settings.blackout_cost) if settings.network else 0,
        scenario=None,
        starts=None,
        goals=None,
        seed=settings.seed,
    )
    from panama.wireless import GridNetworkBuilder  # D-Net only when an env is made

    # every pool map gets the evaluation's wireless seed: the network the link metrics measure
    builder = GridNetworkBuilder(seed=settings.wireless_seed)
    gen = FixedInstances(first.grid(), first.starts, first.goals)
    return PanamaEnv(
        cfg,
        batch_size=[len(instances)],
        device=settings.device,
        seed=settings.seed,
        generator=gen,
        network_builder=builder,
    )


def rollout(
    env: PanamaEnv, policy: Policy, instances: Sequence[Instance], seed: int
) -> tuple[list[np.ndarray], float]:
    """Run ``policy`` on every instance (one env row each) until done; returns paths and wall s
    (:func:`panama.env.play.play`, with the priority tie-break drawn as reset draws it).

    Returns:
        paths: per instance (T_b+1, N, 2) int64 (row, col).
        wall_s: seconds for the whole batch (set-up of the episodes included).
    """
    n = instances[0].num_agents
    rng = np.random.default_rng(seed)
    tiebreak = np.stack([rng.permutation(n) for _ in instances])  # (B, N), as reset draws it
    return play(env, policy, np.stack([i.starts for i in instances]),
                np.stack([i.goals for i in instances]), tiebreak)


def run_env_policy(
    spec: PolicySpec, instances: Sequence[Instance], settings: Settings
) -> list[Outcome]:
    """Roll out ``spec`` (``random``, a checkpoint greedy, shielded or sampled) on a batch of
    same-map, same-N instances."""
    learned = spec.learned
    if learned:
        net, base = load_policy_checkpoint(spec.target, settings.device)
    else:
        base = EnvConfig()

    def episode(todo: Sequence[Instance], steps: int) -> tuple[list[np.ndarray], float]:
        # a fresh random policy each time: a warm-up draws none of the run's numbers
        policy = net if learned else RandomPolicy(settings.seed)
        env = instance_env(base, todo, dataclasses.replace(settings, max_steps=steps))
        act: Policy = policy
        if spec.kind == "shielded":
            sinr = None
            if settings.shield_sinr_weight or settings.shield_blackout_cost:  # D-Net's map, as measured
                from panama.evaluation.links import sinr_map

                sinr = sinr_map(todo[0].grid(), settings.wireless_seed)
            act = CSPIBTShield(policy, env, settings.shield_stall_steps, settings.shield_swap,
                               settings.shield_distance_prior, settings.shield_tie_noise,
                               seed=settings.seed, sinr_weight=settings.shield_sinr_weight,
                               sinr=sinr, blackout_cost=settings.shield_blackout_cost)
        elif spec.kind == "sampled":
            act = SampledPolicy(policy, settings.sample_temperature, seed=settings.seed)
        return rollout(env, act, todo, settings.seed)

    try:
        # two steps first, once per process: numba compiles the env's (and the shield's)
        # kernels at their first call, which is no part of an episode's time
        warm_up(("rollout", spec.kind, settings.device), lambda: episode(instances[:1], 2))
        paths, wall = episode(instances, settings.max_steps)
    except Exception as exc:  # a crashing policy fails its instances, not the run
        msg = f"{type(exc).__name__}: {exc}"
        return [Outcome(i.starts[None].astype(np.int64), 0.0, error=msg) for i in instances]
    per = wall / len(instances)
    return [Outcome(p, per, info={"batch": len(instances)}) for p in paths]


__all__ = ["RandomPolicy", "instance_env", "load_policy_checkpoint", "rollout", "run_env_policy"]
