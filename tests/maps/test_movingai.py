from pathlib import Path

import numpy as np
import pytest

from panama.maps import (
    GridMap,
    MapFormatError,
    Scenario,
    load_map,
    load_scenario,
    parse_ascii,
    parse_map_text,
    parse_scenario_text,
    save_map,
    save_scenario,
)

MAP_TEXT = "type octile\nheight 3\nwidth 4\nmap\n.@..\nT.GS\n..O.\n"


def test_parse_map_cells_and_terrain():
    grid = parse_map_text(MAP_TEXT, name="tiny")
    expected = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [0, 0, 1, 0]], dtype=bool)
    np.testing.assert_array_equal(grid.blocked, expected)
    assert grid.shape == (3, 4) and grid.num_free == 9 and grid.name == "tiny"


@pytest.mark.parametrize(
    ("text", "line", "needle"),
    [
        (
            "type octile\nheight 3\nwidth 4\nmap\n.@..\nT.G\n..O.\n",
            6,
            "has 3 cells, expected width 4",
        ),
        ("type octile\nheight 3\nwidth 4\nmap\n.@..\n", 6, "expected 3 map rows, found 1"),
        ("type octile\nheight x\nwidth 4\nmap\n", 2, "integers"),
        ("type octile\nwidth 4\nheight 3\nmap\n", 2, "expected 'height' header"),
        ("type octile\nheight 1\nwidth 2\nmap\n.x\n", 5, "unknown terrain 'x' at column 1"),
        ("type hex\nheight 1\nwidth 1\nmap\n.\n", 1, "type octile"),
        ("type octile\nheight 1\nwidth 1\nmap\n.\n..\n", 6, "extra content"),
    ],
)
def test_bad_map_names_file_line_and_expectation(text, line, needle):
    with pytest.raises(MapFormatError) as err:
        parse_map_text(text, source="bad.map")
    assert err.value.line == line
    assert str(err.value).startswith(f"bad.map:{line}:")
    assert needle in str(err.value)


def test_map_roundtrip(tmp_path: Path):
    grid = parse_map_text(MAP_TEXT)
    save_map(grid, tmp_path / "t.map")
    again = load_map(tmp_path / "t.map")
    assert again == grid and again.name == "t"


def test_missing_file_is_a_format_error(tmp_path: Path):
    with pytest.raises(MapFormatError, match="cannot read map file"):
        load_map(tmp_path / "nope.map")


SCEN_TEXT = (
    "version 1\n"
    "3\trandom-32-32-10.map\t32\t32\t11\t6\t7\t18\t13.65685425\n"
    "7\trandom-32-32-10.map\t32\t32\t29\t9\t1\t16\t30.89949493\n"
)


def test_scenario_is_row_col_and_in_file_order():
    scen = parse_scenario_text(SCEN_TEXT)
    np.testing.assert_array_equal(scen.starts, [[6, 11], [9, 29]])
    np.testing.assert_array_equal(scen.goals, [[18, 7], [16, 1]])
    np.testing.assert_array_equal(scen.buckets, [3, 7])
    assert scen.map_name == "random-32-32-10.map" and scen.num_agents == 2
    assert scen.first(1).num_agents == 1
    with pytest.raises(ValueError, match="has 2 agents, 3 were requested"):
        scen.first(3)


@pytest.mark.parametrize(
    ("text", "line", "needle"),
    [
        ("3\tm.map\t32\t32\t1\t1\t2\t2\t1.0\n", 1, "version 1"),
        ("version 1\n3\tm.map\t32\t32\t1\t1\t2\t2\n", 2, "expected 9 fields"),
        ("version 1\n3\tm.map\t32\t32\t1\ta\t2\t2\t1\n", 2, "non-numeric"),
        ("version 1\n3\tm.map\t32\t32\t32\t1\t2\t2\t1\n", 2, "outside the 32x32 map"),
        ("version 1\n", 1, "no agent lines"),
    ],
)
def test_bad_scenario(text, line, needle):
    with pytest.raises(MapFormatError) as err:
        parse_scenario_text(text, source="bad.scen")
    assert err.value.line == line and needle in str(err.value)


def test_scenario_roundtrip(tmp_path: Path):
    scen = parse_scenario_text(SCEN_TEXT)
    save_scenario(scen, tmp_path / "s.scen")
    again = load_scenario(tmp_path / "s.scen")
    np.testing.assert_array_equal(again.starts, scen.starts)
    np.testing.assert_array_equal(again.goals, scen.goals)
    np.testing.assert_allclose(again.optimal_lengths, scen.optimal_lengths)


