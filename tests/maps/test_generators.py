from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from panama.maps import (
    component_labels,
    load_map,
    make_map,
    parse_ascii,
    random_map,
    room_map,
    sample_instance,
    warehouse_map,
)


def test_warehouse_generator_matches_movingai_cell_for_cell(movingai_dir: Path):
    real = load_map(movingai_dir / "maps" / "warehouse-10-20-10-2-1.map")
    gen = make_map("warehouse-10-20-10-2-1")
    assert gen.shape == real.shape == (63, 161)
    np.testing.assert_array_equal(gen.blocked, real.blocked)


def _single_component(grid) -> bool:
    labels = component_labels(grid.blocked)
    return labels.max() == 0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_map_density_and_connectivity(seed):
    grid = random_map(32, 32, 10, seed=seed)
    assert _single_component(grid)
    # 102 obstacles drawn; cells cut off from the main component are blocked on top.
    assert 102 <= grid.blocked.sum() <= 140
    assert make_map("random-32-32-10", seed) == grid
    assert make_map("random-32-32-10", seed + 10) != grid


@pytest.mark.parametrize("seed", [0, 1, 5])
def test_room_map_is_connected_with_walls_every_4(seed):
    grid = room_map(32, 32, 4, seed=seed)
    assert _single_component(grid)
    # Wall corners stay blocked; room interiors are free.
    assert grid.blocked[0:32:4, 0:32:4].all()
    assert not grid.blocked[1:4, 1:4].any() and not grid.blocked[29:32, 29:32].any()
    # Each wall segment between corners has at most one door.
    for r in range(4, 32, 4):
        for j in range(8):
            assert (~grid.blocked[r, j * 4 + 1 : j * 4 + 4]).sum() <= 1


def test_make_map_errors_and_paths(movingai_dir: Path):
    with pytest.raises(ValueError, match="unknown map 'hexagon-3'"):
        make_map("hexagon-3")
    grid = make_map(str(movingai_dir / "maps" / "room-32-32-4.map"))
    assert grid.name == "room-32-32-4" and grid.shape == (32, 32)
    assert make_map("empty-8-5").shape == (8, 5)
    assert _single_component(make_map("maze-32-32-2", 3))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 60), frac=st.sampled_from([0.0, 0.5, 1.0]))
def test_sample_instance_invariants(seed, n, frac):
    grid = random_map(16, 16, 20, seed=seed % 7)
    starts, goals = sample_instance(grid, n, np.random.default_rng(seed), swap_fraction=frac)
    assert starts.shape == goals.shape == (n, 2)
    assert len({tuple(p) for p in starts.tolist()}) == n
    assert len({tuple(p) for p in goals.tolist()}) == n
    assert grid.is_free(starts).all() and grid.is_free(goals).all()
    n_swap = round(frac * (n // 2))
    for k in range(n_swap):
        np.testing.assert_array_equal(starts[2 * k], goals[2 * k + 1])
        np.testing.assert_array_equal(starts[2 * k + 1], goals[2 * k])


def test_sample_instance_too_many_agents():
    grid = make_map("empty-3-3")
    with pytest.raises(ValueError, match=r"10 agents need 10 distinct free cells.*only 9"):
        sample_instance(grid, 10, np.random.default_rng(0))


def test_warehouse_layout_small():
    grid = warehouse_map(
        shelf_length=3,
        shelf_rows=2,
        shelves_per_row=2,
        shelf_depth=1,
        aisle=1,
        side_margin=1,
        end_margin=1,
    )
    assert grid.to_ascii().splitlines() == [
        "###########",
        "#.........#",
        "#.###.###.#",
        "#.........#",
        "#.###.###.#",
        "#.........#",
        "###########",
    ]


def test_component_cells_are_the_largest_component_and_cached():
    from panama.maps.instances import component_cells

    grid = parse_ascii("..#...\n..#...")  # components of 4 and 6 cells
    cells = component_cells(grid)
    assert sorted(map(tuple, cells.tolist())) == [(r, c) for r in range(2) for c in (3, 4, 5)]
    assert component_cells(parse_ascii("..#...\n..#...")) is cells  # same content, same entry
    assert not cells.flags.writeable
