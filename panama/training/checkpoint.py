"""Checkpoints: atomic ``.pt`` files in the run dir, resuming, and ``load_policy`` for evaluation.

A checkpoint holds everything a run needs to continue: network and target network (the loss
module's state), optimizer, epsilon (an EGreedyModule buffer) and the beta schedule, the
counters and the curriculum stage, and the torch/numpy/python RNG states. It does not hold the
replay buffer (up to 2M transitions, GBs): a resumed run refills it, warm-up included. Every
entry is a tensor or a plain Python value, so ``torch.load(weights_only=True)`` reads it.

Files: ``last.pt`` (rewritten every interval; write to ``last.pt.tmp``, then ``os.replace``, so a
kill never leaves a torn file) and ``stage<k>.pt`` (the policy at the graduation of stage k).
"""

from __future__ import annotations

import os
import random
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensordict.nn import TensorDictSequential

from panama import pretrained
from panama.env import EnvConfig
from panama.models import ObservationShape, QNetConfig, build_qnet, make_qvalue_policy
from panama.utils.validate import require_int, require_number

FORMAT_VERSION = 1
LAST = "last.pt"


@dataclass
class CheckpointConfig:
    """When to write ``last.pt`` (whichever comes first); both 0 = only at stage ends and exit.

    Attributes:
        interval_agent_steps: agent-steps between two checkpoints.
        interval_minutes: wall-clock minutes between two checkpoints.
    """

    interval_agent_steps: int = 1_000_000
    interval_minutes: float = 10.0

    def __post_init__(self) -> None:
        require_int("checkpoint.interval_agent_steps", self.interval_agent_steps, 0)
        require_number("checkpoint.interval_minutes", self.interval_minutes, nonneg=True)


def rng_state() -> dict[str, Any]:
    """torch, numpy (legacy global) and python RNG states as tensors / plain values."""
    kind, keys, pos, has_gauss, cached = np.random.get_state()
    return {
        "torch": torch.get_rng_state(),
        "numpy": [kind, torch.from_numpy(keys.astype(np.int64)), pos, has_gauss, cached],
        "python": list(random.getstate()),
    }


def set_rng_state(state: dict[str, Any]) -> None:
    torch.set_rng_state(state["torch"])
    kind, keys, pos, has_gauss, cached = state["numpy"]
    np.random.set_state((kind, keys.numpy().astype(np.uint32), pos, has_gauss, cached))
    version, internal, gauss = state["python"]
    random.setstate((version, tuple(internal), gauss))


def save_atomic(payload: dict[str, Any], path: Path) -> Path:
    """``torch.save`` to ``path.tmp`` then ``os.replace``: readers see the old or the new file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    torch.save(payload, tmp)
    os.replace(tmp, path)
    return path


def find_checkpoint(path: str | Path) -> Path:
    """A checkpoint file, ``last.pt`` inside a run dir, or a shipped policy's name (``panama``)."""
    p = Path(path).expanduser()
    if p.is_file():
        return p
    if (p / LAST).is_file():
        return p / LAST
    if not p.exists() and pretrained.is_pretrained(str(path)):
        return pretrained.weights_path(str(path))
    shipped = ", ".join(pretrained.available()) or "none"
    raise FileNotFoundError(
        f"no checkpoint at {p} (expected a .pt file, a dir with {LAST}, or a shipped policy: "
        f"{shipped})"
    )


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    payload = torch.load(find_checkpoint(path), map_location="cpu", weights_only=True)
    if payload.get("format") != FORMAT_VERSION:
        raise ValueError(f"unsupported checkpoint format {payload.get('format')!r}")
    return payload


def observation_shape(env_cfg: EnvConfig) -> ObservationShape:
    """The observation sizes a network for ``env_cfg`` is built for (``panama.keys``)."""
    return env_cfg.observation_shape


def env_config_from_dict(data: dict[str, Any]) -> EnvConfig:
    """Inverse of ``dataclasses.asdict(EnvConfig)`` (EnvConfig coerces nested mappings)."""
    return EnvConfig(**data)


def load_policy(
    path: str | Path, device: torch.device | str = "cpu"
) -> tuple[TensorDictSequential, EnvConfig]:
    """Greedy policy and the env config it was trained on, from a checkpoint file or run dir.

    Returns:
        (policy, env_cfg): ``policy`` reads ``("agents", "observation", ...)`` of a PanamaEnv
        TensorDict and writes ``("agents", "action")`` (argmax Q, no exploration), for any
        number of agents; ``env_cfg`` is the config of the stage the checkpoint was taken in.

    Example:
        >>> policy, env_cfg = load_policy("outputs/2026-01-01/12-00-00")
        >>> env = PanamaEnv(env_cfg, batch_size=[8])
        >>> rollout = env.rollout(env_cfg.max_steps, policy)
    """
    payload = load_checkpoint(path)
    env_cfg = env_config_from_dict(payload["env_config"])
    qnet = build_qnet(QNetConfig(**payload["model_config"]), observation_shape(env_cfg))
    qnet.load_state_dict(payload["model"])
    policy = make_qvalue_policy(qnet, qnet_actions(payload)).to(device)
    return policy.eval(), env_cfg


def qnet_actions(payload: dict[str, Any]) -> int:
    return int(payload["model_config"].get("num_actions", 5))


def model_payload(model_cfg: QNetConfig, env_cfg: EnvConfig) -> dict[str, Any]:
    """The part of a checkpoint ``load_policy`` needs besides the weights."""
    return {
        "format": FORMAT_VERSION,
        "model_config": asdict(model_cfg),
        "env_config": asdict(env_cfg),
    }
