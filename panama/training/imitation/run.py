"""The imitation recipe: labels from resets, fit; then rounds of aggregation and fitting.

Round 0 labels ``episodes`` expert episodes of every source from fresh resets and fits the
network on them. Each later round plays the current policy (through the shield, as
``panama_cs`` runs) on new instances of every source, lets LaCAM* solve each from where the
policy stalls, adds those labels to everything so far and fits again. After every round the
policy is evaluated on held-out generated instances of every source (other seeds than any
label's), raw and shielded, and written as ``round<r>.pt`` (a policy checkpoint:
``load_policy`` and ``panama.evaluate policies=[<file>]`` read it).

Nothing is lost: ``state.pt`` (weights, optimizer, round and step, random state) is written
atomically every ``checkpoint_updates`` steps and at every round's end, labels are cached by
content (``collect``), and ``run_imitation`` on the same run dir continues where it stopped.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from panama.env import EnvConfig, make_env
from panama.models.policy import build_qnet, make_qvalue_policy
from panama.models.qnet import QNetConfig
from panama.models.sampling import SampledPolicy
from panama.training.checkpoint import (
    load_checkpoint,
    load_qnet,
    model_payload,
    observation_shape,
    save_atomic,
)
from panama.training.curriculum import greedy_evaluation, shielded_evaluation
from panama.training.imitation.collect import collect_labels
from panama.training.imitation.dataset import LabelledStates
from panama.training.imitation.fit import FitConfig, agreement, fit, make_optimizer
from panama.training.imitation.policy_expert import register_experts
from panama.training.imitation.sources import SourceConfig
from panama.training.progress import RunProgress
from panama.training.run_logger import git_revision
from panama.utils.validate import require_bool, require_int, require_number

log = logging.getLogger("panama.imitation")
STATE = "state.pt"
ROUNDS = "rounds.jsonl"
HELDOUT_SEED = 900_001
AGGREGATION = ("shield", "raw", "sample")  # evaluation instances: env seeds no label's source uses


@dataclass
class ImitationConfig:
    """The imitation recipe (``python -m panama.imitate``; conf/imitate.yaml).

    Attributes:
        init_from: a shipped policy name or checkpoint to start from (its observation settings
            are kept), or None for a fresh ``model`` on ``env``'s observations.
        model: the network when ``init_from`` is None.
        env: observation settings when ``init_from`` is None (map and N come from sources).
        network: D-Net on or off in every source's env (the SINR channel the policy sees, the
            SINR map a network-aware expert plans with); None keeps the starting policy's.
        blackout_cost: the env's ``blackout_cost`` in every source (the observation's waypoints
            follow the coverage-weighted cheapest path; needs the network on); None keeps the
            starting policy's. Give the expert the same distances (``pibt_swap_net``).
        sources: the instance families (``SourceConfig``).
        planner: the expert (a planner registry name, or a shielded shipped policy of
            ``policy_expert.EXPERTS``, e.g. ``panama_cs_c2``).
        time_limit_s: the expert's anytime budget per instance.
        rounds: 1 = labels from resets only; each further round aggregates.
        updates: learning steps per round.
        aggregation: how each aggregation round plays the policy before the expert takes
            over, ``shield`` (through the CS-PIBT shield, as ``panama_cs`` runs) or ``raw``
            (greedy, as ``panama`` runs); entry r-1 is round r's, repeated cyclically. The
            two fail differently: shielded, agents stall in long queues; raw, an agent resting
            on its goal never steps aside for one that must pass (the raw policy of round 0
            ends most 16-agent episodes with every agent off its goal blocked for good).
            ``sample``: raw, each action drawn from softmax(Q / ``sample_temperature``), as
            ``panama_sample`` runs: it leaves those deadlocks and jams in denser crowds.
        sample_temperature: the ``sample`` mode's temperature (the evaluation's default for
            ``panama_sample``, chosen on held-out generated instances; docs/deployment.md).
        holdout_labels: labels kept out of fitting to measure agreement.
        eval_episodes: held-out evaluation episodes per source after each round (0: none).
        checkpoint_updates: write ``state.pt`` every this many steps.
        seed: seeds labels, fitting and evaluation.
        cache_dir: where label files are cached (outside the repository).
        fit: the supervised learner.
    """

    init_from: str | None = "panama"
    model: QNetConfig = field(default_factory=QNetConfig)
    env: EnvConfig = field(default_factory=EnvConfig)
    network: bool | None = None
    blackout_cost: int | None = None
    sources: list[SourceConfig] = field(default_factory=list)
    planner: str = "lacam"
    time_limit_s: float = 0.2
    rounds: int = 3
    updates: int = 20_000
    aggregation: list[str] = field(default_factory=lambda: ["shield", "raw"])
    sample_temperature: float = 1.5
    holdout_labels: int = 20_000
    eval_episodes: int = 32
    checkpoint_updates: int = 2_000
    seed: int = 0
    cache_dir: str = "~/.cache/panama/labels"
    fit: FitConfig = field(default_factory=FitConfig)

    def __post_init__(self) -> None:
        self.sources = [s if isinstance(s, SourceConfig) else SourceConfig(**s)
                        for s in self.sources]
        if not self.sources:
            raise ValueError("imitation.sources is empty: name at least one instance family")
        for name, lo in (("rounds", 1), ("updates", 0), ("holdout_labels", 0),
                         ("eval_episodes", 0), ("checkpoint_updates", 1), ("seed", 0)):
            require_int(f"imitation.{name}", getattr(self, name), lo)
        require_number("imitation.time_limit_s", self.time_limit_s, positive=True)
        require_number("imitation.sample_temperature", self.sample_temperature, positive=True)
        if not self.aggregation or any(m not in AGGREGATION for m in self.aggregation):
            raise ValueError(f"imitation.aggregation: each entry must be one of {AGGREGATION}, "
                             f"got {self.aggregation}")
        if self.network is not None:
            require_bool("imitation.network", self.network)
        if self.blackout_cost is not None:
            require_int("imitation.blackout_cost", self.blackout_cost, 0)
        from panama.mapf.registry import available_planners

        register_experts()  # the shielded-policy experts (policy_expert.EXPERTS)
        if self.planner not in available_planners():
            raise ValueError(f"imitation.planner: unknown planner {self.planner!r}; known: "
                             f"{sorted(available_planners())}")


def _network(cfg: ImitationConfig) -> tuple[torch.nn.Module, QNetConfig, EnvConfig]:
    """The network, its config and the observation settings every source's env starts from
    (the starting policy's, with the run's ``network`` / ``blackout_cost`` where given)."""
    if cfg.init_from is None:
        qnet, model_cfg, base = build_qnet(cfg.model, observation_shape(cfg.env)), cfg.model, cfg.env
    else:
        qnet, base = load_qnet(cfg.init_from)
        model_cfg = QNetConfig(**load_checkpoint(cfg.init_from)["model_config"])
    changes = {name: getattr(cfg, name) for name in ("network", "blackout_cost")
               if getattr(cfg, name) is not None}
    return qnet, model_cfg, dataclasses.replace(base, **changes)  # EnvConfig checks the pair


def policy_checkpoint(qnet: torch.nn.Module, model_cfg: QNetConfig, env_cfg: EnvConfig,
                      extra: dict[str, Any] | None = None) -> dict[str, Any]:
    return model_payload(model_cfg, env_cfg) | {"model": qnet.state_dict()} | (extra or {})


def _labels(cfg: ImitationConfig, base: EnvConfig, round_: int, start: Any,
            bars: RunProgress) -> tuple[list[LabelledStates], dict[str, Any]]:
    """Round ``round_``'s labels of every source (round 0 from resets, later ones from where
    ``start`` leaves the instances)."""
    cache = Path(cfg.cache_dir).expanduser()
    parts, report = [], {}
    for i, src in enumerate(cfg.sources):
        count = src.episodes if round_ == 0 else src.aggregate_episodes
        if count == 0:
            continue
        seed = cfg.seed * 1_000_003 + 10_007 * round_ + 101 * i + 1
        mode = "reset" if round_ == 0 else cfg.aggregation[(round_ - 1) % len(cfg.aggregation)]
        first = start
        if mode == "sample":  # a module whose state (so the cache key) carries the temperature
            first = SampledPolicy(start, cfg.sample_temperature, seed=seed)
        with bars.task(f"round {round_} · labels {src.name}", count, "ep") as advance:
            labels, stats = collect_labels(
                src, base, count, seed, cfg.planner, cfg.time_limit_s,
                start_policy=None if round_ == 0 else first, shield=mode == "shield",
                cache=cache, advance=advance,
            )
        parts.append(labels)
        report[src.name] = stats | {"start": mode}
        log.info("round %d labels %s: %s", round_, src.name, stats)
    return parts, report


def evaluate_sources(policy: Any, base: EnvConfig, cfg: ImitationConfig,
                     bars: RunProgress) -> dict[str, dict[str, float]]:
    """Raw (greedy and sampled) and shielded success, ISR and SoC on held-out generated
    instances per source."""
    out = {}
    for i, src in enumerate(cfg.sources):
        env_cfg = src.env_config(base, HELDOUT_SEED + 31 * i)
        env = make_env(env_cfg, batch_size=[cfg.eval_episodes], seed=HELDOUT_SEED + 31 * i)
        row = {}
        with bars.task(f"evaluation {src.name}", 3 * cfg.eval_episodes, "ep") as advance:
            raw = greedy_evaluation(policy, env, HELDOUT_SEED + i, progress=advance)
            sampled = greedy_evaluation(SampledPolicy(policy, cfg.sample_temperature, seed=i),
                                        env, HELDOUT_SEED + i, progress=advance)
            shielded = shielded_evaluation(policy, env, HELDOUT_SEED + i, progress=advance)
        for name, metrics in (("raw", raw), ("sample", sampled), ("shield", shielded)):
            for k in ("success", "isr", "sum_of_costs", "makespan"):
                row[f"{name}_{k}"] = float(metrics[k])
        out[src.name] = row
    return out


def _split(n: int, holdout: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    order = np.random.default_rng([seed, 17]).permutation(n)
    k = min(holdout, n // 10)
    return order[k:], order[:k]


def run_imitation(cfg: ImitationConfig, run_dir: Path, bars: RunProgress | None = None,
                  resolved_yaml: str | None = None) -> list[dict[str, Any]]:
    """Run (or continue) the recipe in ``run_dir``; returns one record per finished round."""
    run_dir.mkdir(parents=True, exist_ok=True)
    bars = bars or RunProgress(bars=False)
    if resolved_yaml is not None and not (run_dir / "config.yaml").exists():
        (run_dir / "config.yaml").write_text(resolved_yaml)
    if not (run_dir / "git_revision.txt").exists():
        (run_dir / "git_revision.txt").write_text(git_revision() + "\n")
    torch.manual_seed(cfg.seed)
    qnet, model_cfg, base = _network(cfg)
    optimizer = make_optimizer(qnet, cfg.fit)
    rounds_file = run_dir / ROUNDS
    records = [json.loads(x) for x in rounds_file.read_text().splitlines()] \
        if rounds_file.exists() else []
    state = {"round": len(records), "done": 0}
    if (run_dir / STATE).exists():
        saved = torch.load(run_dir / STATE, weights_only=False)
        qnet.load_state_dict(saved["model"])
        optimizer.load_state_dict(saved["optimizer"])
        state = saved["progress"]
        log.info("resumed at round %d, step %d", state["round"], state["done"])
    policy = make_qvalue_policy(qnet, model_cfg.num_actions).eval()
    labels: list[LabelledStates] = []
    for r in range(cfg.rounds):  # labels of finished rounds come back from the cache
        if r > state["round"]:
            break
        start = None
        if r > 0:  # aggregation starts from the policy as the previous round left it
            prev = make_qvalue_policy(_round_qnet(run_dir, r - 1), model_cfg.num_actions)
            start = prev.eval()
        parts, report = _labels(cfg, base, r, start, bars)
        labels.extend(parts)
        if r < state["round"]:
            continue
        data = LabelledStates.concat(labels)
        train_idx, hold_idx = _split(len(data), cfg.holdout_labels, cfg.seed + r)
        rng = np.random.default_rng([cfg.seed, r, state["done"]])
        t0 = time.perf_counter()
        fit_metrics: dict[str, float] = {}
        with bars.task(f"round {r} · fitting on {len(train_idx):,} labels", cfg.updates,
                       "update") as advance:
            advance(state["done"])  # a resumed round's steps so far
            while state["done"] < cfg.updates:
                steps = min(cfg.checkpoint_updates, cfg.updates - state["done"])
                fit_metrics = fit(qnet, optimizer, data, train_idx, steps, cfg.fit, rng, advance)
                state["done"] += steps
                _save_state(run_dir, qnet, optimizer, state)
                log.info("round %d step %d: %s", r, state["done"], fit_metrics)
        record: dict[str, Any] = {
            "round": r, "labels": len(data), "updates": cfg.updates,
            "fit_s": time.perf_counter() - t0, "labels_report": report,
            "train": fit_metrics, "holdout": agreement(qnet, data, hold_idx),
        }
        if cfg.eval_episodes:
            record["eval"] = evaluate_sources(policy, base, cfg, bars)
        save_atomic(policy_checkpoint(qnet, model_cfg, base, {"imitation_round": r}),
                    run_dir / f"round{r}.pt")
        records.append(record)
        with rounds_file.open("a") as f:
            f.write(json.dumps(record) + "\n")
        state = {"round": r + 1, "done": 0}
        _save_state(run_dir, qnet, optimizer, state)
        log.info("round %d: %s", r, json.dumps(record))
    return records


def best_round(records: list[dict[str, Any]]) -> int:
    """The round to ship, chosen on held-out generated instances only: the highest mean
    success over the sources, shielded and raw-sampled counted alike where a record has both
    (one policy serves ``panama_cs`` and ``panama_sample``), then the lowest mean shielded sum
    of costs relative to the first round's (so large instances do not outweigh small ones)."""
    if not records:
        raise ValueError("no finished round to choose from")
    if not all("eval" in r for r in records):
        return records[-1]["round"]
    first = records[0]["eval"]
    modes = ["shield"] + (["sample"] if all("sample_success" in m for r in records
                                            for m in r["eval"].values()) else [])

    def score(r: dict[str, Any]) -> tuple[float, float]:
        ev = r["eval"]
        success = float(np.mean([m[f"{mode}_success"] for m in ev.values() for mode in modes]))
        cost = float(np.mean([m["shield_sum_of_costs"] / max(first[k]["shield_sum_of_costs"], 1.0)
                              for k, m in ev.items()]))
        return success, -cost

    return max(records, key=score)["round"]


def _round_qnet(run_dir: Path, r: int) -> torch.nn.Module:
    qnet, _ = load_qnet(run_dir / f"round{r}.pt")
    return qnet


def _save_state(run_dir: Path, qnet: torch.nn.Module, optimizer: torch.optim.Optimizer,
                progress: dict[str, Any]) -> None:
    save_atomic({"model": qnet.state_dict(), "optimizer": optimizer.state_dict(),
                 "progress": dict(progress)}, run_dir / STATE)


__all__ = ["ImitationConfig", "best_round", "evaluate_sources", "policy_checkpoint", "run_imitation"]
