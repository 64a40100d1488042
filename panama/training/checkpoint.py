"""Checkpoints: atomic ``.pt`` files in the run dir, resuming, and ``load_policy`` for evaluation.

A checkpoint holds everything a run needs to continue: network and target network (the loss
module's state), optimizer, epsilon (an EGreedyModule buffer) and the beta schedule, the
counters and the curriculum stage, and the torch/numpy/python RNG states. It does not hold the
replay buffer (up to 2M transitions, GBs): a resumed run refills it, warm-up included. Every
entry is a tensor or a plain Python value, so ``torch.load(weights_only=True)`` reads it.

Files: ``last.pt`` (rewritten every interval; write to ``last.pt.tmp``, then ``os.replace``, so a
kill never leaves a torn file) and ``stage<k>.pt`` (the policy at the graduation of stage k).

Every file carries ``format_marker = "panama-checkpoint"`` and ``format`` (the version, 1), and
:func:`load_checkpoint` checks both, so a foreign, truncated or newer file gets a
:class:`CheckpointError` that names the file instead of a ``KeyError`` from deep inside.
Files written before the marker existed (``format == 1`` alone) still load.
"""

from __future__ import annotations

import contextlib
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
from panama.keys import SINR_CHANNEL
from panama.models import ObservationShape, QNetConfig, build_qnet, make_qvalue_policy
from panama.utils.validate import require_int, require_number

FORMAT_VERSION = 1
FORMAT_MARKER_KEY = "format_marker"
FORMAT_MARKER = "panama-checkpoint"
LAST = "last.pt"
# what load_policy reads; a run's checkpoint has the training state besides
POLICY_KEYS = ("model_config", "env_config", "model")


class CheckpointError(ValueError):
    """A file that is not a checkpoint this version of panama can read; names the file."""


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


class CheckpointWriteError(OSError):
    """A checkpoint could not be written (disk full, run dir not writable); names the file."""


def save_atomic(payload: dict[str, Any], path: Path) -> Path:
    """``torch.save`` to ``path.tmp`` then ``os.replace``: readers see the old or the new file.

    Raises:
        CheckpointWriteError: the write failed; it names ``path`` and the cause (torch reports a
            full disk as ``[enforce fail at inline_container.cc...]``, with no path), the
            ``.tmp`` is removed and an earlier file at ``path`` is left as it was.
    """
    tmp = path.with_name(path.name + ".tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        torch.save(payload, tmp)
        os.replace(tmp, path)
    except Exception as exc:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)
        kept = " (the previous file there is unchanged)" if path.is_file() else ""
        raise CheckpointWriteError(
            f"cannot write checkpoint {path}{kept}: {_first_line(exc)} (is the disk full, or "
            f"the directory {path.parent} not writable?)"
        ) from exc
    return path


def find_checkpoint(path: str | Path) -> Path:
    """A checkpoint file, ``last.pt`` inside a run dir, or a shipped policy's name (``panama``)."""
    p = Path(path).expanduser()
    if p.is_file():
        return p
    if (p / LAST).is_file():
        return p / LAST
    if pretrained.is_pretrained(str(path)):  # a bare name, even if a folder of that name exists
        return pretrained.weights_path(str(path))
    shipped = ", ".join(pretrained.available()) or "none"
    raise FileNotFoundError(
        f"no checkpoint at {p} (expected a .pt file, a dir with {LAST}, or a shipped policy: "
        f"{shipped})"
    )


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else ''}"


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    """The payload of a checkpoint (file, run dir or shipped policy name), format checked.

    Raises:
        FileNotFoundError: nothing at ``path``.
        CheckpointError: unreadable (truncated, not a torch file), not a panama checkpoint,
            or a format this version does not read; the message names the file.
    """
    file = find_checkpoint(path)
    try:
        payload = torch.load(file, map_location="cpu", weights_only=True)
    except Exception as exc:  # a torn zip, a foreign pickle, not a torch file at all
        raise CheckpointError(
            f"{file}: not a readable checkpoint (truncated or not a torch file? "
            f"{_first_line(exc)})"
        ) from exc
    check_format(payload, file)
    check_finite(payload, file)
    return payload


WEIGHT_KEYS = ("model", "target")  # the networks' state dicts in a checkpoint
_NAMED = 4  # tensors listed in the message


def check_finite(payload: dict[str, Any], file: Path | str) -> None:
    """Raise CheckpointError naming every network tensor with NaN or infinite values.

    A diverged run writes such weights like any others; loaded, they give a policy whose
    Q-values are all NaN (argmax picks action 0, every agent stays: 0 % success, no error).
    """
    bad = []
    for key in WEIGHT_KEYS:
        for name, t in (payload.get(key) or {}).items():
            if isinstance(t, torch.Tensor) and t.is_floating_point():
                count = int((~torch.isfinite(t)).sum())
                if count:
                    bad.append(f"{key}.{name} ({count} of {t.numel()} values)")
    if bad:
        more = f" and {len(bad) - _NAMED} more" if len(bad) > _NAMED else ""
        raise CheckpointError(
            f"{file}: non-finite weights (NaN or inf) in {', '.join(bad[:_NAMED])}{more}: the "
            "run that wrote it diverged; load an earlier checkpoint (stage<k>.pt, or a copy "
            "of last.pt from before)"
        )


