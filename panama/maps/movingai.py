"""MovingAI benchmark formats: ``.map`` grids and ``.scen`` scenario files.

``.scen`` lines give ``x y`` = (col, row); everything returned here is (row, col).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from panama.maps.errors import MapFormatError
from panama.maps.grid import GridMap, check_cells
from panama.maps.instances import first_duplicate

# MovingAI terrain: '.', 'G', 'S' passable; '@', 'O', 'T', 'W' blocked (W = water).
FREE_CHARS = frozenset(".GS")
BLOCKED_CHARS = frozenset("@OTW")
# The one scenario format version MovingAI publishes (some copies write it "1.0").
SCENARIO_VERSIONS = ("1", "1.0")


def read_text_file(path: Path, kind: str) -> str:
    """The file's text as UTF-8; MapFormatError naming the file, the line and the first byte
    that is not text (a binary or mislabelled file), or why it cannot be read."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise MapFormatError(path, None, f"cannot read {kind} file ({exc.strerror})") from exc
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise MapFormatError(
            path,
            line,
            f"not a text {kind} file: byte 0x{data[exc.start]:02x} at offset {exc.start} is not "
            f"UTF-8 (a binary file?)",
        ) from exc


def parse_map_text(text: str, source: str | Path = "<string>", name: str | None = None) -> GridMap:
    """Parse the contents of a MovingAI ``.map`` file."""
    lines = text.splitlines()
    header: dict[str, str] = {}
    idx = 0
    expected = ("type", "height", "width", "map")
    for key in expected:
        while idx < len(lines) and not lines[idx].strip():
            idx += 1
        if idx >= len(lines):
            raise MapFormatError(source, idx + 1, f"unexpected end of file, expected '{key}' line")
        parts = lines[idx].split()
        if not parts or parts[0].lower() != key:
            raise MapFormatError(source, idx + 1, f"expected '{key}' header, got {lines[idx]!r}")
        if key != "map":
            if len(parts) != 2:
                raise MapFormatError(
                    source, idx + 1, f"expected '{key} <value>', got {lines[idx]!r}"
                )
            header[key] = parts[1]
        idx += 1
    if header["type"] != "octile":
        raise MapFormatError(source, 1, f"expected 'type octile', got type {header['type']!r}")
    try:
        height, width = int(header["height"]), int(header["width"])
    except ValueError as exc:
        raise MapFormatError(source, 2, "height and width must be integers") from exc
    if height <= 0 or width <= 0:
        raise MapFormatError(source, 2, f"height and width must be positive, got {height}x{width}")
    try:
        check_cells(height, width)
    except ValueError as exc:
        raise MapFormatError(source, 2, str(exc)) from None
    rows = lines[idx : idx + height]
    if len(rows) < height:
        raise MapFormatError(
            source, idx + len(rows) + 1, f"expected {height} map rows, found {len(rows)}"
        )
    blocked = np.zeros((height, width), dtype=bool)
    for r, row in enumerate(rows):
        row = row.rstrip("\r")
        if len(row) != width:
            raise MapFormatError(
                source, idx + r + 1, f"map row {r} has {len(row)} cells, expected width {width}"
            )
        for c, ch in enumerate(row):
            if ch in BLOCKED_CHARS:
                blocked[r, c] = True
            elif ch not in FREE_CHARS:
                raise MapFormatError(
                    source,
                    idx + r + 1,
                    f"unknown terrain {ch!r} at column {c}; expected one of "
                    f"{''.join(sorted(FREE_CHARS | BLOCKED_CHARS))}",
                )
    extra = [i for i, line in enumerate(lines[idx + height :]) if line.strip()]
    if extra:
        raise MapFormatError(source, idx + height + extra[0] + 1, "extra content after map rows")
    return GridMap(blocked, name=name or Path(str(source)).stem)


def load_map(path: str | Path) -> GridMap:
    """Load a MovingAI ``.map`` file; the map's name is the file stem."""
    path = Path(path)
    return parse_map_text(read_text_file(path, "map"), source=path, name=path.stem)


def map_to_text(grid: GridMap) -> str:
    rows = ["".join("@" if b else "." for b in row) for row in grid.blocked]
    return (
        "\n".join(["type octile", f"height {grid.height}", f"width {grid.width}", "map", *rows])
        + "\n"
    )


