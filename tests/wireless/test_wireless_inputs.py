"""D-Net refuses positions off the grid or of the wrong shape, checks its arguments naming
them, and warns outside each path-loss model's stated validity for every parameter it states a
range for (BS height, UE height, carrier frequency)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import torch

from panama.maps import make_map
from panama.wireless import ValidityWarning, WirelessConfig, build_network, twin
from panama.wireless.config import PathlossConfig

GRID = make_map("empty-8-8")
OFF = "is off the 8x8 map (rows 0..7, cols 0..7)"


@pytest.fixture(scope="module")
def net():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ValidityWarning)
        return build_network(GRID)


@pytest.mark.parametrize(("pos", "first", "count"), [
    ((-1, 0), (-1, 0), 1), ((9, 9), (9, 9), 1), ((0, 8), (0, 8), 1),
    ([[1, 1], [8, 0], [2, -3]], (8, 0), 2),
])
def test_positions_off_the_grid_are_refused(net, pos, first, count):
    total = np.asarray(pos).size // 2
    with pytest.raises(ValueError) as err:
        net.measure(torch.as_tensor(pos))
    assert str(err.value) == (f"measure: position (row, col) = {first} {OFF}; {count} of "
                              f"{total} positions are off it")
    with pytest.raises(ValueError, match="is off the 8x8 map"):
        net.measure(pos)  # a plain tuple or list too
    with pytest.raises(ValueError, match="is off the 8x8 map"):
        net.report_paths(np.asarray(pos).reshape(-1, 1, 2))


@pytest.mark.parametrize(("pos", "message"), [
    (torch.tensor([1, 2, 3]), r"must be \(\.\.\., 2\) \(row, col\) pairs, got shape \(3,\)"),
    (torch.tensor([[1, 2, 3]]), r"must be \(\.\.\., 2\) \(row, col\) pairs, got shape \(1, 3\)"),
    (torch.tensor(3), r"must be \(\.\.\., 2\) \(row, col\) pairs, got shape \(\)"),
    (torch.tensor([1.5, 2.0]), r"must be integers \(row, col\), got torch.float32"),
])
def test_positions_of_the_wrong_shape_or_type_are_refused(net, pos, message):
    with pytest.raises(ValueError, match="^measure: positions " + message):
        net.measure(pos)


def test_in_map_positions_still_measure(net):
    rep = net.measure(torch.tensor([[0, 0], [7, 7]]))
    assert rep.sinr_db.shape == (2,) and torch.isfinite(rep.sinr_db).all()


def test_build_network_names_bad_arguments():
    with pytest.raises(ValueError, match=r"^build_network: seed must be an int >= 0, got -1$"):
        build_network(GRID, seed=-1)
    with pytest.raises(ValueError, match=r"^build_network: seed must be an int >= 0, got 1.5$"):
        build_network(GRID, seed=1.5)
    with pytest.raises(ValueError, match=r"^build_network: cfg must be a WirelessConfig, a dict "
                                         r"of its fields or None, got list$"):
        build_network(GRID, cfg=[1])
    with pytest.raises(ValueError, match=r"^build_network: cfg has a key WirelessConfig does not "
                                         r"know \(.*'fc'"):
        build_network(GRID, cfg={"fc": 3e9})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ValidityWarning)
        net = build_network(GRID, cfg={"fc_hz": 3e9})  # a dict of fields, as YAML gives them
    assert net.twin.cfg.fc_hz == 3e9


def _warnings(cfg: WirelessConfig) -> list[str]:
    twin._WARNED.clear()
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        twin.NetworkTwin(GRID, cfg, seed=0)
    return [str(w.message) for w in rec if w.category is ValidityWarning]


TAIL = ("is outside its validity, so its path loss is extrapolated (the configured value is "
        "kept, not clamped; docs/wireless.md)")


def test_every_parameter_outside_its_validity_warns():
    umi = WirelessConfig(h_bs_m=10.0)  # the mast inside UMi's range: only the others warn
    assert _warnings(umi) == []
    low = _warnings(WirelessConfig(h_bs_m=10.0, fc_hz=1.0))
    assert len(low) == 1 and low[0].startswith(
        "path-loss scenario '36873_umi' is stated for fc (fc_hz) in [2, 6] GHz; fc = 1e-09 GHz "
        + TAIL)
    tall = _warnings(WirelessConfig(h_bs_m=10.0, h_ut_m=40.0))
    assert len(tall) == 1 and tall[0].startswith(
        "path-loss scenario '36873_umi' is stated for hUT (h_ut_m) in [1.5, 22.5] m; hUT = 40 m "
        + TAIL)
    high = _warnings(WirelessConfig(h_bs_m=10.0, fc_hz=28e9, pathloss=PathlossConfig("38901_umi")))
    assert high == []  # 38.901 covers 0.5-100 GHz
    both = _warnings(WirelessConfig(fc_hz=7e9, h_ut_m=0.5))  # and the default 35 m mast
    assert [m.split(" is stated for ")[1].split(" in ")[0] for m in both] == [
        "hBS", "hUT (h_ut_m)", "fc (fc_hz)"]


def test_each_warning_comes_once_per_process():
    twin._WARNED.clear()
    cfg = WirelessConfig(h_bs_m=10.0, h_ut_m=40.0)
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        twin.NetworkTwin(GRID, cfg, seed=0)
        twin.NetworkTwin(GRID, cfg, seed=1)
    assert len([w for w in rec if w.category is ValidityWarning]) == 1