def check_format(payload: Any, file: Path | str) -> None:
    """Raise CheckpointError unless ``payload`` is a panama checkpoint of a readable format."""
    if not isinstance(payload, dict):
        raise CheckpointError(f"{file}: not a panama checkpoint (it holds a {type(payload)})")
    marker, version = payload.get(FORMAT_MARKER_KEY), payload.get("format")
    if marker is None and version != 1:  # files from before the marker: format 1 only
        shown = ", ".join(sorted(map(str, payload))[:8])
        raise CheckpointError(
            f"{file}: not a panama checkpoint (no {FORMAT_MARKER_KEY!r} and no format 1; it "
            f"holds {shown or 'nothing'})"
        )
    if marker is not None and marker != FORMAT_MARKER:
        raise CheckpointError(f"{file}: not a panama checkpoint (marker {marker!r})")
    if version != FORMAT_VERSION:
        newer = isinstance(version, int) and version > FORMAT_VERSION
        raise CheckpointError(
            f"{file}: checkpoint format {version!r} "
            + ("is newer than this panama reads" if newer else "is not one panama reads")
            + f" (format {FORMAT_VERSION})"
        )
    missing = [k for k in POLICY_KEYS if k not in payload]
    if missing:
        raise CheckpointError(f"{file}: checkpoint without {missing} (cut short while written?)")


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
    qnet, env_cfg = qnet_from_payload(payload, path)
    policy = make_qvalue_policy(qnet, qnet_actions(payload)).to(device)
    return policy.eval(), env_cfg


def load_qnet(path: str | Path) -> tuple[torch.nn.Module, EnvConfig]:
    """The plain Q-network (eval mode, CPU) and its env config, for export and benchmarks."""
    return qnet_from_payload(load_checkpoint(path), path)


def qnet_from_payload(payload: dict[str, Any], path: str | Path) -> tuple[torch.nn.Module, EnvConfig]:
    """Build the checkpoint's network and load its weights; CheckpointError naming ``path``."""
    try:
        env_cfg = env_config_from_dict(payload["env_config"])
        qnet = build_qnet(QNetConfig(**payload["model_config"]), observation_shape(env_cfg))
        qnet.load_state_dict(payload["model"])
    except (TypeError, ValueError, KeyError, RuntimeError) as exc:
        raise CheckpointError(
            f"{find_checkpoint(path)}: the weights do not fit the model and env config the "
            f"checkpoint names ({_first_line(exc)})"
        ) from exc
    return qnet.eval(), env_cfg


def initial_weights(
    source: str, model_cfg: QNetConfig, obs: ObservationShape, network: bool = False
) -> dict[str, torch.Tensor]:
    """The Q-network weights ``init_from=source`` starts a run with (a shipped name, a file or
    a run dir), checked against the run's model and observation shape.

    A source trained with the network off never saw its SINR channel (all zeros), so the first
    convolution's weights on it are still their random initialisation; for a run with the
    network on (``network``) they start at zero, and the run starts from the source's own
    behaviour instead of from random features of the SINR map.

    Raises:
        CheckpointError: the source's network is another model or sees other observations;
            the message names the source and every differing key.
    """
    payload = load_checkpoint(source)
    saved, wanted = dict(payload.get("model_config", {})), asdict(model_cfg)
    differ = [f"model.{k}: {saved.get(k)!r} there, {wanted.get(k)!r} here"
              for k in sorted(set(saved) | set(wanted)) if saved.get(k) != wanted.get(k)]
    if differ:
        raise CheckpointError(f"init_from={source} ({find_checkpoint(source)}) is another "
                              f"model: {'; '.join(differ)}")
    qnet, env_cfg = qnet_from_payload(payload, source)
    if observation_shape(env_cfg) != obs:
        raise CheckpointError(f"init_from={source}: its network sees observations "
                              f"{observation_shape(env_cfg)}, this run's are {obs}")
    weights = qnet.state_dict()
    if network and not env_cfg.network:
        first = next(k for k, v in weights.items() if v.dim() == 4)  # the first convolution
        weights[first][:, SINR_CHANNEL] = 0.0
    return weights


def qnet_actions(payload: dict[str, Any]) -> int:
    return int(payload["model_config"].get("num_actions", 5))


def model_payload(model_cfg: QNetConfig, env_cfg: EnvConfig) -> dict[str, Any]:
    """The part of a checkpoint ``load_policy`` needs besides the weights."""
    return {
        FORMAT_MARKER_KEY: FORMAT_MARKER,
        "format": FORMAT_VERSION,
        "model_config": asdict(model_cfg),
        "env_config": asdict(env_cfg),
    }
