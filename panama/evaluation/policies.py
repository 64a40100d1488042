"""What a ``policies=`` entry means: a planner from the registry, ``random``, or a checkpoint.

Each kind has a runner with the same signature, ``run(policy, instances, settings) ->
list[Outcome]``, registered in ``POLICY_RUNNERS`` (planners run one instance at a time; env-based
policies run a batch of same-shape instances in one env).
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import numpy as np

from panama.evaluation.baselines import available_planners, get_planner
from panama.evaluation.instances import Instance
from panama.evaluation.links import sinr_map
from panama.utils.warmup import swap_instance, warm_up

RANDOM = "random"
CHECKPOINT_SUFFIXES = (".pt", ".pth", ".ckpt")
CHECKPOINT_IN_RUN_DIR = "last.pt"  # a training run dir names its latest checkpoint so


@dataclass(frozen=True)
class PolicySpec:
    """A resolved policy.

    Attributes:
        name: the ``policy`` column (baseline name or checkpoint file stem).
        kind: ``"planner"``, ``"random"`` or ``"checkpoint"`` (a key of ``POLICY_RUNNERS``).
        target: the planner's registry name or the checkpoint path.
    """

    name: str
    kind: str
    target: str

    @property
    def batched(self) -> bool:
        """Env-based policies roll out several instances per env."""
        return self.kind != "planner"


@dataclass(frozen=True)
class Settings:
    """Run-wide knobs a policy runner needs (picklable)."""

    max_steps: int
    time_limit_s: float
    seed: int
    network: bool
    wireless_seed: int = 0
    device: str = "cpu"


@dataclass
class Outcome:
    """What a policy produced for one instance (before checking).

    Attributes:
        paths: (T+1, N, 2) int64 (row, col).
        wall_s: seconds spent solving this instance (batched rollouts: batch time / batch size).
        first_solution_s: planners' time to a first solution (NaN/None otherwise).
        error: a crash or refusal, empty when the policy ran.
        info: extras (e.g. the planner's own ``solved`` claim).
    """

    paths: np.ndarray
    wall_s: float
    first_solution_s: float | None = None
    error: str = ""
    info: dict[str, object] = field(default_factory=dict)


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
    path = Path(entry).expanduser()
    if path.is_dir() and (path / CHECKPOINT_IN_RUN_DIR).is_file():  # a training run dir
        return PolicySpec(path.resolve().name, "checkpoint", str(path.resolve()))
    if path.suffix in CHECKPOINT_SUFFIXES or path.is_file():
        if not path.is_file():
            raise ValueError(f"checkpoint {path} does not exist")
        return PolicySpec(_checkpoint_name(path), "checkpoint", str(path.resolve()))
    known = ", ".join([*available_planners(), RANDOM])
    raise ValueError(f"unknown policy {entry!r}: expected one of {known} or a checkpoint path")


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
    from panama.evaluation.rollout import run_env_policy  # torch + env only when needed

    return run_env_policy(spec, instances, settings)


PolicyRunner = Callable[[PolicySpec, Sequence[Instance], Settings], list[Outcome]]
POLICY_RUNNERS: dict[str, PolicyRunner] = {
    "planner": run_planner,
    "random": _run_env_policy,
    "checkpoint": _run_env_policy,
}

__all__ = [
    "POLICY_RUNNERS",
    "RANDOM",
    "Outcome",
    "PolicySpec",
    "Settings",
    "resolve_policies",
    "resolve_policy",
]
