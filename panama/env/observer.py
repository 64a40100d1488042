"""Per-agent observations (see docs/env.md): a (4, V, V) field of view (5 with the cost-to-go
channel) and a (3 + 2k) vector (sizes from ``panama.keys.observation_shape``).

Layers live padded by r (off-map cells are obstacles) in one flat float32 buffer:
  static (P, 2, Hp, Wp), one per pool map: obstacles (1 off the map), normalized SINR on free
  cells; dynamic (B, 2, Hp, Wp), one per env: agents, and intentions stored as minus the minimum
  priority rank of the agents whose communicated path covers the cell (-N where none).
Dynamic channels are patched in place each step (O(N·m) writes). Every agent's window is one
``index_select`` of 4·V rows of V contiguous floats (an overlapping-rows view of the buffer) into
the output, then channel 2 gets the observer's rank test in place. Sharing the static channels
per map keeps the working set small (a 161x63 warehouse plane is 54 KB).

Intentions: agent i sees a cell of agent j's next m planned cells iff j has a higher priority
(smaller rank) and is within Chebyshev range R. When r + m <= R (the default, 7 + 5 <= 14), every
agent whose path reaches i's window is within R, so "minimum rank < rank_i" is exact; otherwise
the pairwise rule is evaluated directly (O(N²·m), for small N).

The cost-to-go channel (``EnvConfig.cost_to_go``) is per agent, not per map or env: each
window cell is read from the agent's own distance table (one gather of V*V entries per agent)
and the four shared channels are copied beside it.

Output buffers are recycled once nobody else references them (see :class:`BufferRing`): a fresh
multi-megabyte tensor per step costs more in page faults than the gather itself.
"""

from __future__ import annotations

import sys

import torch
from torchrl.data import Bounded, Composite

from panama import keys
from panama.env.conflicts import visible_pairs


def take(table: torch.Tensor, index: torch.Tensor) -> torch.Tensor:
    """``table[index]`` for a 1-D table (index_select is several times faster on CPU)."""
    return torch.index_select(table, 0, index.reshape(-1)).view(index.shape)


class BufferRing:
    """A few reusable output tensors; one is handed out again only when no one else holds it.

    "No one else" = the tensor object is referenced only by the ring and its storage by no other
    tensor, view or numpy array, and it is not in shared memory. A rollout that keeps every
    step's TensorDict therefore gets fresh tensors; a collector that copies and drops them gets
    the same few buffers back, without the kernel zeroing new pages every step.

    Args:
        size: buffers kept (older ones are forgotten, not reused).
        enabled: False allocates a fresh tensor every time.
    """

    def __init__(self, size: int = 4, enabled: bool = True) -> None:
        self.size, self.enabled = size, enabled
        self._bufs: list[torch.Tensor] = []

    @staticmethod
    def _free(buf: torch.Tensor) -> bool:
        # refs: the ring's list slot, the argument, getrefcount's argument; storage: buf and the
        # temporary from untyped_storage()
        return (sys.getrefcount(buf) <= 3 and not buf.is_shared()
                and torch._C._storage_Use_Count(buf.untyped_storage()._cdata) <= 2)

    def take(self, shape: tuple[int, ...], dtype: torch.dtype,
             device: torch.device) -> torch.Tensor:
        """An uninitialized tensor of ``shape`` that nobody else references."""
        if self.enabled:
            for i in range(len(self._bufs)):
                if (self._bufs[i].shape == shape and self._bufs[i].dtype == dtype
                        and self._free(self._bufs[i])):
                    return self._bufs[i]
        buf = torch.empty(shape, dtype=dtype, device=device)
        if self.enabled:
            self._bufs.append(buf)
            if len(self._bufs) > self.size:
                self._bufs.pop(0)
        return buf


