"""The records an evaluation run passes between its steps.

resolve a policy (:class:`PolicySpec`) -> run it under :class:`Settings` (an :class:`Outcome` per
instance) -> measure links (:class:`LinkStats`) -> check and name it (a :class:`ResultRow`) ->
everything together (:class:`EvalRun`), which reports and animations read. Only records live
here, so every step can import them without importing another step.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

from panama.mapf.cs_pibt import DISTANCE_PRIOR, STALL_STEPS, SWAP, TIE_NOISE
from panama.mapf.types import SavedSolution

# ``<policy>_sample`` entries draw each action from softmax(Q / T) (panama.models.sampling);
# T chosen on held-out generated instances (docs/deployment.md).
SAMPLE_TEMPERATURE = 1.5
# PolicySpec kinds that run a network: a checkpoint greedy, shielded or sampled
LEARNED_KINDS = ("checkpoint", "shielded", "sampled")


@dataclass(frozen=True)
class PolicySpec:
    """A resolved policy.

    Attributes:
        name: the ``policy`` column (baseline name or checkpoint file stem).
        kind: ``"planner"``, ``"random"``, ``"checkpoint"`` or ``"shielded"`` (a checkpoint run
            through CS-PIBT); a key of ``POLICY_RUNNERS``.
        target: the planner's registry name or the checkpoint path.
    """

    name: str
    kind: str
    target: str

    @property
    def batched(self) -> bool:
        """Env-based policies roll out several instances per env."""
        return self.kind != "planner"

    @property
    def learned(self) -> bool:
        """Runs a network (a checkpoint, however it acts)."""
        return self.kind in LEARNED_KINDS


@dataclass(frozen=True)
class Settings:
    """Run-wide knobs a policy runner needs (picklable)."""

    max_steps: int
    time_limit_s: float
    seed: int
    network: bool
    wireless_seed: int = 0
    device: str = "cpu"
    shield_stall_steps: int = STALL_STEPS  # EvalConfig.shield_stall_steps
    shield_swap: bool = SWAP  # EvalConfig.shield_swap
    shield_distance_prior: float = DISTANCE_PRIOR  # EvalConfig.shield_distance_prior
    shield_tie_noise: float = TIE_NOISE  # EvalConfig.shield_tie_noise
    sample_temperature: float = SAMPLE_TEMPERATURE  # EvalConfig.sample_temperature
    shield_sinr_weight: float = 0.0  # EvalConfig.shield_sinr_weight
    shield_blackout_cost: int = 0  # EvalConfig.shield_blackout_cost
    blackout_cost: int | None = None  # EvalConfig.blackout_cost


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


@dataclass(frozen=True)
class LinkStats:
    """Link quality along a solution: agent i at steps t = 0..cost_i (see ``link_stats``).

    Attributes:
        mean_sinr_db: mean serving SINR [dB].
        min_sinr_db: worst SINR any agent saw [dB].
        blackout_steps: agent-steps with SINR below kappa (D-Net's blackout flag).
    """

    mean_sinr_db: float = math.nan
    min_sinr_db: float = math.nan
    blackout_steps: float = math.nan


@dataclass
class ResultRow:
    """One CSV row (column order = field order)."""

    map: str
    scenario: str
    agents: int
    policy: str
    network: bool
    seed: int
    solved: bool
    valid: bool
    reached: bool
    makespan: float
    sum_of_costs: float
    isr: float
    steps: int  # T, the horizon of the returned paths
    soc_lower_bound: int  # sum of single-agent shortest distances
    wall_s: float
    step_wall_s: float
    first_solution_s: float
    mean_sinr_db: float
    min_sinr_db: float
    blackout_steps: float
    violations: int
    error: str
    instance: str

    @classmethod
    def columns(cls) -> list[str]:
        return [f.name for f in fields(cls)]

    def as_dict(self) -> dict[str, object]:
        return asdict(self)


@dataclass
class EvalRun:
    """Everything a run produced (rows and solutions in the same order)."""

    rows: list[ResultRow]
    solutions: list[SavedSolution]
    files: dict[str, Path] = field(default_factory=dict)

    @property
    def invalid(self) -> list[ResultRow]:
        return [r for r in self.rows if not r.valid]


__all__ = ["LEARNED_KINDS", "SAMPLE_TEMPERATURE", "EvalRun", "LinkStats", "Outcome", "PolicySpec", "ResultRow",
           "Settings"]
