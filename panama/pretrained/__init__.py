"""Trained PANAMA policies shipped inside the package, found by name.

Each policy is two files in this folder: ``<name>.pt`` (network weights plus the model and env
config ``panama.training.load_policy`` needs, no optimizer or replay state) and ``<name>.json``
(how it was made: the resolved training config, the git revision and per-stage graduation
results). Anything that takes a checkpoint path also takes one of these names::

    from panama.training import load_policy
    policy, env_cfg = load_policy("panama")
    python -m panama.evaluate policies=[panama,lacam]

This module reads only the file system and imports nothing of ``panama``, so the registry can
be asked what exists without importing torch, and the training's checkpoint loader can resolve
a name through it. New files are written by ``python -m panama.training.ship``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

PRETRAINED_DIR = Path(__file__).resolve().parent
WEIGHTS_SUFFIX = ".pt"
CARD_SUFFIX = ".json"


def available(folder: Path = PRETRAINED_DIR) -> list[str]:
    """Names of the shipped policies (files ``<name>.pt`` with a ``<name>.json`` beside them)."""
    return sorted(
        p.stem for p in folder.glob(f"*{WEIGHTS_SUFFIX}") if p.with_suffix(CARD_SUFFIX).is_file()
    )


def is_pretrained(name: str, folder: Path = PRETRAINED_DIR) -> bool:
    """Whether ``name`` is a shipped policy (a bare name, not a path)."""
    return "/" not in name and name in available(folder)


def weights_path(name: str, folder: Path = PRETRAINED_DIR) -> Path:
    """The ``.pt`` file of a shipped policy; KeyError naming the known policies otherwise."""
    if not is_pretrained(name, folder):
        known = ", ".join(available(folder)) or "none"
        raise KeyError(f"no shipped policy {name!r}; shipped: {known}")
    return folder / f"{name}{WEIGHTS_SUFFIX}"


def card(name: str, folder: Path = PRETRAINED_DIR) -> dict[str, Any]:
    """The policy's record: ``config``, ``git_revision``, ``stages`` (one dict per stage)."""
    path = weights_path(name, folder).with_suffix(CARD_SUFFIX)
    return json.loads(path.read_text())


__all__ = ["PRETRAINED_DIR", "available", "card", "is_pretrained", "weights_path"]