def save_map(grid: GridMap, path: str | Path) -> None:
    """Write ``grid`` as a MovingAI ``.map`` ('.' free, '@' blocked)."""
    Path(path).write_text(map_to_text(grid))


@dataclass(frozen=True)
class Scenario:
    """Agents' tasks from a ``.scen`` file, in file order.

    Attributes:
        map_name: the map file named by the scenario (e.g. ``random-32-32-10.map``).
        width, height: the map size the scenario was made for.
        starts: (N, 2) int64 (row, col).
        goals: (N, 2) int64 (row, col).
        optimal_lengths: (N,) float64, octile single-agent lengths (not 4-connected).
        buckets: (N,) int64.
        source: the file (or ``<string>``) errors name.
        lines: (N,) int64 1-based line of each agent in ``source`` (None: agent i on line
            i + 2, right after the version line).
    """

    map_name: str
    width: int
    height: int
    starts: np.ndarray
    goals: np.ndarray
    optimal_lengths: np.ndarray
    buckets: np.ndarray
    source: str = "<scenario>"
    lines: np.ndarray | None = None

    @property
    def num_agents(self) -> int:
        return int(self.starts.shape[0])

    def line_of(self, agent: int) -> int:
        """The 1-based line of ``agent`` in the source file."""
        return int(self.lines[agent]) if self.lines is not None else agent + 2

    def first(self, n: int) -> Scenario:
        """The instance with the first ``n`` agents (the MovingAI convention).

        Raises MapFormatError (file:line) when two of them share a start or a goal: the env
        would put two agents on one cell, and a planner would be blamed for the instance.
        """
        if n > self.num_agents:
            raise ValueError(f"{self.source} has {self.num_agents} agents, {n} were requested")
        part = Scenario(
            self.map_name,
            self.width,
            self.height,
            self.starts[:n],
            self.goals[:n],
            self.optimal_lengths[:n],
            self.buckets[:n],
            self.source,
            None if self.lines is None else self.lines[:n],
        )
        part.check_distinct()
        return part

    def check_distinct(self) -> None:
        """Raise MapFormatError (file:line of the later agent) if two agents share a start or
        two share a goal."""
        for kind, pts in (("start", self.starts), ("goal", self.goals)):
            pair = first_duplicate(pts)
            if pair is not None:
                i, j = pair
                raise MapFormatError(
                    self.source,
                    self.line_of(j),
                    f"agent {j} {kind} (row {pts[j, 0]}, col {pts[j, 1]}) is also the {kind} of "
                    f"agent {i} (line {self.line_of(i)}): agents need distinct {kind}s",
                )

    def check_map_file(self, map_path: str | Path, setting: str = "map") -> None:
        """Raise MapFormatError (file:line of the first agent) unless ``map_path`` is the map
        the scenario's map column names: another map of the same size runs, wrongly, as long
        as the starts and goals happen to be free cells of it."""
        name = Path(map_path).name
        if name != self.map_name:
            raise MapFormatError(
                self.source,
                self.line_of(0) if len(self.starts) else None,
                f"the scenario is for map {self.map_name!r}, but {setting}={map_path} is "
                f"{name!r}: give the map it names ({setting}=<path to {self.map_name}> or a "
                f"folder holding it), or fix the scenario's map column",
            )

    def check_against(self, grid: GridMap) -> None:
        """Raise MapFormatError unless every start and goal is a free cell of ``grid``."""
        if (grid.height, grid.width) != (self.height, self.width):
            raise MapFormatError(
                self.source,
                None,
                f"scenario is for a {self.width}x{self.height} map, {grid.name} is "
                f"{grid.width}x{grid.height}",
            )
        for kind, pts in (("start", self.starts), ("goal", self.goals)):
            bad = np.flatnonzero(~grid.is_free(pts))
            if bad.size:
                i = int(bad[0])
                raise MapFormatError(
                    self.source,
                    self.line_of(i),
                    f"agent {i} {kind} (row {pts[i, 0]}, col {pts[i, 1]}) "
                    f"is not a free cell of {grid.name}",
                )


