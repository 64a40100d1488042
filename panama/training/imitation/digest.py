"""A digest of a module's weights: what names a label file made with a policy in the loop.

Its own module so the label pipeline and the policy experts can both use it without importing
each other.
"""

from __future__ import annotations

import hashlib

import torch


def weights_digest(module: torch.nn.Module | None) -> str:
    if module is None:
        return "none"
    h = hashlib.sha256()
    for name, value in sorted(module.state_dict().items()):
        h.update(name.encode())
        h.update(value.detach().cpu().contiguous().numpy().tobytes())
    return h.hexdigest()[:16]


__all__ = ["weights_digest"]
