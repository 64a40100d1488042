"""Expert labels for a source: LaCAM* episodes from resets, or from where a policy stalls.

Both kinds come from ``panama.training.dqfd.demos.expert_rollouts`` (the planner's paths stepped
in the env, so every observation is the env's own). Aggregation (``start_policy`` given): each
episode first plays the current policy, shielded or raw, for a random number of steps or until
it deadlocks, and the planner solves the rest from there, so the labels cover the states the
policy itself reaches (DAgger; MAPF-GPT-DDG does the same with LaCAM). Episodes are made in
chunks small enough for the float32 rollout (about 7 KB per agent-step) to stay near 1 GB.

Labels are cached by content: the file name is a digest of everything that decides them (the
source, the observation settings, planner, budget, seed, and the start policy's weights), so
a resumed or repeated run reads them instead of planning again.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch

from panama.env import EnvConfig
from panama.training.dqfd.demos import expert_rollouts
from panama.training.imitation.dataset import LabelledStates
from panama.training.imitation.digest import weights_digest
from panama.training.imitation.sources import SourceConfig

CHUNK_AGENT_STEPS = 120_000  # float32 rollout of a chunk: about 0.9 GB


def label_key(source: SourceConfig, env_cfg: EnvConfig, planner: str, time_limit_s: float,
              seed: int, episodes: int, start: str, shield: bool) -> str:
    """Digest of everything that decides a label file's content (the shield only matters
    when a policy plays first)."""
    spec = {"source": dataclasses.asdict(source), "env": dataclasses.asdict(env_cfg),
            "planner": planner, "time_limit_s": time_limit_s, "seed": seed,
            "episodes": episodes, "start": start, "shield": shield if start != "reset" else None}
    from panama.training.imitation.policy_expert import expert_weights

    expert = expert_weights(planner)
    if expert:  # a policy expert: its weights decide the labels too (planners: keys unchanged)
        spec["expert"] = expert
    return hashlib.sha256(json.dumps(spec, sort_keys=True, default=str).encode()).hexdigest()[:16]


def collect_labels(
    source: SourceConfig,
    base: EnvConfig,
    episodes: int,
    seed: int,
    planner: str = "lacam",
    time_limit_s: float = 0.1,
    start_policy: Any = None,
    shield: bool = True,
    cache: Path | None = None,
    advance: Callable[[float], None] | None = None,
) -> tuple[LabelledStates, dict[str, float]]:
    """``episodes`` solved expert episodes of ``source`` as labels, and what they cost.

    ``start_policy`` given: aggregation episodes (each starts where that policy leaves it,
    through the shield when ``shield``). ``cache``: a folder read from and written to.
    """
    env_cfg = source.env_config(base, seed)
    start = weights_digest(start_policy) if start_policy is not None else "reset"
    key = label_key(source, env_cfg, planner, time_limit_s, seed, episodes, start, shield)
    path = cache / f"{source.name}-{key}.npz" if cache is not None else None
    if path is not None and path.is_file():
        labels = LabelledStates.load(path)
        if advance is not None:
            advance(episodes)
        return labels, {"episodes": float(episodes), "labels": float(len(labels)),
                        "planner_s": 0.0, "env_s": 0.0, "unsolved": 0.0, "cached": 1.0}
    per_episode = source.max_steps * source.num_agents
    chunk = max(1, CHUNK_AGENT_STEPS // per_episode)
    parts, totals = [], {"episodes": 0.0, "planner_s": 0.0, "env_s": 0.0, "unsolved": 0.0}
    t0 = time.perf_counter()
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # the env's small copies stall with 2 threads on a busy box
    try:
        for i, first in enumerate(range(0, episodes, chunk)):
            rollout, stats = expert_rollouts(
                env_cfg, planner, min(chunk, episodes - first), seed + 7919 * i, time_limit_s,
                start_policy=start_policy, start_shield=shield, advance=advance,
            )
            parts.append(LabelledStates.from_rollout(rollout))
            del rollout
            for name in totals:
                totals[name] += float(stats[name])
    finally:
        torch.set_num_threads(threads)
    labels = LabelledStates.concat(parts)
    totals |= {"labels": float(len(labels)), "wall_s": time.perf_counter() - t0, "cached": 0.0}
    if path is not None:
        labels.save(path)
    return labels, totals


__all__ = ["CHUNK_AGENT_STEPS", "collect_labels", "label_key", "weights_digest"]