def _check_version(line: str, source: str | Path, lineno: int) -> None:
    parts = line.split()
    if len(parts) != 2 or parts[0].lower() != "version":
        raise MapFormatError(source, lineno, f"expected a 'version 1' line, got {line!r}")
    if parts[1] not in SCENARIO_VERSIONS:
        raise MapFormatError(
            source, lineno, f"unsupported scenario version {parts[1]!r}; panama reads version 1"
        )


def parse_scenario_text(text: str, source: str | Path = "<string>") -> Scenario:
    """Parse a ``.scen`` file: a 'version 1' line, then 9 tab-separated fields per agent."""
    lines = text.splitlines()
    if not lines or not lines[0].lower().startswith("version"):
        raise MapFormatError(source, 1, "expected a 'version 1' first line")
    _check_version(lines[0], source, 1)
    rows: list[tuple[int, str, int, int, int, int, int, int, float]] = []
    linenos: list[int] = []
    for lineno, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        # Some published copies repeat the version line; it carries no task.
        if line.lower().startswith("version"):
            _check_version(line, source, lineno)
            continue
        parts = line.split("\t") if "\t" in line else line.split()
        if len(parts) != 9:
            raise MapFormatError(
                source,
                lineno,
                f"expected 9 fields (bucket, map, width, height, start x, start y, "
                f"goal x, goal y, optimal length), got {len(parts)}",
            )
        try:
            ints = [int(parts[i]) for i in (0, 2, 3, 4, 5, 6, 7)]
            opt = float(parts[8])
        except ValueError as exc:
            raise MapFormatError(source, lineno, f"non-numeric field: {exc}") from exc
        b, w, h, sx, sy, gx, gy = ints
        for label, x, y in (("start", sx, sy), ("goal", gx, gy)):
            if not (0 <= x < w and 0 <= y < h):
                raise MapFormatError(
                    source, lineno, f"{label} ({x}, {y}) lies outside the {w}x{h} map"
                )
        rows.append((b, parts[1].strip(), w, h, sx, sy, gx, gy, opt))
        linenos.append(lineno)
    if not rows:
        raise MapFormatError(source, len(lines), "scenario has no agent lines")
    names = {r[1] for r in rows}
    sizes = {(r[2], r[3]) for r in rows}
    if len(names) != 1 or len(sizes) != 1:
        raise MapFormatError(source, None, f"lines disagree on map name/size: {names} {sizes}")
    arr = np.array([[r[5], r[4], r[7], r[6]] for r in rows], dtype=np.int64)
    return Scenario(
        map_name=rows[0][1],
        width=rows[0][2],
        height=rows[0][3],
        starts=arr[:, 0:2].copy(),
        goals=arr[:, 2:4].copy(),
        optimal_lengths=np.array([r[8] for r in rows], dtype=np.float64),
        buckets=np.array([r[0] for r in rows], dtype=np.int64),
        source=str(source),
        lines=np.array(linenos, dtype=np.int64),
    )


def load_scenario(path: str | Path) -> Scenario:
    """Load a MovingAI ``.scen`` file; starts and goals come back as (row, col)."""
    path = Path(path)
    return parse_scenario_text(read_text_file(path, "scenario"), source=path)


def save_scenario(scen: Scenario, path: str | Path) -> None:
    """Write ``scen`` in MovingAI format (x = col, y = row)."""
    lines = ["version 1"]
    for i in range(scen.num_agents):
        (sr, sc), (gr, gc) = scen.starts[i], scen.goals[i]
        lines.append(
            f"{scen.buckets[i]}\t{scen.map_name}\t{scen.width}\t{scen.height}\t"
            f"{sc}\t{sr}\t{gc}\t{gr}\t{scen.optimal_lengths[i]:.8f}"
        )
    Path(path).write_text("\n".join(lines) + "\n")


def find_map_for(scen_path: str | Path, scen: Scenario) -> Path | None:
    """Look for the scenario's map next to it or in a sibling ``maps/`` folder."""
    scen_path = Path(scen_path)
    for folder in (scen_path.parent, scen_path.parent.parent, scen_path.parent.parent.parent):
        for cand in (folder / scen.map_name, folder / "maps" / scen.map_name):
            if cand.is_file():
                return cand
    return None
