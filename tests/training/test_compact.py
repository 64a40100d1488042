"""Compact replay storage: exact roundtrip, quantization bound, bytes per transition."""

from __future__ import annotations

import dataclasses

import pytest
import torch

from panama.training.buffer import BufferConfig, bytes_per_transition, make_replay_buffer
from panama.training.compact import CompactObservations, pack_bits, unpack_bits
from panama.training.transitions import per_agent_transitions

OBS = ("agents", "observation")


@pytest.mark.parametrize("flags", [1, 7, 8, 9, 675])
def test_pack_unpack_bits_roundtrip(flags: int):
    bits = (torch.rand(5, flags) < 0.5).float()
    packed = pack_bits(bits)
    assert packed.dtype == torch.uint8 and packed.shape == (5, (flags + 7) // 8)
    assert torch.equal(unpack_bits(packed, flags), bits)


def test_encode_decode_roundtrip_is_exact(make_batch):
    items = per_agent_transitions(make_batch(b=4, t=5, n=3))
    codec = CompactObservations()
    encoded = codec.inv(items)
    assert encoded.get((*OBS, "spatial_bits")).dtype == torch.uint8
    assert encoded.get((*OBS, "spatial_q")).dtype == torch.uint8
    assert encoded.get((*OBS, "vector")).dtype == torch.float16
    assert encoded.get(("agents", "action")).dtype == torch.uint8
    assert (*OBS, "spatial") not in encoded.keys(True)
    # the caller's data is untouched
    assert items.get((*OBS, "spatial")).dtype == torch.float32
    decoded = codec(encoded.clone())
    for key in items.keys(True, True):
        assert decoded.get(key).dtype == items.get(key).dtype, key
        assert torch.equal(decoded.get(key), items.get(key)), key


def test_sinr_quantization_error_bound(make_batch):
    items = per_agent_transitions(make_batch(b=2, t=3, n=2))
    sinr = torch.rand(items.shape[0], 15, 15)
    items.get((*OBS, "spatial"))[:, 3] = sinr
    codec = CompactObservations()
    out = codec(codec.inv(items))
    err = (out.get((*OBS, "spatial"))[:, 3] - sinr).abs().max()
    assert err <= 0.5 / 255 + 1e-7
    assert torch.equal(out.get((*OBS, "spatial"))[:, :3], items.get((*OBS, "spatial"))[:, :3])


def test_non_binary_channel_is_rejected(make_batch):
    items = per_agent_transitions(make_batch(b=1, t=2, n=1))
    items.get((*OBS, "spatial"))[0, 1, 0, 0] = 0.5
    with pytest.raises(ValueError, match="not binary"):
        CompactObservations().inv(items)


@pytest.mark.parametrize("storage", ["memory", "memmap"])
def test_buffer_samples_decoded_transitions(storage: str, tmp_path, make_batch):
    items = per_agent_transitions(make_batch(b=4, t=8, n=2))
    cfg = BufferConfig(capacity=256, storage=storage, scratch_dir=str(tmp_path / "rb"))
    rb, _ = make_replay_buffer(cfg, batch_size=16)
    rb.extend(items)
    sample = rb.sample()
    ref = items[sample.get("index")]
    for key in items.keys(True, True):
        assert torch.equal(sample.get(key), ref.get(key)), key
    if storage == "memmap":
        assert any((tmp_path / "rb").iterdir())


def test_bytes_per_transition_fits_2m_in_5gb(make_batch):
    items = per_agent_transitions(make_batch(b=2, t=4, n=2))
    compact, _ = make_replay_buffer(BufferConfig(capacity=64), batch_size=8)
    compact.extend(items)
    full, _ = make_replay_buffer(
        dataclasses.replace(BufferConfig(capacity=64), compact=False), batch_size=8
    )
    full.extend(items)
    per_item = bytes_per_transition(compact)
    assert per_item * 2_000_000 <= 5e9
    assert per_item < 800  # 2 x (85 B bits + 225 B SINR + 26 B vector) + action/reward/flags
    assert bytes_per_transition(full) > 7000  # the float32 layout it replaces
