"""Compact replay storage: encode observations on ``extend``, decode them on ``sample``.

One per-agent transition holds two observations (``t`` and ``next``), each a (4, V, V) float32
view plus a (3 + 2k,) float32 vector: about 3.7 KB in float32. Channels 0-2 (obstacles, agents,
intentions) are binary and are bit-packed (exact); channel 3 (normalized SINR in [0, 1]) is
quantized to uint8 (error <= 1/510); vectors are stored as float16 (relative error <= 2^-11) and
the action as uint8. That is about 680 B per transition, so a 2M buffer needs about 1.4 GB.

:class:`CompactObservations` is a TorchRL ``Transform`` on the replay buffer: ``inv`` (called by
``extend``) encodes, ``forward`` (called by ``sample``) decodes, so the loss sees float32 again.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.envs.transforms import Transform

from panama import keys as K

_BITS = torch.arange(8, dtype=torch.uint8)  # (8,) bit positions, least significant first
_Q_LEVELS = 255.0
_SPATIAL, _VECTOR = K.leaf(K.SPATIAL), K.leaf(K.VECTOR)  # leaves under an observation prefix


def pack_bits(binary: torch.Tensor) -> torch.Tensor:
    """(M, F) tensor of exact 0/1 values -> (M, ceil(F/8)) uint8, 8 flags per byte (LSB first)."""
    m, f = binary.shape
    pad = (-f) % 8
    bits = binary.to(torch.uint8)
    if pad:
        bits = torch.cat([bits, bits.new_zeros(m, pad)], dim=1)
    bits = bits.reshape(m, -1, 8) << _BITS.to(bits.device)  # (M, bytes, 8)
    return bits.sum(-1, dtype=torch.uint8)


def unpack_bits(packed: torch.Tensor, num_flags: int) -> torch.Tensor:
    """Inverse of :func:`pack_bits`: (M, bytes) uint8 -> (M, num_flags) float32 in {0, 1}."""
    bits = (packed.unsqueeze(-1) >> _BITS.to(packed.device)) & 1  # (M, bytes, 8)
    return bits.reshape(packed.shape[0], -1)[:, :num_flags].to(torch.float32)


class CompactObservations(Transform):
    """Storage-side codec for per-agent transitions (``[M]`` TensorDicts with ``agents`` keys).

    Args:
        spatial_shape: (C, V, V) of one spatial observation.
        binary_channels: channels whose values are exactly 0 or 1 (bit-packed).
        quantized_channels: channels in [0, 1] stored as uint8 levels (None: every channel
            after the binary ones: the SINR channel, and the cost-to-go channel where there).
        vector_dtype: storage dtype of the vector observation (``float16`` or ``float32``).
        validate: check on every ``extend`` that binary channels really are 0/1, so a change of
            the observation encoding fails loudly instead of silently corrupting the buffer.
    """

    def __init__(
        self,
        spatial_shape: tuple[int, int, int] = K.ObservationShape().spatial,
        binary_channels: tuple[int, ...] = (0, 1, 2),
        quantized_channels: tuple[int, ...] | None = None,
        vector_dtype: str = "float16",
        validate: bool = True,
    ) -> None:
        super().__init__(in_keys=[], out_keys=[])
        if quantized_channels is None:
            quantized_channels = tuple(c for c in range(spatial_shape[0])
                                       if c not in binary_channels)
        channels = sorted([*binary_channels, *quantized_channels])
        if channels != list(range(spatial_shape[0])):
            raise ValueError(
                f"binary {binary_channels} + quantized {quantized_channels} channels must cover "
                f"each of the {spatial_shape[0]} spatial channels exactly once"
            )
        self.spatial_shape = tuple(spatial_shape)
        self.binary_channels = list(binary_channels)
        self.quantized_channels = list(quantized_channels)
        self.vector_dtype = getattr(torch, vector_dtype)
        self.validate = validate
        self._num_flags = len(self.binary_channels) * spatial_shape[1] * spatial_shape[2]

    # -- the two observation keys of one transition: t and next ---------------------------
    @staticmethod
    def _prefixes() -> tuple[tuple[str, ...], tuple[str, ...]]:
        return K.OBSERVATION, (K.NEXT, *K.OBSERVATION)

    def _encode_obs(self, td: TensorDictBase, prefix: tuple[str, ...]) -> None:
        spatial = td.get((*prefix, _SPATIAL))  # (M, C, V, V) float32
        binary = spatial[:, self.binary_channels].reshape(spatial.shape[0], -1)
        if self.validate and not ((binary == 0) | (binary == 1)).all():
            raise ValueError(f"channels {self.binary_channels} of {prefix} are not binary")
        quant = spatial[:, self.quantized_channels].clamp(0.0, 1.0).mul(_Q_LEVELS).round()
        td.set((*prefix, K.SPATIAL_BITS), pack_bits(binary))
        td.set((*prefix, K.SPATIAL_Q), quant.to(torch.uint8))
        td.del_((*prefix, _SPATIAL))
        vector = td.get((*prefix, _VECTOR))
        td.set((*prefix, _VECTOR), vector.to(self.vector_dtype))

    def _decode_obs(self, td: TensorDictBase, prefix: tuple[str, ...]) -> None:
        c, v, w = self.spatial_shape
        packed = td.get((*prefix, K.SPATIAL_BITS))  # (M, bytes) uint8
        m = packed.shape[0]
        spatial = packed.new_empty((m, c, v, w), dtype=torch.float32)
        spatial[:, self.binary_channels] = unpack_bits(packed, self._num_flags).reshape(
            m, len(self.binary_channels), v, w
        )
        quant = td.get((*prefix, K.SPATIAL_Q)).to(torch.float32) / _Q_LEVELS
        spatial[:, self.quantized_channels] = quant
        td.del_((*prefix, K.SPATIAL_BITS))
        td.del_((*prefix, K.SPATIAL_Q))
        td.set((*prefix, _SPATIAL), spatial)
        td.set((*prefix, _VECTOR), td.get((*prefix, _VECTOR)).to(torch.float32))

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        """Encode (``extend``): returns a shallow copy; the caller's data is left untouched."""
        td = tensordict.copy()
        for prefix in self._prefixes():
            self._encode_obs(td, prefix)
        td.set(K.ACTION, td.get(K.ACTION).to(torch.uint8))
        return td

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        """Decode (``sample``): float32 observations and int64 actions again."""
        for prefix in self._prefixes():
            self._decode_obs(tensordict, prefix)
        tensordict.set(K.ACTION, tensordict.get(K.ACTION).to(torch.int64))
        return tensordict

    def _call(self, tensordict: TensorDictBase) -> TensorDictBase:
        return self.forward(tensordict)
