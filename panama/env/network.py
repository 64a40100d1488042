"""The env's side of the D-Net boundary: per-cell link tables of each pool map.

The env only uses :class:`panama.wireless.interface.NetworkView`: its exposed (normalized SINR)
map feeds observation channel 3 and the network reward, and ``measure`` over all cells, called
once per pool map, gives the per-cell SINR dB / rate / blackout tables that per-step metrics
gather from (the map is static, so this equals calling ``measure`` on the agents each step).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np
import torch

from panama.env.types import LinkValues
from panama.maps import GridMap
from panama.utils.cache import LRUCache, one_entry

if TYPE_CHECKING:  # panama.wireless is imported only when the network is on
    from panama.wireless.interface import NetworkView

NetworkBuilder = Callable[[GridMap, int], "NetworkView"]

# link tables of the 64 most recently used (map, builder key, seed)
_CACHE: LRUCache[tuple[str, str, int], tuple[torch.Tensor, ...]] = LRUCache(64, sizeof=one_entry)


class LinkTables(LinkValues):
    """The link quantities of every cell of every pool map (the fields of
    :class:`~panama.env.types.LinkValues`): exposed (P, H, W) float32 in [0, 1]; sinr_db,
    rate_bps (P, H*W) float32; blackout (P, H*W) bool. All on the env's device."""

    __slots__ = ()


def default_builder(wireless: Any | None) -> NetworkBuilder:
    """``panama.wireless.build_network`` with ``wireless`` (or the default WirelessConfig)."""
    from panama.wireless import GridNetworkBuilder, WirelessConfig  # lazy: network on only

    return GridNetworkBuilder(WirelessConfig() if wireless is None else wireless)


def _tables_for(grid: GridMap, view: NetworkView) -> tuple[torch.Tensor, ...]:
    h, w = grid.shape
    exposed = np.asarray(view.exposed_map(), dtype=np.float32)
    if exposed.shape != (h, w):
        raise ValueError(f"NetworkView.exposed_map() has shape {exposed.shape}, map is {(h, w)}")
    rows, cols = np.divmod(np.arange(h * w), w)
    cells = torch.as_tensor(np.stack([rows, cols], -1), dtype=torch.int64)  # (H*W, 2)
    rep = view.measure(cells)
    return (torch.from_numpy(np.clip(exposed, 0.0, 1.0) * grid.free),
            rep.sinr_db.reshape(-1).to(torch.float32).cpu(),
            rep.rate_bps.reshape(-1).to(torch.float32).cpu(),
            rep.blackout.reshape(-1).to(torch.bool).cpu())


def _build_tables(grid: GridMap, builder: NetworkBuilder, seed: int) -> tuple[torch.Tensor, ...]:
    return _tables_for(grid, builder(grid, seed))


def link_tables(pool: list[GridMap], seed: int, builder: NetworkBuilder,
                device: torch.device | str) -> LinkTables:
    """Build (or fetch from a small process cache) the link tables of every pool map.

    Pool map i gets the network seed ``SeedSequence([seed, i])``; builders with a ``cache_key``
    attribute (the default one) are cached by (map hash, key, seed).
    """
    seeds = [int(np.random.SeedSequence([seed, i]).generate_state(1)[0]) for i in range(len(pool))]
    key_of = getattr(builder, "cache_key", None)
    per_map = []
    for grid, s in zip(pool, seeds, strict=True):
        make = partial(_build_tables, grid, builder, s)
        per_map.append(make() if key_of is None
                       else _CACHE.get_or_create((grid.content_hash, key_of, s), make))
    stacked = [torch.stack(parts).to(device) for parts in zip(*per_map, strict=True)]
    return LinkTables(*stacked)


def link_values(links: LinkTables | None, map_id: torch.Tensor,
                cell: torch.Tensor) -> LinkValues | None:
    """The link tables read at the agents' cells, or None without tables (network off).
    map_id (B,), cell (B, N) int64."""
    if links is None:
        return None
    cells = links.exposed.shape[1] * links.exposed.shape[2]
    flat = map_id.unsqueeze(-1) * cells + cell  # (B, N)
    index = flat.view(-1)

    def at(table: torch.Tensor) -> torch.Tensor:  # (P, ...) -> (B, N)
        return torch.index_select(table.view(-1), 0, index).view(flat.shape)

    return LinkValues._make(map(at, links))  # field by field: the two share their fields


__all__ = ["LinkTables", "NetworkBuilder", "default_builder", "link_tables", "link_values"]
