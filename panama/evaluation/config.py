"""Typed configuration of an evaluation run (``python -m panama.evaluate``).

Plain dataclasses with real defaults: Hydra composes YAML overrides into them (the entry point
registers them in the ConfigStore), and library code can build them directly. Fields that accept
"one value or a list" on the command line (``agents=8`` or ``agents=[8,16]``) are typed ``Any``
and normalized to lists in ``__post_init__``, which also checks every field.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from panama.evaluation.benchmark.config import BenchmarkConfig
from panama.evaluation.types import SAMPLE_TEMPERATURE
from panama.mapf.cs_pibt import DISTANCE_PRIOR, STALL_STEPS, SWAP, TIE_NOISE
from panama.utils.ray_runtime import RayConfig
from panama.utils.validate import (
    require_in,
    require_int,
    require_ints,
    require_number,
    require_range,
)

DEFAULT_FAMILY = "random-32-32-10"
EXECUTORS = ("local", "ray")


def _as_list(value: Any) -> list[Any]:
    if value is None:
        return []
    if isinstance(value, str | int | float | bool):
        return [value]
    return list(value)


def _as_bool(owner: str, value: Any) -> bool:
    if isinstance(value, bool):
        return value
    if isinstance(value, str) and value.lower() in ("true", "false", "on", "off"):
        return value.lower() in ("true", "on")
    raise ValueError(f"{owner} must be true/false, got {value!r}")


@dataclass
class InstancesConfig:
    """Generated instances of a map family, used when no scenario files are given.

    Attributes:
        family: map family name (``random-32-32-10``, ``room-32-32-4``, ...) or a ``.map`` path;
            ``None`` = ``random-32-32-10`` when ``scenarios`` is empty too.
        count: instances per agent count; instance ``k`` lives on the family's map drawn with
            seed ``seed + k`` (a ``.map`` path or the warehouse layout is the same map each time).
        seed: base seed of maps and of starts/goals (independent of the run ``seeds``).
        swap_fraction: share of agent pairs generated as swapped head-on pairs (the env default).
    """

    family: str | None = None
    count: int = 25
    seed: int = 0
    swap_fraction: float = 1.0

    def __post_init__(self) -> None:
        require_int("instances.count", self.count, 1)
        require_int("instances.seed", self.seed, 0)
        require_range("instances.swap_fraction", self.swap_fraction, 0.0, 1.0)


@dataclass
class EvalConfig:
    """One evaluation run: policies x instances x seeds x network settings.

    Attributes:
        policy: one policy (shorthand for ``policies=[...]``); both may be given, ``policy`` first.
        policies: baseline names (``pibt``, ``pibt_swap``, ``lacam``, ``independent``, ``random``,
            ``pibt_net``, ``lacam_net``) or checkpoint paths (``.pt`` or an existing file).
        scenarios: ``.scen`` files and/or folders of them (searched recursively).
        map: the ``.map`` to use when it is not found next to the scenarios.
        scenario_limit: at most this many scenario files per map (``None`` = all), in name order.
        agents: agent counts N; instance = the first N agents of each scenario (MovingAI rule).
        instances: generated instances (when ``scenarios`` is empty).
        max_steps: horizon of planners and rollouts; longer plans count as failures.
        time_limit_s: planner time limit per instance (LaCAM*'s anytime budget).
        seeds: run seeds (planner tie-breaks, random policy, env); each seed is a separate row.
        network: what the policies see: ``false`` (no SINR), ``true`` (the SINR map), or a list
            ``[false,true]`` to run both. Link metrics are measured regardless (``link_metrics``).
        link_metrics: measure SINR and blackouts along every solution with D-Net's default
            deployment for the map (needs ``panama.wireless``; NaN columns when unavailable).
        wireless_seed: D-Net seed (shadowing) for both the policies' map and the metrics.
        workers: instance-level parallelism; ``0``/``1`` = in this process, ``k`` = k spawned
            worker processes; with ``executor=ray``, the most tasks in flight (0 = the
            cluster's CPUs).
        executor: ``local`` (this machine: in process or the ``workers`` pool) or ``ray``
            (every job a Ray task on the cluster of ``ray``; docs/scaling.md).
        ray: the Ray cluster of ``executor=ray`` (``ray.address=local`` starts one here,
            ``auto`` joins the cluster ``ray start`` runs on this machine).
        rollout_batch: learned/random policies run this many same-shape instances in one env.
        shield_stall_steps: ``<policy>_cs`` entries: an agent that has not come closer to its
            goal for this many steps ranks its moves by distance until it does (0 = CS-PIBT as
            published; ``panama.models.shield``).
        shield_swap: ``<policy>_cs`` entries: the shield adds PIBT+swap's swap technique, so
            two agents that meet head-on in a corridor get past each other (false = CS-PIBT
            as published; ``panama.models.shield``, docs/deployment.md for the measurement).
        shield_distance_prior: ``<policy>_cs`` entries: weight of each move's change of the
            distance to the goal next to the network's probability for it (0 = the network's
            ranking alone; ``panama.models.shield``, docs/deployment.md for the measurement).
        shield_tie_noise: ``<policy>_cs`` entries: uniform noise of this size added to each
            move's key every step, so near-ties are broken at random as PIBT breaks them
            (0 = deterministic; a deterministic ranking lets agents livelock in crowds).
        shield_sinr_weight: ``<policy>_cs`` entries: weight of the normalized SINR (D-Net's map
            with ``wireless_seed``) of each move's target cell in the shield's ranking: the
            blackout / makespan knob of a deployed policy (0 = coverage only through the
            network's Q-values; ``panama.models.shield``, docs/deployment.md).
        shield_blackout_cost: ``<policy>_cs`` entries: extra cost of a step in a blackout cell
            (D-Net's map with ``wireless_seed``) in the distances the shield ranks by, so agents
            detour around blackout zones where that is cheaper (an int >= 0; 0 = shortest
            paths; ``panama.planning.coverage``, docs/deployment.md).
        blackout_cost: learned policies with the network on: the env's ``blackout_cost`` (the
            coverage-weighted distances behind the observation's waypoints, ``EnvConfig``);
            None = each policy's own (its card's env config), an int >= 0 overrides it: the
            blackout / makespan knob of a policy trained with one. Planners ignore it.
        sample_temperature: ``<policy>_sample`` entries: every agent draws its action from
            softmax(Q / T) each step instead of taking the argmax (> 0; the raw policy, no
            shield; ``panama.models.sampling``, docs/deployment.md for the measurement).
        device: torch device of learned-policy rollouts.
        progress: show a tqdm progress bar over instances.
        save_paths: write ``paths.npz`` (every solution, reloadable with ``load_paths``).
        plots: write the PNG plots.
        animations: number of GIF animations (first instances, first seed, one per policy).
        animation_max_frames: longest GIF (later steps are subsampled).
        out_dir: where results go; ``None`` = the current directory (Hydra's run dir).
        benchmark: a benchmark with published results (``benchmark=pogema``): its suites'
            instances replace ``scenarios``/``instances``/``agents``, each suite runs at its
            own horizon (``max_steps`` is ignored) and the results are compared with the
            published solvers (:mod:`panama.evaluation.benchmark`); ``None`` = a plain run.
        resume: the run dir of an interrupted evaluation: its finished jobs (journaled under
            ``partial/`` as they finished) are kept and only the others run; the complete
            results go to ``out_dir`` (which may be that same dir). Jobs count as the same
            when policy, settings and instance are.
    """

    policy: str | None = None
    policies: Any = None
    scenarios: Any = None
    map: str | None = None
    scenario_limit: int | None = None
    agents: Any = field(default_factory=lambda: [8])
    instances: InstancesConfig = field(default_factory=InstancesConfig)
    max_steps: int = 1000
    time_limit_s: float = 10.0
    seeds: Any = field(default_factory=lambda: [0])
    network: Any = False
    link_metrics: bool = True
    wireless_seed: int = 0
    workers: int = 0
    executor: str = "local"
    ray: RayConfig = field(default_factory=RayConfig)
    rollout_batch: int = 16
    shield_stall_steps: int = STALL_STEPS
    shield_swap: bool = SWAP
    shield_distance_prior: float = DISTANCE_PRIOR
    shield_tie_noise: float = TIE_NOISE
    shield_sinr_weight: float = 0.0
    shield_blackout_cost: int = 0
    blackout_cost: int | None = None
    sample_temperature: float = SAMPLE_TEMPERATURE
    device: str = "cpu"
    progress: bool = True
    save_paths: bool = True
    plots: bool = True
    animations: int = 1
    animation_max_frames: int = 200
    out_dir: str | None = None
    benchmark: BenchmarkConfig | None = None
    resume: str | None = None

    def __post_init__(self) -> None:
        if isinstance(self.instances, dict):
            self.instances = InstancesConfig(**self.instances)
        if isinstance(self.ray, dict):
            self.ray = RayConfig(**self.ray)
        if isinstance(self.benchmark, dict):
            self.benchmark = BenchmarkConfig(**self.benchmark)
        if self.benchmark is not None and (self.scenarios or self.instances.family):
            raise ValueError(
                "benchmark= brings its own instances: drop scenarios= and instances.family="
            )
        require_in("executor", self.executor, EXECUTORS)
        names = ([self.policy] if self.policy else []) + [str(p) for p in _as_list(self.policies)]
        self.policies = list(dict.fromkeys(names)) or ["pibt"]
        self.policy = None
        self.scenarios = [str(s) for s in _as_list(self.scenarios)]
        if self.scenarios and self.instances.family is not None:
            raise ValueError("give either scenarios= or instances.family=, not both")
        self.agents = require_ints("agents", _as_list(self.agents))
        if not self.agents or min(self.agents) < 1:
            raise ValueError(f"agents must list counts >= 1, got {self.agents}")
        self.seeds = require_ints("seeds", _as_list(self.seeds))
        if not self.seeds:
            raise ValueError("seeds must list at least one seed")
        self.network = list(dict.fromkeys(_as_bool("network", v) for v in _as_list(self.network)))
        if not self.network:
            raise ValueError("network must be true, false or a list of them")
        self.shield_swap = _as_bool("shield_swap", self.shield_swap)
        for name, lo in (
            ("max_steps", 1),
            ("workers", 0),
            ("rollout_batch", 1),
            ("shield_stall_steps", 0),
            ("animations", 0),
            ("animation_max_frames", 2),
            ("wireless_seed", 0),
        ):
            require_int(name, getattr(self, name), lo)
        if self.scenario_limit is not None and self.scenario_limit < 1:
            raise ValueError(f"scenario_limit must be >= 1 or null, got {self.scenario_limit}")
        require_number("time_limit_s", self.time_limit_s, positive=True)
        require_number("shield_distance_prior", self.shield_distance_prior, nonneg=True)
        require_number("shield_tie_noise", self.shield_tie_noise, nonneg=True)
        require_number("shield_sinr_weight", self.shield_sinr_weight, nonneg=True)
        require_int("shield_blackout_cost", self.shield_blackout_cost, 0)
        if self.blackout_cost is not None:
            require_int("blackout_cost", self.blackout_cost, 0)
        require_number("sample_temperature", self.sample_temperature, positive=True)
        self.resume = str(self.resume) if self.resume else None

    @property
    def family(self) -> str | None:
        """The generated-instance family, or None in scenario mode."""
        if self.scenarios:
            return None
        return self.instances.family or DEFAULT_FAMILY


__all__ = ["DEFAULT_FAMILY", "EvalConfig", "InstancesConfig"]