def test_scenario_check_against_map():
    grid = parse_ascii("..\n.#")
    scen = Scenario("x.map", 2, 2, np.array([[0, 0]]), np.array([[1, 1]]), np.zeros(1), np.zeros(1))
    with pytest.raises(MapFormatError, match=r"agent 0 goal \(row 1, col 1\) is not a free cell"):
        scen.check_against(grid)


def test_real_movingai_files_load(movingai_dir: Path):
    grid = load_map(movingai_dir / "maps" / "random-32-32-10.map")
    assert grid.shape == (32, 32)
    scen = load_scenario(movingai_dir / "scen" / "random-32-32-10-random-1.scen")
    scen.check_against(grid)
    # First line: start x=11, y=6 -> (row 6, col 11).
    np.testing.assert_array_equal(scen.starts[0], [6, 11])
    assert len({tuple(s) for s in scen.starts.tolist()}) == scen.num_agents


def test_ascii_and_grid_basics():
    grid = parse_ascii("""
        .#.
        ...
    """)
    assert grid.shape == (2, 3) and grid.blocked[0, 1] and grid.num_free == 5
    assert grid.to_ascii() == ".#.\n..."
    np.testing.assert_array_equal(
        grid.is_free(np.array([[0, 1], [1, 2], [-1, 0], [2, 0]])), [False, True, False, False]
    )
    assert parse_ascii(".#.\n...") == grid and hash(parse_ascii(".#.\n...")) == hash(grid)
    assert GridMap(np.zeros((2, 3), bool)).content_hash != grid.content_hash
    with pytest.raises(MapFormatError, match="row has 2 cells, expected 3"):
        parse_ascii("...\n..")
    with pytest.raises(ValueError):
        grid.blocked[0, 0] = True  # read-only


def test_repeated_version_line_is_tolerated():
    scen = parse_scenario_text("version 1\n" + SCEN_TEXT)
    assert scen.num_agents == 2


PNG_BYTES = b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\x00\x00\x00\x10"


@pytest.mark.parametrize(("suffix", "loader"), [(".map", load_map), (".scen", load_scenario)])
def test_binary_file_is_named_in_the_error(tmp_path: Path, suffix, loader):
    path = tmp_path / f"picture{suffix}"
    path.write_bytes(PNG_BYTES)
    with pytest.raises(MapFormatError, match="not a text") as err:
        loader(path)
    assert str(path) in str(err.value) and "byte 0x89 at offset 0" in str(err.value)


@pytest.mark.parametrize(
    ("text", "line"),
    [
        ("version 9\n" + SCEN_TEXT.split("\n", 1)[1], 1),
        ("version 1\n" + SCEN_TEXT.split("\n", 1)[1] + "version 2\n", 4),
        ("version\n" + SCEN_TEXT.split("\n", 1)[1], 1),
    ],
)
def test_scenario_version_is_checked(text, line):
    with pytest.raises(MapFormatError, match="version") as err:
        parse_scenario_text(text, source="v.scen")
    assert err.value.line == line and str(err.value).startswith(f"v.scen:{line}:")
    assert parse_scenario_text("version 1.0\n" + SCEN_TEXT.split("\n", 1)[1]).num_agents == 2


DUPLICATES = (
    "version 1\n"
    "0\tm.map\t8\t8\t1\t1\t5\t5\t1\n"
    "\n"  # a blank line: line numbers must still be the file's
    "0\tm.map\t8\t8\t2\t2\t6\t6\t1\n"
    "0\tm.map\t8\t8\t1\t1\t7\t7\t1\n"  # agent 2 starts where agent 0 starts
    "0\tm.map\t8\t8\t3\t3\t6\t6\t1\n"  # agent 3's goal is agent 1's
)


def test_duplicate_starts_or_goals_are_rejected_with_file_and_line():
    scen = parse_scenario_text(DUPLICATES, source="dup.scen")
    assert scen.first(2).num_agents == 2  # the first two agents are a valid instance
    with pytest.raises(MapFormatError, match=r"^dup\.scen:5: agent 2 start \(row 1, col 1\)"):
        scen.first(3)
    with pytest.raises(MapFormatError, match=r"agent 0 \(line 2\)"):
        scen.first(3)
    swapped = DUPLICATES.replace("1\t1\t7\t7", "4\t4\t7\t7")
    with pytest.raises(MapFormatError, match=r"^dup\.scen:6: agent 3 goal \(row 6, col 6\).*agent 1"):
        parse_scenario_text(swapped, source="dup.scen").first(4)
