"""Map names with impossible parameters and maps too large to allocate get a message naming the
map, the value and what is expected, before any allocation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from panama.env import EnvConfig, PanamaEnv
from panama.maps import MapFormatError, component_labels, load_map, make_map
from panama.maps.grid import DEFAULT_MAX_CELLS, max_cells


def test_a_maze_without_corridors_names_the_parameter():
    with pytest.raises(ValueError, match=r"^map 'maze-8-8-0': maze corridor width must be >= 1, "
                                         r"got 0$"):
        make_map("maze-8-8-0")
    with pytest.raises(ValueError, match=r"^map 'maze-8-8-0': maze corridor"):
        PanamaEnv(EnvConfig(map="maze-8-8-0", num_agents=2))


def test_a_huge_map_is_refused_before_allocation(monkeypatch):
    with pytest.raises(ValueError) as err:
        make_map("random-100000-100000-10")
    assert str(err.value) == (
        "map 'random-100000-100000-10': a 100000x100000 map has 10000000000 cells, over the "
        f"limit of {DEFAULT_MAX_CELLS} (set PANAMA_MAX_MAP_CELLS to allow larger maps)")
    with pytest.raises(ValueError, match="a 4096x4097 map has 16781312 cells"):
        make_map("empty-4096-4097")  # one column over
    monkeypatch.setenv("PANAMA_MAX_MAP_CELLS", "100")
    assert max_cells() == 100
    with pytest.raises(ValueError, match=r"a 11x10 map has 110 cells, over the limit of 100"):
        make_map("empty-11-10")
    with pytest.raises(ValueError, match=r"warehouse-10-20-10-2-1': a 63x161 map has 10143"):
        make_map("warehouse-10-20-10-2-1")
    make_map("empty-10-10")
    monkeypatch.setenv("PANAMA_MAX_MAP_CELLS", "lots")
    with pytest.raises(ValueError, match=r"PANAMA_MAX_MAP_CELLS must be a positive integer, got "
                                         r"'lots'"):
        make_map("empty-4-4")


def test_a_map_file_with_a_huge_header_names_file_and_line(tmp_path: Path):
    path = tmp_path / "big.map"
    path.write_text("type octile\nheight 100000\nwidth 100000\nmap\n....\n")
    with pytest.raises(MapFormatError, match=r"big.map:2: a 100000x100000 map has "
                                             r"10000000000 cells, over the limit"):
        load_map(path)


def test_component_labels_needs_a_2d_grid():
    with pytest.raises(ValueError, match=r"expected an \(H, W\) obstacle grid, got shape \(5,\)"):
        component_labels(np.zeros(5, dtype=bool))
    labels = component_labels(np.array([[0, 1, 0]], dtype=bool))
    assert labels.tolist() == [[0, -1, 1]]
