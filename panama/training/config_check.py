"""What a resumed run may change, and env settings that the curriculum overrides.

A checkpoint holds the config it was trained with (``asdict(TrainConfig)``). Resuming compares
it with the composed config key by key (``curriculum.stages[0].map``, ``model.conv_channels``,
...): a run continued on another curriculum, model, env or algorithm would otherwise count its
old agent-steps towards the new settings and report a result nobody ran. Such differences
refuse to resume with the list of keys, unless ``resume_allow_changes`` names them (a key or a
group: ``[algo.eps_end]``, ``[curriculum]``), which is how budgets, epsilon and the like are
changed on purpose. How the run executes (:data:`FREE_KEYS`: workers, logging, checkpoint
intervals, the device, the total budget) may always change. Keys only one side has (an option
added or removed by a newer version of panama) are reported, not refused.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from panama.env import EnvConfig

# Where and how a run executes, not what it learns: free to change on resume.
FREE_KEYS = (
    "resume",
    "resume_allow_changes",
    "name",
    "device",
    "threads",
    "total_agent_steps",
    "collector",
    "logger",
    "checkpoint",
    "ray",
    "env.field_cache_mb",
)
# Env fields every curriculum stage sets (panama.training.curriculum.stage_env_config).
STAGE_FIELDS = ("map", "num_agents", "max_steps")


def flatten(value: Any, prefix: str = "") -> dict[str, Any]:
    """Nested dicts and lists of dicts -> ``{"a.b": v, "a.c[0].d": v}``; other lists are values."""
    if isinstance(value, dict):
        out: dict[str, Any] = {}
        for k, v in value.items():
            out.update(flatten(v, f"{prefix}.{k}" if prefix else str(k)))
        return out
    if isinstance(value, list | tuple) and value and all(isinstance(v, dict) for v in value):
        out = {f"{prefix}.length": len(value)}
        for i, v in enumerate(value):
            out.update(flatten(v, f"{prefix}[{i}]"))
        return out
    return {prefix: list(value) if isinstance(value, tuple) else value}


def covers(patterns: Iterable[str], key: str) -> bool:
    """Whether a pattern names ``key`` or a group or list holding it."""
    return any(key == p or key.startswith((f"{p}.", f"{p}[")) for p in patterns)


@dataclass
class ConfigDiff:
    """Differences between a checkpoint's config and the composed one (free keys left out).

    Attributes:
        changed: key -> (checkpoint value, composed value).
        only_saved: keys this version of panama does not know (ignored).
        only_now: keys the checkpoint predates (their composed value is used).
    """

    changed: dict[str, tuple[Any, Any]] = field(default_factory=dict)
    only_saved: dict[str, Any] = field(default_factory=dict)
    only_now: dict[str, Any] = field(default_factory=dict)


def diff_configs(saved: dict[str, Any], now: dict[str, Any]) -> ConfigDiff:
    a, b = flatten(saved), flatten(now)
    diff = ConfigDiff()
    for key in sorted(set(a) | set(b)):
        if covers(FREE_KEYS, key):
            continue
        if key not in b:
            diff.only_saved[key] = a[key]
        elif key not in a:
            diff.only_now[key] = b[key]
        elif a[key] != b[key]:
            diff.changed[key] = (a[key], b[key])
    return diff


def _group(key: str) -> str:
    """``curriculum.stages[2].map`` -> ``curriculum.stages`` (Hydra lists cannot hold ``[``)."""
    return key.split("[", 1)[0].removesuffix(".length")


def check_resume_config(
    saved: dict[str, Any], now: dict[str, Any], allowed: Iterable[str], source: str
) -> list[str]:
    """Refuse a resume whose composed config ``now`` differs from the checkpoint's ``saved``.

    Returns notes for the log (allowed changes, keys only one side knows). Raises ValueError
    listing every refused key with both values and the ``resume_allow_changes`` that allows
    them.
    """
    allowed = list(allowed)
    diff = diff_configs(saved, now)
    refused = {k: v for k, v in diff.changed.items() if not covers(allowed, k)}
    if refused:
        lines = [f"  {k}: checkpoint {old!r}, now {new!r}" for k, (old, new) in refused.items()]
        groups = ",".join(dict.fromkeys(_group(k) for k in refused))
        raise ValueError(
            f"resume={source}: the composed config differs from the checkpoint's in "
            f"{len(refused)} setting(s):\n" + "\n".join(lines) + "\nCompose the run's own "
            f"config (its experiment and overrides, see its .hydra/overrides.yaml), or allow "
            f"the change on purpose with resume_allow_changes=[{groups}]"
        )
    notes = [f"changed on purpose: {k}: {old!r} -> {new!r}" for k, (old, new) in
             diff.changed.items()]
    notes += [f"not in the checkpoint (a newer option): {k} = {v!r}" for k, v in
              diff.only_now.items()]
    notes += [f"unknown to this version, ignored: {k} = {v!r}" for k, v in
              diff.only_saved.items()]
    return notes


def replaced_env_fields(env: EnvConfig, default: EnvConfig) -> list[str]:
    """Warnings for ``env.map`` / ``env.num_agents`` / ``env.max_steps`` set away from
    ``default``: every curriculum stage replaces them with its own, so they would be dropped
    without a word."""
    return [
        f"env.{name}={getattr(env, name)!r} has no effect: every curriculum stage sets its own "
        f"{name} (curriculum.stages[k].{name}); change the stages instead"
        for name in STAGE_FIELDS
        if getattr(env, name) != getattr(default, name)
    ]


__all__ = [
    "FREE_KEYS",
    "ConfigDiff",
    "check_resume_config",
    "covers",
    "diff_configs",
    "flatten",
    "replaced_env_fields",
]
