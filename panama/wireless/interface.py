"""The data-exposure boundary between D-Net and the rest of the system (see docs/wireless.md).

Robots and the learner see the network only through a :class:`NetworkView`: a normalized SINR
map and per-position link reports. Raw powers, sites and sectors stay inside D-Net, so another
twin (measured SINR from a file, a coarser exposure) can be plugged in without touching the env.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
import torch


@dataclass(frozen=True)
class LinkReport:
    """What D-Net reports about a set of positions.

    Attributes:
        sinr_db: (...,) float32 SINR of the serving sector.
        rate_bps: (...,) float32 achievable downlink rate.
        blackout: (...,) bool, SINR below the blackout threshold kappa.
    """

    sinr_db: torch.Tensor
    rate_bps: torch.Tensor
    blackout: torch.Tensor


@runtime_checkable
class NetworkView(Protocol):
    """The only view of D-Net that the env, observers and learners may use."""

    def exposed_map(self) -> np.ndarray:
        """(H, W) float32 normalized SINR in [0, 1], zero on obstacles."""
        ...

    def measure(self, pos: torch.Tensor) -> LinkReport:
        """Link report at (..., 2) int64 (row, col) positions, on ``pos.device``."""
        ...


class NullNetwork:
    """The network switched off: an all-zero map and empty link reports of the same shapes."""

    def __init__(self, shape: tuple[int, int]) -> None:
        self._map = np.zeros(shape, dtype=np.float32)
        self._map.setflags(write=False)

    def exposed_map(self) -> np.ndarray:
        return self._map

    def measure(self, pos: torch.Tensor) -> LinkReport:
        shape = pos.shape[:-1]
        zeros = torch.zeros(shape, dtype=torch.float32, device=pos.device)
        return LinkReport(
            zeros, zeros.clone(), torch.zeros(shape, dtype=torch.bool, device=pos.device)
        )
