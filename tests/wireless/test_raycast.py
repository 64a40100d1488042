"""Ray-cast LoS on the grid against the toy case of docs/wireless.md."""

from __future__ import annotations

import numpy as np
import pytest

from panama.wireless import los_and_runs

MASK_2M = np.array(
    [
        [1, 1, 1, 1, 1, 1, 0, 0, 0, 0],
        [1, 1, 1, 1, 1, 1, 0, 0, 0, 0],
        [1, 1, 1, 1, 1, 1, 0, 0, 0, 0],
        [1, 1, 1, 1, 1, 1, 0, 0, 0, 0],
        [1, 1, 1, 1, 1, 1, 1, 0, 0, 0],
        [1, 1, 1, 1, 1, 1, 1, 1, 1, 1],
    ],
    dtype=bool,
)


def _toy() -> np.ndarray:
    """10×6 grid, a 3 m wall at column x = 5, rows 0–3."""
    blocked = np.zeros((6, 10), dtype=bool)
    blocked[0:4, 5] = True
    return blocked


def test_toy_mask_bs_2m() -> None:
    los, runs = los_and_runs(_toy(), (0.5, 2.5), 2.0, 1.5, obstacle_height_m=3.0)
    np.testing.assert_array_equal(los.reshape(6, 10), MASK_2M)
    np.testing.assert_array_equal(runs.reshape(6, 10), (~MASK_2M).astype(np.int32))


def test_toy_mask_bs_35m_all_los() -> None:
    los, runs = los_and_runs(_toy(), (0.5, 2.5), 35.0, 1.5, obstacle_height_m=3.0)
    assert los.all() and (runs == 0).all()


def test_infinite_obstacles_block_regardless_of_height() -> None:
    los, _ = los_and_runs(_toy(), (0.5, 2.5), 35.0, 1.5)  # default: any obstacle blocks
    np.testing.assert_array_equal(los.reshape(6, 10), MASK_2M)


def test_runs_count_separate_walls_and_skip_own_cell() -> None:
    blocked = np.zeros((1, 12), dtype=bool)
    blocked[0, [3, 4, 7, 11]] = True  # a 2-cell wall, a 1-cell wall, and the target itself
    los, runs = los_and_runs(blocked, (0.5, 0.5), 35.0, 1.5, targets=np.array([[0, 11], [0, 6]]))
    np.testing.assert_array_equal(runs, [2, 1])
    np.testing.assert_array_equal(los, [False, False])


def test_bs_outside_map_and_own_bs_cell() -> None:
    blocked = np.zeros((3, 5), dtype=bool)
    blocked[:, 0] = True  # an outer wall on the west edge
    los, runs = los_and_runs(blocked, (-100.0, 1.5), 35.0, 1.5)  # macro site far to the west
    runs = runs.reshape(3, 5)
    assert (runs[:, 1:] == 1).all()  # every ray crosses the wall once; outside is free
    assert (runs[:, 0] == 0).all()  # own cell skipped
    # A BS standing on an obstacle cell does not block itself.
    los, runs = los_and_runs(blocked, (0.5, 1.5), 35.0, 1.5)
    assert los.reshape(3, 5)[:, 1:].all()


def test_targets_subset_matches_full() -> None:
    rng = np.random.default_rng(0)
    blocked = rng.random((20, 30)) < 0.2
    full_los, full_runs = los_and_runs(blocked, (-7.3, 41.0), 35.0, 1.5)
    targets = np.argwhere(~blocked)
    los, runs = los_and_runs(blocked, (-7.3, 41.0), 35.0, 1.5, targets=targets)
    flat = targets[:, 0] * 30 + targets[:, 1]
    np.testing.assert_array_equal(los, full_los[flat])
    np.testing.assert_array_equal(runs, full_runs[flat])


@pytest.mark.parametrize("step", [0.25, 0.1])
def test_step_is_stable_on_axis_aligned_rays(step: float) -> None:
    blocked = np.zeros((5, 9), dtype=bool)
    blocked[:, 4] = True
    _, runs = los_and_runs(
        blocked, (0.5, 2.5), 35.0, 1.5, targets=np.array([[2, 8], [2, 3]]), step_cells=step
    )
    np.testing.assert_array_equal(runs, [1, 0])
