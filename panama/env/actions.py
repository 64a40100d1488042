"""How ("agents", "action") is written and read: int64 indices or one-hot vectors.

TorchRL MARL code often samples actions with ``OneHotCategorical``; the env accepts those with
``action_encoding="one_hot"`` and says what is wrong, naming the spec, when an action of the
other encoding arrives (instead of failing inside a reshape).
"""

from __future__ import annotations

import torch
from torchrl.data import Categorical, OneHot

NUM_ACTIONS = 5  # stay, up, down, left, right
ACTION_ENCODINGS = ("index", "one_hot")  # (*B, N) int64 indices or (*B, N, 5) one-hot


def check_encoding(encoding: str) -> str:
    """``encoding`` if it is one of ACTION_ENCODINGS, else a ValueError listing them."""
    if encoding not in ACTION_ENCODINGS:
        raise ValueError(f"action_encoding must be one of {ACTION_ENCODINGS}, got {encoding!r}")
    return encoding


def action_leaf_spec(encoding: str, lead: tuple[int, ...], device: torch.device | str
                     ) -> Categorical | OneHot:
    """The spec of ("agents", "action") for agents of shape ``lead`` = (*B, N)."""
    if encoding == "index":
        return Categorical(NUM_ACTIONS, shape=lead, dtype=torch.int64, device=device)
    return OneHot(NUM_ACTIONS, shape=(*lead, NUM_ACTIONS), device=device)


def action_indices(action: torch.Tensor, encoding: str, b: int, n: int,
                   batch_size: tuple[int, ...]) -> torch.Tensor:
    """(B, N) int64 indices from an action of ``encoding``; a ValueError naming the spec for any
    other shape (a one-hot action on the index spec, or the reverse). Any layout of B*N indices
    is read; one-hot needs a last dim of 5."""
    one_hot = encoding == "one_hot"
    if action.numel() != b * n * (NUM_ACTIONS if one_hot else 1) or (
            one_hot and action.shape[-1] != NUM_ACTIONS):
        raise ValueError(shape_error(tuple(action.shape), encoding, batch_size, n))
    if one_hot:
        action = (action if action.is_floating_point() else action.to(torch.uint8)).argmax(-1)
    action = action.reshape(b, n)
    return action if action.dtype == torch.int64 else action.to(torch.int64)


def shape_error(got: tuple[int, ...], encoding: str, batch_size: tuple[int, ...], n: int) -> str:
    """The message for an action of shape ``got`` that does not fit the spec."""
    lead = (*batch_size, n)
    if encoding == "index":
        spec, expected = "Categorical(5) (int64 indices)", lead
        hint = ("; one-hot actions (e.g. from a OneHotCategorical policy) need "
                "PanamaEnv(..., action_encoding='one_hot'), whose action spec is OneHot(5)"
                if got[-1:] == (NUM_ACTIONS,) else "")
    else:
        spec, expected = "OneHot(5)", (*lead, NUM_ACTIONS)
        hint = ("; index actions need the default action_encoding='index'"
                if len(got) == len(lead) else "")
    return (f"('agents', 'action') has shape {got}, but the action spec is {spec} of shape "
            f"{expected} (batch_size {batch_size}, {n} agents){hint}")


__all__ = ["ACTION_ENCODINGS", "NUM_ACTIONS", "action_indices", "action_leaf_spec",
           "check_encoding", "shape_error"]
