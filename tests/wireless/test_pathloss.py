"""Path loss and LoS probability against docs/wireless.md–§10.3 (±0.01 dB)."""

from __future__ import annotations

import numpy as np
import pytest

from panama.wireless import SCENARIOS, los_probability, pathloss_db
from panama.wireless import pathloss as pl_mod

FC = 2.0e9
D2D = np.array([10.0, 50.0, 100.0, 300.0, 600.0, 1000.0])

# docs/wireless.md, hBS = 35 m, hUT = 1.5 m: (scenario, los) -> PL at D2D.
TABLE_35M = {
    ("38901_umi", True): [70.836, 75.790, 80.906, 90.497, 99.079, 107.936],
    ("38901_umi", False): [83.300, 91.628, 100.227, 116.349, 126.905, 134.721],
    ("38901_uma", True): [67.979, 73.169, 78.529, 88.576, 97.337, 106.194],
    ("38901_uma", False): [79.884, 89.103, 98.623, 116.472, 128.157, 136.810],
    ("36873_umi", True): [67.979, 73.169, 78.529, 88.576, 97.337, 106.194],
    ("36873_umi", False): [87.176, 95.834, 104.774, 121.536, 132.510, 140.636],
    ("36873_uma", True): [67.979, 73.169, 78.529, 88.576, 97.337, 106.194],
    ("36873_uma", False): [75.552, 84.666, 94.077, 111.722, 123.274, 131.828],
}

# docs/wireless.md standard heights, d2D = 10 / 50 / 100 / 300: (scenario, hBS, los) -> PL.
TABLE_STANDARD = {
    ("38901_umi", 10.0, True): [61.900, 74.229, 80.453, 97.987],
    ("38901_umi", 10.0, False): [68.280, 89.004, 99.467, 116.260],
    ("38901_uma", 25.0, True): [64.979, 72.351, 78.277, 88.546],
    ("38901_uma", 25.0, False): [74.554, 87.650, 98.177, 116.418],
    ("36873_umi", 10.0, True): [58.618, 71.534, 78.055, 95.668],
    ("36873_umi", 10.0, False): [71.560, 93.106, 103.984, 121.444],
    ("36873_uma", 25.0, False): [74.568, 87.666, 98.194, 116.439],
}

# docs/wireless.md InF/InH vs d3D (fc = 2 GHz): (scenario, los) -> PL at 10/50/100/300 m.
TABLE_INDOOR = {
    ("38901_inf_sl", True): [59.060, 74.087, 80.560, 90.818],
    ("38901_inf_sl", False): [64.521, 82.344, 90.021, 102.187],
    ("38901_inf_dl", False): [64.521, 85.274, 96.021, 113.054],
    ("38901_inf_sh", False): [61.421, 77.497, 84.421, 95.394],
    ("38901_inf_dh", False): [61.551, 76.858, 83.451, 93.900],
    ("38901_inh", True): [55.721, 67.813, 73.021, 81.275],
    ("38901_inh", False): [63.096, 89.866, 101.396, 119.669],
}


@pytest.mark.parametrize(("scenario", "los"), list(TABLE_35M))
def test_pathloss_35m_table(scenario: str, los: bool) -> None:
    got = pathloss_db(scenario, D2D, 35.0, 1.5, FC, los)
    np.testing.assert_allclose(got, TABLE_35M[(scenario, los)], atol=0.01)


@pytest.mark.parametrize(("scenario", "h_bs", "los"), list(TABLE_STANDARD))
def test_pathloss_standard_heights(scenario: str, h_bs: float, los: bool) -> None:
    got = pathloss_db(scenario, D2D[:4], h_bs, 1.5, FC, los)
    np.testing.assert_allclose(got, TABLE_STANDARD[(scenario, h_bs, los)], atol=0.01)


def test_pathloss_m2135_sma() -> None:
    d = D2D[:4]
    np.testing.assert_allclose(
        pathloss_db("m2135_sma", d, 35.0, 1.5, FC, True, building_h_m=10.0),
        [69.525, 74.665, 80.011, 90.257],
        atol=0.01,
    )
    np.testing.assert_allclose(
        pathloss_db("m2135_sma", d, 35.0, 1.5, FC, False, building_h_m=10.0),
        [71.895, 81.009, 90.421, 108.065],
        atol=0.01,
    )