class Observer:
    """Builds observations for B envs of one map size; owns the observation spec.

    Args:
        num_agents: N.
        height, width: map size (H, W).
        fov_radius: r (V = 2r + 1).
        waypoints: k planned cells in the vector.
        comm_steps: m broadcast cells per agent.
        comm_range: Chebyshev range R of intentions.
        device: where the layers live.
    """

    channels = keys.SPATIAL_CHANNELS  # the gathered ones (cost-to-go comes on top)

    def __init__(self, num_agents: int, height: int, width: int, fov_radius: int, waypoints: int,
                 comm_steps: int, comm_range: int, device: torch.device | str = "cpu",
                 reuse_buffers: bool = True, cost_to_go: bool = False) -> None:
        self.n, self.h, self.w, self.r = num_agents, height, width, fov_radius
        self.k, self.m, self.comm_range = waypoints, comm_steps, comm_range
        self.cost_to_go = bool(cost_to_go)
        self.shape = keys.observation_shape(fov_radius, waypoints, cost_to_go)
        self.v = self.shape.view_size
        self.hp, self.wp = height + 2 * fov_radius, width + 2 * fov_radius
        self.plane = self.hp * self.wp
        self.device = torch.device(device)
        self.exact_by_rank = fov_radius + comm_steps <= comm_range
        self.scale = 1.0 / max(height, width)
        rows = torch.arange(height * width, device=self.device) // width
        cols = torch.arange(height * width, device=self.device) % width
        # padded flat index (within one channel) of each map cell: (H*W,) int64
        self.pad_index = (rows + fov_radius) * self.wp + cols + fov_radius
        # window top-left in a padded plane, per cell: (H*W,) int64
        self.window_index = rows * self.wp + cols
        # row / max(H, W) and col / max(H, W) per cell: (H*W,) float32, for the vector features
        self.scaled_row = rows.to(torch.float32) * self.scale
        self.scaled_col = cols.to(torch.float32) * self.scale
        self.dy_offsets = torch.arange(self.v, device=self.device) * self.wp  # (V,)
        self.static = torch.zeros(0, 2, self.hp, self.wp, device=self.device)
        self.dynamic = torch.zeros(0, 2, self.hp, self.wp, device=self.device)
        self._buffer = torch.zeros(0, device=self.device)
        self._ring = BufferRing(enabled=reuse_buffers)
        self._out_ring = BufferRing(enabled=reuse_buffers)  # the cost-to-go observations
        off = torch.arange(-fov_radius, fov_radius + 1, device=self.device)
        self.window_dy = off.repeat_interleave(self.v)  # (V*V,) row offset of each window cell
        self.window_dx = off.repeat(self.v)  # (V*V,) column offset
        self._index = torch.zeros(0, dtype=torch.int64, device=self.device)
        self._env_rows = torch.zeros(0, self.channels * self.v, dtype=torch.int64,
                                     device=self.device)
        self._window_index = self.window_index
        self.chunk = 4096  # agents per gather + rank-test chunk (bounds the chunk's working set)

    # ----------------------------------------------------------------------------------- spec
    def spec(self, batch_shape: torch.Size) -> Composite:
        """The ("agents", "observation") Composite for ``batch_shape`` (*B)."""
        lead = (*batch_shape, self.n)
        spatial = Bounded(0.0, 1.0, shape=(*lead, *self.shape.spatial), dtype=torch.float32,
                          device=self.device)
        vector = Bounded(-1.0, 1.0, shape=(*lead, self.shape.vector), dtype=torch.float32,
                         device=self.device)
        return Composite({keys.leaf(keys.SPATIAL): spatial, keys.leaf(keys.VECTOR): vector},
                         shape=lead, device=self.device)

    # --------------------------------------------------------------------------------- layers
    def allocate(self, batch: int, static: torch.Tensor) -> None:
        """(Re)allocate layers for ``batch`` envs over the pool's ``static`` (P, 2, Hp, Wp)
        layers (from :meth:`static_layers`); every env shows pool map 0 until loaded."""
        p = static.shape[0]
        self._buffer = torch.empty((p + batch) * 2 * self.plane, device=self.device)
        self.static = self._buffer[: p * 2 * self.plane].view(p, 2, self.hp, self.wp)
        self.dynamic = self._buffer[p * 2 * self.plane :].view(batch, 2, self.hp, self.wp)
        self.static.copy_(static)
        # every run of V floats of the buffer as a row (overlapping): one window row = one index
        self._rows_view = self._buffer.as_strided((self._buffer.numel() - self.v + 1, self.v),
                                                  (1, 1))
        self.dynamic[:, 0] = 0.0
        self.dynamic[:, 1] = -float(self.n)
        # int32 gather indices halve the index traffic (the buffer is far below 2^31 floats)
        self._idx_dtype = torch.int32 if self._buffer.numel() < 2**31 else torch.int64
        self._index = torch.empty(batch, self.n, self.channels * self.v, dtype=self._idx_dtype,
                                  device=self.device)
        self._env_rows = torch.empty(batch, self.channels * self.v, dtype=self._idx_dtype,
                                     device=self.device)
        self._window_index = self.window_index.to(self._idx_dtype)
        self._set_rows(torch.arange(batch, device=self.device),
                       torch.zeros(batch, dtype=torch.int64, device=self.device))

    def _set_rows(self, rows: torch.Tensor, map_ids: torch.Tensor) -> None:
        """Window-row bases of envs ``rows``: channels 0, 3 from their map, 1, 2 their own."""
        stat = map_ids * (2 * self.plane)  # (R,)
        dyn = self.static.numel() + rows * (2 * self.plane)
        base = torch.stack([stat, dyn, dyn + self.plane, stat + self.plane], -1)  # (R, 4)
        rows_base = (base.unsqueeze(-1) + self.dy_offsets).view(len(rows), -1)
        self._env_rows[rows] = rows_base.to(self._env_rows.dtype)

    def static_layers(self, blocked: torch.Tensor, sinr: torch.Tensor) -> torch.Tensor:
        """(P, H, W) bool obstacles, (P, H, W) float SINR in [0, 1] -> (P, 2, Hp, Wp) padded."""
        p, r = blocked.shape[0], self.r
        out = torch.zeros(p, 2, self.hp, self.wp, device=self.device)
        out[:, 0] = 1.0
        out[:, 0, r : r + self.h, r : r + self.w] = blocked.to(self.device, torch.float32)
        out[:, 1, r : r + self.h, r : r + self.w] = sinr.to(self.device) * ~blocked.to(self.device)
        return out

    def load(self, rows: torch.Tensor, map_ids: torch.Tensor, cell: torch.Tensor,
             plan: torch.Tensor, rank: torch.Tensor) -> None:
        """Start envs ``rows`` (R,) on pool maps ``map_ids`` (R,): cell (R, N), plan (R, N, >=m),
        rank (R, N)."""
        self._set_rows(rows, map_ids)
        lay = self.dynamic[rows]  # (R, 2, Hp, Wp) copy
        lay[:, 0] = 0.0
        lay[:, 1] = -float(self.n)
        flat = lay.view(len(rows), -1)
        flat.scatter_(1, take(self.pad_index, cell), 1.0)
        if self.exact_by_rank:
            cells = take(self.pad_index, plan[..., : self.m]).flatten(1) + self.plane
            vals = (-rank.to(torch.float32)).unsqueeze(-1).expand(-1, -1, self.m).flatten(1)
            flat.scatter_reduce_(1, cells, vals, reduce="amax")
        self.dynamic[rows] = lay

    def update(self, old_cell: torch.Tensor, new_cell: torch.Tensor, old_plan: torch.Tensor,
               new_plan: torch.Tensor, rank: torch.Tensor) -> None:
        """Patch the dynamic channels of all envs after a step (cells (B, N), plans
        (B, N, >=m))."""
        flat = self.dynamic.view(self.dynamic.shape[0], -1)
        flat.scatter_(1, take(self.pad_index, old_cell), 0.0)
        flat.scatter_(1, take(self.pad_index, new_cell), 1.0)
        if self.exact_by_rank:
            off = self.plane
            flat.scatter_(1, take(self.pad_index, old_plan[..., : self.m]).flatten(1) + off,
                          -float(self.n))
            vals = (-rank.to(torch.float32)).unsqueeze(-1).expand(-1, -1, self.m).flatten(1)
            flat.scatter_reduce_(1, take(self.pad_index, new_plan[..., : self.m]).flatten(1) + off,
                                 vals, reduce="amax")

    # ---------------------------------------------------------------------------- intentions
    def heard_rank(self, cells: torch.Tensor) -> torch.Tensor | None:
        """(B, N) float32: the smallest rank whose communicated path covers each of ``cells``
        (B, N) (N where none), read from the intention layer; None when the layer does not hold
        it exactly (``not exact_by_rank``). Call before :meth:`update` (the layer of time t);
        ``conflicts.path_conflict`` takes it."""
        if not self.exact_by_rank:
            return None
        flat = self.dynamic.view(self.dynamic.shape[0], -1)
        return -flat.gather(1, self.plane + take(self.pad_index, cells))  # stored as -min rank

    # ---------------------------------------------------------------------------- observation
    def spatial(self, cell: torch.Tensor, plan: torch.Tensor, rank: torch.Tensor,
                distance: torch.Tensor | None = None) -> torch.Tensor:
        """Spatial observations of all agents (the vector comes from the step backend, which
        has a compiled version of :meth:`vector`).

        Args:
            cell: (B, N) int64 flat cells.
            plan: (B, N, >=m) int64 planned cells.
            rank: (B, N) int64 priorities.
            distance: (B, N, H*W) each agent's distance table (``UNREACHABLE`` = -1 where its
                goal cannot be reached); needed with the cost-to-go channel.

        Returns:
            (B, N, C, V, V) float32, C = 4 (5 with the cost-to-go channel).
        """
        shared = self._shared(cell, plan, rank)
        if not self.cost_to_go:
            return shared
        if distance is None:
            raise ValueError("the cost-to-go channel needs the agents' distance tables")
        b, n = cell.shape
        out = self._out_ring.take((b, n, self.channels + 1, self.v, self.v), torch.float32,
                                  self.device)
        out[:, :, : self.channels] = shared
        out[:, :, self.channels] = self.cost_to_go_view(cell, distance)
        return out

    def cost_to_go_view(self, cell: torch.Tensor, distance: torch.Tensor) -> torch.Tensor:
        """(B, N, V, V) float32: ``0.5 + 0.5 * clip((d(agent) - d(cell)) / r, -1, 1)`` over the
        window, 0 on cells off the map or without a way to the goal (obstacles included)."""
        b, n = cell.shape
        row = (cell // self.w).unsqueeze(-1) + self.window_dy  # (B, N, V*V)
        col = (cell % self.w).unsqueeze(-1) + self.window_dx
        inside = (row >= 0) & (row < self.h) & (col >= 0) & (col < self.w)
        flat = (row.clamp(0, self.h - 1) * self.w + col.clamp(0, self.w - 1))
        d = torch.gather(distance, -1, flat).to(torch.float32)  # (B, N, V*V)
        here = torch.gather(distance, -1, cell.unsqueeze(-1)).to(torch.float32)  # (B, N, 1)
        value = 0.5 + 0.5 * ((here - d) / self.r).clamp(-1.0, 1.0)
        value = torch.where(inside & (d >= 0), value, torch.zeros_like(value))
        return value.view(b, n, self.v, self.v)

    def _shared(self, cell: torch.Tensor, plan: torch.Tensor, rank: torch.Tensor) -> torch.Tensor:
        """The four channels read from the shared layers: (B, N, 4, V, V) float32."""
        b, n = cell.shape
        r, v = self.r, self.v
        a = b * n
        spatial = self._ring.take((b, n, self.channels, v, v), torch.float32, self.device)
        rows_view = self._rows_view
        top_left = take(self._window_index, cell).unsqueeze(-1)  # (B, N, 1) within a plane
        index = torch.add(top_left, self._env_rows.unsqueeze(1), out=self._index).view(a, -1)
        out = spatial.view(a, self.channels, v, v)
        thresh = (0.5 - rank.to(torch.float32)).view(a, 1, 1)
        for lo in range(0, a, self.chunk):
            hi = min(a, lo + self.chunk)
            torch.index_select(rows_view, 0, index[lo:hi].reshape(-1),
                               out=out[lo:hi].view(-1, v))
            if self.exact_by_rank:
                # -min_rank > 0.5 - rank  <=>  a higher-priority agent's path covers the cell
                out[lo:hi, 2].gt_(thresh[lo:hi])
        out[:, 1, r, r] = 0.0  # "other agents": not the observer itself
        if not self.exact_by_rank:
            spatial[:, :, 2].zero_()
            self._mark_pairwise(spatial[:, :, 2], cell, plan, rank)
        return spatial

    def _mark_pairwise(self, ch2: torch.Tensor, cell: torch.Tensor, plan: torch.Tensor,
                       rank: torch.Tensor) -> None:
        vis = visible_pairs(cell, rank, self.w, self.comm_range)  # (B, N, N)
        row, col = cell // self.w, cell % self.w
        prow, pcol = plan[..., : self.m] // self.w, plan[..., : self.m] % self.w  # (B, N, m)
        dy = prow[:, None, :, :] - row[:, :, None, None] + self.r  # (B, N_obs, N_src, m)
        dx = pcol[:, None, :, :] - col[:, :, None, None] + self.r
        ok = vis[..., None] & (dy >= 0) & (dy < self.v) & (dx >= 0) & (dx < self.v)
        bi, ii, jj, ss = ok.nonzero(as_tuple=True)
        ch2[bi, ii, dy[bi, ii, jj, ss], dx[bi, ii, jj, ss]] = 1.0

    def vector(self, cell: torch.Tensor, goal: torch.Tensor, on_goal: torch.Tensor,
               plan: torch.Tensor) -> torch.Tensor:
        """(B, N, 3 + 2k) float32 vector observations: cell, goal (B, N), on_goal (B, N) bool,
        plan (B, N, >=k). The torch reference of ``kernels.vector_features``."""
        cells = torch.cat([cell.unsqueeze(-1), goal.unsqueeze(-1), plan[..., : self.k]], -1)
        rows = take(self.scaled_row, cells)  # (B, N, 2 + k)
        cols = take(self.scaled_col, cells)
        offsets = torch.stack([rows[..., 1:] - rows[..., :1], cols[..., 1:] - cols[..., :1]],
                              -1).flatten(-2)  # (B, N, 2 + 2k): goal, then planned cells
        reached = on_goal.to(torch.float32).unsqueeze(-1)
        return torch.cat([offsets[..., :2], reached, offsets[..., 2:]], -1)


__all__ = ["BufferRing", "Observer"]
