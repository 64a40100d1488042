"""Labelled states: a per-agent observation and the expert's action, stored compactly.

One label is one agent at one step of an expert episode: its (C, V, V) view, its (3 + 2k)
vector and the action the planner took. Channels 0-2 of the view are exact 0/1 flags and are
bit-packed; the others (normalized SINR, zero with the network off; the cost-to-go channel
where the env has it) are quantized to uint8; the vector is float16 (as in the replay buffer's compact encoding, ``panama.training.compact``).
A 15x15 view so costs 85 + 225 + 26 + 1 bytes, so ten million labels fit in 3.4 GB.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from tensordict import TensorDictBase

from panama import keys as K
from panama.training.compact import pack_bits, unpack_bits
from panama.training.transitions import MASK

_BINARY = 3  # channels 0-2 are 0/1 flags
_LEVELS = 255.0


@dataclass
class LabelledStates:
    """``len(self)`` labels in parallel arrays (numpy, so they save and concatenate cheaply).

    Attributes:
        bits: (M, bytes) uint8, channels 0-2 bit-packed (C-order over channel, row, col).
        sinr: (M, C - 3, V, V) uint8, channels 3.. quantized to 255 levels (the SINR channel,
            then the cost-to-go channel where there).
        vector: (M, D) float16.
        action: (M,) uint8, the expert's action.
        view: V, the side of the view.
    """

    bits: np.ndarray
    sinr: np.ndarray
    vector: np.ndarray
    action: np.ndarray
    view: int

    def __post_init__(self) -> None:
        if self.sinr.ndim == 3:  # files written before the cost-to-go channel: SINR alone
            self.sinr = self.sinr[:, None]
        m = len(self.action)
        if not (len(self.bits) == len(self.sinr) == len(self.vector) == m):
            raise ValueError("labelled states: bits, sinr, vector and action differ in length")

    def __len__(self) -> int:
        return len(self.action)

    @classmethod
    def empty(cls, view: int, vector_dim: int) -> LabelledStates:
        nbytes = (_BINARY * view * view + 7) // 8
        return cls(np.zeros((0, nbytes), np.uint8), np.zeros((0, 1, view, view), np.uint8),
                   np.zeros((0, vector_dim), np.float16), np.zeros(0, np.uint8), view)

    @classmethod
    def from_rollout(cls, rollout: TensorDictBase) -> LabelledStates:
        """Every agent at every existing step (``"mask"``) of an ``expert_rollouts`` result."""
        mask = rollout.get(MASK)  # (E, T) bool
        spatial = rollout.get(K.SPATIAL)[mask]  # (S, N, C, V, V)
        vector = rollout.get(K.VECTOR)[mask]  # (S, N, D)
        action = rollout.get(K.ACTION)[mask]  # (S, N)
        c, v = spatial.shape[-3], spatial.shape[-1]
        spatial = spatial.reshape(-1, c, v, v)
        flags = spatial[:, :_BINARY].reshape(len(spatial), -1)
        if not bool(((flags == 0) | (flags == 1)).all()):
            raise ValueError("labelled states: channels 0-2 of the view must be 0/1 flags")
        sinr = (spatial[:, _BINARY:].clamp(0.0, 1.0) * _LEVELS).round().to(torch.uint8)
        return cls(pack_bits(flags).numpy(), sinr.numpy(),
                   vector.reshape(len(spatial), -1).to(torch.float16).numpy(),
                   action.reshape(-1).to(torch.uint8).numpy(), v)

    @staticmethod
    def concat(parts: list[LabelledStates]) -> LabelledStates:
        if not parts:
            raise ValueError("labelled states: nothing to concatenate")
        views = {p.view for p in parts}
        if len(views) != 1:
            raise ValueError(f"labelled states of different views {sorted(views)}")
        return LabelledStates(*(np.concatenate([getattr(p, f) for p in parts])
                                for f in ("bits", "sinr", "vector", "action")), parts[0].view)

    def take(self, index: np.ndarray) -> LabelledStates:
        return LabelledStates(self.bits[index], self.sinr[index], self.vector[index],
                              self.action[index], self.view)

    def decode(self, index: np.ndarray) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(spatial (M, C, V, V) float32, vector (M, D) float32, action (M,) int64) of ``index``."""
        v = self.view
        flags = unpack_bits(torch.from_numpy(self.bits[index]), _BINARY * v * v)
        sinr = torch.from_numpy(self.sinr[index]).to(torch.float32) / _LEVELS
        spatial = torch.cat([flags.reshape(-1, _BINARY, v, v), sinr], 1)
        vector = torch.from_numpy(self.vector[index]).to(torch.float32)
        return spatial, vector, torch.from_numpy(self.action[index]).to(torch.int64)

    def save(self, path: Path) -> None:
        """Write atomically (a temporary file renamed over ``path``): a kill leaves no half."""
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez(tmp, bits=self.bits, sinr=self.sinr, vector=self.vector, action=self.action,
                 view=np.int64(self.view))
        os.replace(tmp, path)

    @classmethod
    def load(cls, path: Path) -> LabelledStates:
        try:
            with np.load(path) as z:
                return cls(z["bits"], z["sinr"], z["vector"], z["action"], int(z["view"]))
        except (OSError, KeyError, ValueError) as exc:
            raise ValueError(f"{path}: not a labelled-states file ({exc})") from exc


__all__ = ["LabelledStates"]