@pytest.mark.parametrize(("scenario", "los"), list(TABLE_INDOOR))
def test_pathloss_indoor_vs_d3d(scenario: str, los: bool) -> None:
    # hBS = hUT makes d3D = d2D, the table's abscissa.
    got = pathloss_db(scenario, D2D[:4], 1.5, 1.5, FC, los)
    np.testing.assert_allclose(got, TABLE_INDOOR[(scenario, los)], atol=0.01)


def test_pathloss_sionna_light_speed(monkeypatch: pytest.MonkeyPatch) -> None:
    """§10.1: with Sionna's c = 299 792 458 m/s the post-breakpoint values move by ≤ 0.006 dB."""
    monkeypatch.setattr(pl_mod, "C_LIGHT", 299_792_458.0)
    got = pathloss_db("38901_umi", np.array([600.0]), 35.0, 1.5, FC, True)
    np.testing.assert_allclose(got, [99.074], atol=0.001)
    got = pathloss_db("38901_uma", np.array([600.0]), 35.0, 1.5, FC, True)
    np.testing.assert_allclose(got, [97.332], atol=0.001)


def test_breakpoint_example() -> None:
    assert pl_mod.breakpoint_m(35.0, 1.5, FC) == pytest.approx(453.333, abs=1e-3)
    assert pl_mod.breakpoint_m(10.0, 1.5, FC) == pytest.approx(120.0)
    assert pl_mod.breakpoint_m(25.0, 1.5, FC) == pytest.approx(320.0)


def test_pathloss_broadcasts_los_mask() -> None:
    d = np.array([[50.0, 100.0], [300.0, 600.0]])
    los = np.array([[True, False], [False, True]])
    got = pathloss_db("36873_umi", d, 35.0, 1.5, FC, los)
    assert got.shape == (2, 2)
    assert got[0, 0] == pytest.approx(73.169, abs=0.01)
    assert got[0, 1] == pytest.approx(104.774, abs=0.01)
    assert got[1, 1] == pytest.approx(97.337, abs=0.01)


def test_unknown_scenario() -> None:
    with pytest.raises(ValueError, match="unknown path-loss scenario"):
        pathloss_db("umi", 10.0, 35.0, 1.5, FC, True)


D_LOS = np.array([10.0, 18.0, 50.0, 100.0, 300.0])


@pytest.mark.parametrize(
    ("scenario", "h_bs", "expected"),
    [
        ("38901_umi", 10.0, [1.0, 1.0, 0.5196, 0.2310, 0.0602]),
        ("36873_umi", 35.0, [1.0, 1.0, 0.5196, 0.2310, 0.0602]),
        ("38901_uma", 25.0, [1.0, 1.0, 0.6494, 0.3477, 0.0680]),
        ("36873_uma", 35.0, [1.0, 1.0, 0.6494, 0.3477, 0.0680]),
        ("38901_inf_sl", 1.5, [0.8000, 0.6692, 0.3277, 0.1074, 0.0012]),
        ("38901_inf_dl", 1.5, [0.0102, 0.0003, 0.0, 0.0, 0.0]),
        ("38901_inf_dh", 8.0, [0.0419, 0.0033, 0.0, 0.0, 0.0]),
    ],
)
def test_los_probability(scenario: str, h_bs: float, expected: list[float]) -> None:
    got = los_probability(scenario, D_LOS, h_bs, 1.5)
    np.testing.assert_allclose(got, expected, atol=1e-4)


def test_los_probability_sma_and_inh() -> None:
    np.testing.assert_allclose(
        los_probability("m2135_sma", [5.0, 10.0, 210.0], 35.0, 1.5), [1.0, 1.0, np.exp(-1.0)]
    )
    np.testing.assert_allclose(
        los_probability("38901_inh", [4.0, 19.0, 260.7], 3.0, 1.5),
        [1.0, np.exp(-14.0 / 70.0), 0.54 * np.exp(-1.0)],
    )


def test_every_scenario_is_finite_and_nlos_not_below_los() -> None:
    d = np.linspace(1.0, 1500.0, 64)
    for name in SCENARIOS:
        h_bs = 8.0 if "inf" in name else 35.0
        los = pathloss_db(name, d, h_bs, 1.5, FC, True)
        nlos = pathloss_db(name, d, h_bs, 1.5, FC, False)
        assert np.isfinite(los).all() and np.isfinite(nlos).all(), name
        if name != "m2135_sma":  # M.2135 has no max(LoS, NLoS) clamp
            assert (nlos >= los - 1e-9).all(), name
