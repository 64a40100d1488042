"""build_network / NetworkView: exposed map, measure() on torch positions, paths, caching."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
import torch

from panama.maps import GridMap
from panama.wireless import (
    ExposureConfig,
    NetworkView,
    WirelessConfig,
    build_network,
    get_twin,
)
from panama.wireless.exposure import apply_exposure, block_mean
from panama.wireless.twin import clear_cache


def test_implements_network_view(small_grid, small_cfg) -> None:
    net = build_network(small_grid, small_cfg, seed=0)
    assert isinstance(net, NetworkView)
    m = net.exposed_map()
    assert m.shape == small_grid.shape and m.dtype == np.float32
    assert (m >= 0).all() and (m <= 1).all()
    assert (m[small_grid] == 0).all()
    assert not m.flags.writeable
    np.testing.assert_allclose(m, net.twin.sinr_norm.astype(np.float32))


def test_measure_gathers_on_pos_device(small_grid, small_cfg) -> None:
    net = build_network(GridMap(small_grid, "toy"), small_cfg, seed=1)
    twin = net.twin
    free = np.argwhere(~small_grid)
    pos = torch.as_tensor(free[:24].reshape(2, 3, 4, 2), dtype=torch.int64)  # (B, E, N, 2)
    rep = net.measure(pos)
    assert rep.sinr_db.shape == (2, 3, 4) and rep.sinr_db.dtype == torch.float32
    assert rep.rate_bps.dtype == torch.float32 and rep.blackout.dtype == torch.bool
    assert rep.sinr_db.device == pos.device
    r, c = free[:24, 0], free[:24, 1]
    np.testing.assert_allclose(rep.sinr_db.reshape(-1).numpy(), twin.sinr_db[r, c], rtol=1e-6)
    np.testing.assert_allclose(rep.rate_bps.reshape(-1).numpy(), twin.rate_bps[r, c], rtol=1e-6)
    np.testing.assert_array_equal(rep.blackout.reshape(-1).numpy(), twin.blackout[r, c])
    # Cached per device: the second call reuses the same tensors.
    assert net._tensors(pos.device)[0] is net._tensors(torch.device("cpu"))[0]
    one = net.measure(torch.tensor([3, 4]))
    assert one.sinr_db.shape == ()


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_measure_on_cuda(small_grid, small_cfg) -> None:
    net = build_network(small_grid, small_cfg, seed=0)
    pos = torch.as_tensor(np.argwhere(~small_grid)[:5], device="cuda")
    rep = net.measure(pos)
    assert rep.sinr_db.device.type == "cuda" and rep.blackout.device.type == "cuda"
    cpu = net.measure(pos.cpu())
    torch.testing.assert_close(rep.sinr_db.cpu(), cpu.sinr_db)


def test_pickle_roundtrip(small_grid, small_cfg) -> None:
    net = build_network(small_grid, small_cfg, seed=0)
    pos = torch.as_tensor(np.argwhere(~small_grid)[:6])
    before = net.measure(pos)
    clone = pickle.loads(pickle.dumps(net))
    assert clone._device_cache == {}
    torch.testing.assert_close(clone.measure(pos).sinr_db, before.sinr_db)
    np.testing.assert_array_equal(clone.exposed_map(), net.exposed_map())


def test_report_paths(small_grid, small_cfg) -> None:
    net = build_network(small_grid, small_cfg, seed=0)
    free = np.argwhere(~small_grid)
    paths = np.stack([free[:5], free[5:10], free[10:15]], axis=1)  # (T=5, N=3, 2)
    rep = net.report_paths(torch.as_tensor(paths))
    sinr = net.twin.sinr_db[paths[..., 0], paths[..., 1]]
    assert rep["sinr_db"].shape == (5, 3) and rep["blackout"].dtype == bool
    np.testing.assert_allclose(rep["mean_sinr_db"], sinr.mean(axis=0), rtol=1e-5)
    np.testing.assert_allclose(rep["min_sinr_db"], sinr.min(axis=0), rtol=1e-5)
    black = net.twin.blackout[paths[..., 0], paths[..., 1]]
    np.testing.assert_array_equal(rep["blackout_steps"], black.sum(axis=0))
    valid = np.ones((5, 3), dtype=bool)
    valid[2:, 0] = False
    valid[:, 2] = False
    rep_v = net.report_paths(paths, valid)
    assert rep_v["mean_sinr_db"][0] == pytest.approx(sinr[:2, 0].mean(), rel=1e-5)
    assert np.isnan(rep_v["mean_sinr_db"][2]) and rep_v["blackout_steps"][2] == 0
    with pytest.raises(ValueError, match=r"\(T, N, 2\)"):
        net.report_paths(paths[0])


def test_determinism_and_cache(small_grid, small_cfg) -> None:
    clear_cache()
    a = get_twin(small_grid, small_cfg, seed=3)
    assert get_twin(GridMap(small_grid.copy()), small_cfg, seed=3) is a  # keyed by content hash
    clear_cache()
    b = get_twin(small_grid, small_cfg, seed=3)
    assert b is not a
    np.testing.assert_array_equal(a.sinr_db, b.sinr_db)
    c = get_twin(small_grid, small_cfg, seed=4)
    assert not np.array_equal(a.sinr_db, c.sinr_db)
    moved = WirelessConfig(deployment={"sites": [[-150.0, 12.0], [18.0, -140.0]]})
    assert get_twin(small_grid, moved, seed=3) is not a


def test_exposure_quantized(small_grid, small_cfg) -> None:
    cfg = WirelessConfig(deployment=small_cfg.deployment, exposure=ExposureConfig("quantized", 5))
    net = build_network(small_grid, cfg, seed=0)
    m = net.exposed_map()
    assert set(np.unique(m)).issubset({0.0, 0.25, 0.5, 0.75, 1.0})
    full = net.twin.sinr_norm
    assert np.abs(m - full)[~small_grid].max() <= 0.125 + 1e-6
    assert (m[small_grid] == 0).all()


def test_exposure_coarse_blocks() -> None:
    norm = np.arange(20, dtype=np.float64).reshape(4, 5) / 20.0
    free = np.ones((4, 5), dtype=bool)
    free[0, 0] = False
    out = apply_exposure(norm, free, ExposureConfig("coarse", block=2))
    assert out.dtype == np.float32 and out[0, 0] == 0.0
    top_left = np.mean([norm[0, 1], norm[1, 0], norm[1, 1]])
    assert out[0, 1] == pytest.approx(top_left) and out[1, 1] == pytest.approx(top_left)
    assert out[2, 4] == pytest.approx(np.mean([norm[2, 4], norm[3, 4]]))  # partial edge block
    np.testing.assert_allclose(block_mean(norm, np.ones_like(free), 1), norm)


def test_exposure_coarse_in_network(small_grid, small_cfg) -> None:
    cfg = WirelessConfig(
        deployment=small_cfg.deployment, exposure=ExposureConfig("coarse", block=4)
    )
    m = build_network(small_grid, cfg, seed=0).exposed_map()
    blk = m[:4, :4][~small_grid[:4, :4]]
    assert np.allclose(blk, blk[0])
    assert (m[small_grid] == 0).all()


def test_exposure_does_not_change_measure(small_grid, small_cfg) -> None:
    pos = torch.as_tensor(np.argwhere(~small_grid)[:7])
    full = build_network(small_grid, small_cfg, seed=0).measure(pos)
    cfg = WirelessConfig(deployment=small_cfg.deployment, exposure=ExposureConfig("quantized", 3))
    quant = build_network(small_grid, cfg, seed=0).measure(pos)
    torch.testing.assert_close(full.sinr_db, quant.sinr_db)
