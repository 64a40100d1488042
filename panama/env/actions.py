"""How ("agents", "action") is written and read: int64 indices or one-hot vectors.

TorchRL MARL code often samples actions with ``OneHotCategorical``; the env accepts those with
``action_encoding="one_hot"`` and says what is wrong, naming the spec, when an action of the
other encoding arrives (instead of failing inside a reshape).

Every action is checked here, where it enters the env, before any backend reads it: an index
outside 0..4 would otherwise pick a row of another cell (or map) in the move table, moving the
agent anywhere, or read outside the table in the compiled kernel (a segmentation fault). The
Gymnasium and PettingZoo adapters turn their inputs into tensors with :func:`index_actions`,
which refuses values no int64 holds, and then step through the same check.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import torch
from torchrl.data import Categorical, OneHot

NUM_ACTIONS = 5  # stay, up, down, left, right
ACTION_ENCODINGS = ("index", "one_hot")  # (*B, N) int64 indices or (*B, N, 5) one-hot
INDEX_SPEC = "Categorical(5): 0 stay, 1 up, 2 down, 3 left, 4 right"
_SHOWN = 6  # offending agents listed in a message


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
        action = action.reshape(b, n, NUM_ACTIONS)
        check_one_hot(action, batch_size)
        return (action if action.is_floating_point() else action.to(torch.uint8)).argmax(-1)
    action = action.reshape(b, n)
    if action.is_floating_point() or action.is_complex():
        if not bool((action == action.trunc()).all()):  # NaN, inf and 1.5 are no index
            raise ValueError(range_error(action, ~(action == action.trunc()), batch_size))
        action = action.real if action.is_complex() else action
    elif action.dtype == torch.bool:
        action = action.to(torch.int64)
    lo, hi = torch.aminmax(action)  # one reduction; no backend runs before this check
    if lo.item() < 0 or hi.item() >= NUM_ACTIONS:
        raise ValueError(range_error(action, (action < 0) | (action >= NUM_ACTIONS), batch_size))
    return action if action.dtype == torch.int64 else action.to(torch.int64)


def check_one_hot(action: torch.Tensor, batch_size: tuple[int, ...]) -> None:
    """A ValueError naming the agents whose (B, N, 5) ``action`` is not one-hot (exactly one 1,
    the rest 0): argmax would silently pick an action for an all-zero or a two-hot row."""
    ones = (action == 1).sum(-1)
    zeros = (action == 0).sum(-1)
    bad = (ones != 1) | (zeros != NUM_ACTIONS - 1)  # (B, N)
    if bool(bad.any()):
        raise ValueError(_listing(
            "is not one-hot (exactly one 1 and four 0 per agent)", "OneHot(5)",
            bad, lambda b, i: action[b, i].tolist(), batch_size))


def range_error(action: torch.Tensor, bad: torch.Tensor, batch_size: tuple[int, ...]) -> str:
    """The message for (B, N) index actions whose ``bad`` (B, N) entries are not 0..4."""
    return _listing("is outside the action spec", INDEX_SPEC, bad,
                    lambda b, i: _scalar(action[b, i].item()), batch_size)


def _scalar(value: Any) -> Any:
    return int(value) if isinstance(value, float) and value.is_integer() else value


def _listing(problem: str, spec: str, bad: torch.Tensor, value: Any,
             batch_size: tuple[int, ...]) -> str:
    """``('agents', 'action') <problem> (<spec>): agent_i [in env e] = v, ...``."""
    where = bad.nonzero().tolist()
    parts = []
    for b, i in where[:_SHOWN]:
        env = "" if not batch_size else f" in env {_env_index(b, batch_size)}"
        parts.append(f"agent_{i}{env} = {value(b, i)}")
    more = f" and {len(where) - _SHOWN} more" if len(where) > _SHOWN else ""
    return f"('agents', 'action') {problem} ({spec}): {', '.join(parts)}{more}"


def _env_index(flat: int, batch_size: tuple[int, ...]) -> int | tuple[int, ...]:
    if len(batch_size) == 1:
        return flat
    return tuple(int(x) for x in np.unravel_index(flat, batch_size))


def index_actions(values: Any, names: Sequence[str], device: torch.device | str = "cpu"
                  ) -> torch.Tensor:
    """(N,) int64 actions from what an adapter's caller passed (a sequence, a numpy array,
    one value per agent in ``names`` order); a ValueError naming the agents for a value that
    is not an integer action 0..4. Values no int64 holds (10**20) are refused here, before a
    conversion would overflow or wrap them."""
    if isinstance(values, torch.Tensor):
        values = values.detach().cpu().numpy()
    if isinstance(values, list | tuple):  # one element each, which may be 0-d arrays/tensors
        arr = np.empty(len(values), dtype=object)
        arr[:] = [_unwrap(v) for v in values]
    else:
        arr = np.asarray(values, dtype=object).reshape(-1)
    if arr.size != len(names):
        raise ValueError(f"expected {len(names)} actions (one per agent: {', '.join(names)}), "
                         f"got {arr.size}")
    bad = [(k, v) for k, v in enumerate(arr.tolist()) if not _is_action(v)]
    if bad:
        shown = ", ".join(f"{names[k]} = {v!r}" for k, v in bad[:_SHOWN])
        more = f" and {len(bad) - _SHOWN} more" if len(bad) > _SHOWN else ""
        raise ValueError(f"action is outside the action space ({INDEX_SPEC}): {shown}{more}")
    return torch.tensor([int(v) for v in arr.tolist()], dtype=torch.int64, device=device)


def _unwrap(value: Any) -> Any:
    """A 0-d numpy array or tensor (what ``q.argmax()`` returns) as its Python scalar."""
    if isinstance(value, torch.Tensor | np.ndarray) and value.ndim == 0:
        return value.item()
    return value


def _is_action(value: Any) -> bool:
    """An integer 0..4 (bool, int, numpy integer, or a float / numpy float that is one)."""
    if isinstance(value, bool | np.bool_):
        return True
    if isinstance(value, int | np.integer):
        return 0 <= int(value) < NUM_ACTIONS
    if isinstance(value, float | np.floating):
        return bool(np.isfinite(value)) and float(value).is_integer() and (
            0 <= float(value) < NUM_ACTIONS)
    return False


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


__all__ = ["ACTION_ENCODINGS", "INDEX_SPEC", "NUM_ACTIONS", "action_indices",
           "action_leaf_spec", "check_encoding", "check_one_hot", "index_actions", "range_error",
           "shape_error"]
