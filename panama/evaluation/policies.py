"""What a ``policies=`` entry means: a planner, ``random``, a shipped policy or a checkpoint.

A shipped policy's name (``panama``, ``panama_net``: see :mod:`panama.pretrained`) or a
checkpoint may carry the suffix ``_cs`` (``panama_cs``, ``runs/x/last.pt_cs``): the same
network with its joint moves settled by CS-PIBT (:mod:`panama.models.shield`); or ``_sample``
(``panama_sample``): the same network, raw, every agent drawing its action from
softmax(Q / ``sample_temperature``) instead of taking the argmax (:mod:`panama.models.sampling`).

Each kind has a runner with the same signature, ``run(policy, instances, settings) ->
list[Outcome]``, registered in ``POLICY_RUNNERS`` (planners run one instance at a time; env-based
policies run a batch of same-shape instances in one env).
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable, Sequence
from functools import partial
from pathlib import Path

import numpy as np

from panama import pretrained
from panama.evaluation.instances import Instance
from panama.evaluation.links import sinr_map
from panama.evaluation.types import Outcome, PolicySpec, Settings
from panama.mapf.registry import available_planners, get_planner
from panama.utils.warmup import swap_instance, warm_up

RANDOM = "random"
CHECKPOINT_SUFFIXES = (".pt", ".pth", ".ckpt")
CHECKPOINT_IN_RUN_DIR = "last.pt"  # a training run dir names its latest checkpoint so
SHIELD_SUFFIX = "_cs"  # CS-PIBT over the network's action ranking
SAMPLE_SUFFIX = "_sample"  # actions drawn from softmax(Q / T)
SUFFIX_KINDS = {SHIELD_SUFFIX: "shielded", SAMPLE_SUFFIX: "sampled"}


def _checkpoint_name(path: Path) -> str:
    """``run/last.pt`` -> ``run-last`` (training's generic names need their run dir), else stem."""
    if re.fullmatch(r"last|stage\d+|checkpoint", path.stem):
        return f"{path.resolve().parent.name}-{path.stem}"
    return path.stem


def resolve_policy(entry: str) -> PolicySpec:
    """Turn a ``policies=`` entry into a PolicySpec; raises ValueError listing the known names."""
    entry = str(entry)
    if entry == RANDOM:
        return PolicySpec(RANDOM, "random", RANDOM)
    if entry in available_planners():
        return PolicySpec(entry, "planner", entry)
    if pretrained.is_pretrained(entry):
        return PolicySpec(entry, "checkpoint", str(pretrained.weights_path(entry)))
    for suffix, kind in SUFFIX_KINDS.items():
        if entry.endswith(suffix) and len(entry) > len(suffix):
            try:
                base = resolve_policy(entry.removesuffix(suffix))
            except ValueError:
                base = None
            if base is not None and base.kind == "checkpoint":
                return PolicySpec(base.name + suffix, kind, base.target)
    path = Path(entry).expanduser()
    if path.is_dir() and (path / CHECKPOINT_IN_RUN_DIR).is_file():  # a training run dir
        return PolicySpec(path.resolve().name, "checkpoint", str(path.resolve()))
    if path.suffix in CHECKPOINT_SUFFIXES or path.is_file():
        if not path.is_file():
            raise ValueError(f"checkpoint {path} does not exist")
        return PolicySpec(_checkpoint_name(path), "checkpoint", str(path.resolve()))
    shipped = [name + suffix for name in pretrained.available() for suffix in ("", SHIELD_SUFFIX)]
    known = ", ".join([*available_planners(), RANDOM, *shipped])
    raise ValueError(
        f"unknown policy {entry!r}: expected one of {known}, or a checkpoint path (optionally "
        f"with {' or '.join(map(repr, SUFFIX_KINDS))} appended)"
    )


def resolve_policies(entries: Sequence[str]) -> list[PolicySpec]:
    """Resolve all entries; duplicate display names get a ``#k`` suffix."""
    specs: list[PolicySpec] = []
    seen: dict[str, int] = {}
    for entry in entries:
        spec = resolve_policy(entry)
        count = seen.get(spec.name, 0)
        seen[spec.name] = count + 1
        if count:
            spec = PolicySpec(f"{spec.name}#{count + 1}", spec.kind, spec.target)
        specs.append(spec)
    return specs


def _warm_up(name: str) -> None:
    """Run a planner once on a tiny instance so numba compilation is not timed."""
    warm_up(("planner", name), partial(_plan_tiny, name))


def _plan_tiny(name: str) -> None:
    get_planner(name)(*swap_instance((3, 3)), time_limit_s=1.0, seed=0, max_steps=20)


def run_planner(
    spec: PolicySpec, instances: Sequence[Instance], settings: Settings
) -> list[Outcome]:
    """Plan each instance with the registry planner ``spec.target``."""
    planner = get_planner(spec.target)
    _warm_up(spec.target)
    outcomes = []
    for inst in instances:
        grid = inst.grid()
        sinr = sinr_map(grid, settings.wireless_seed) if settings.network else None
        t0 = time.perf_counter()
        try:
            res = planner(
                grid,
                inst.starts,
                inst.goals,
                time_limit_s=settings.time_limit_s,
                seed=settings.seed,
                max_steps=settings.max_steps,
                sinr=sinr,
            )
        except Exception as exc:  # a crashing planner is a failed instance, not a failed run
            empty = inst.starts[None].astype(np.int64)
            outcomes.append(
                Outcome(empty, time.perf_counter() - t0, error=f"{type(exc).__name__}: {exc}")
            )
            continue
        first = res.first_solution_s
        outcomes.append(
            Outcome(
                np.asarray(res.paths, dtype=np.int64),
                float(res.wall_s),
                None if first is None or math.isnan(first) else float(first),
                info={"planner_solved": bool(res.solved)},
            )
        )
    return outcomes


def _run_env_policy(
    spec: PolicySpec, instances: Sequence[Instance], settings: Settings
) -> list[Outcome]:
    from panama.evaluation.rollout import run_env_policy  # torch and the env only when needed

    return run_env_policy(spec, instances, settings)


PolicyRunner = Callable[[PolicySpec, Sequence[Instance], Settings], list[Outcome]]
POLICY_RUNNERS: dict[str, PolicyRunner] = {
    "planner": run_planner,
    "random": _run_env_policy,
    "checkpoint": _run_env_policy,
    "shielded": _run_env_policy,
    "sampled": _run_env_policy,
}

__all__ = [
    "POLICY_RUNNERS",
    "RANDOM",
    "SAMPLE_SUFFIX",
    "SHIELD_SUFFIX",
    "resolve_policies",
    "resolve_policy",
    "run_planner",
]
