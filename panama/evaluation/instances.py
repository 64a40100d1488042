"""Evaluation instances: MovingAI scenario slices or seeded generated instances.

An :class:`Instance` is small and picklable (the map travels as a source string + seed and is
rebuilt, cached, in each worker process), so it can go into a job spec for a spawned worker.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from panama.maps import (
    GridMap,
    Scenario,
    cached_map,
    find_map_for,
    load_scenario,
    sample_instance,
)
from panama.maps.grid import as_blocked


@dataclass(frozen=True)
class Instance:
    """One MAPF instance.

    Attributes:
        map_name: the map's name (file stem or family name), the ``map`` column.
        map_source: a ``.map`` path or a family name, as ``make_map`` takes it.
        map_seed: seed for ``make_map`` (ignored for ``.map`` files).
        scenario: scenario file stem, or ``<family>-gen-<k>`` for generated instances.
        starts: (N, 2) int64 (row, col).
        goals: (N, 2) int64 (row, col).
    """

    map_name: str
    map_source: str
    map_seed: int
    scenario: str
    starts: np.ndarray  # (N, 2) int64
    goals: np.ndarray  # (N, 2) int64

    @property
    def num_agents(self) -> int:
        return int(self.starts.shape[0])

    @property
    def key(self) -> str:
        """Stable identifier: ``<scenario>/n<N>``."""
        return f"{self.scenario}/n{self.num_agents}"

    def grid(self) -> GridMap:
        return cached_map(self.map_source, self.map_seed)


def _natural_key(path: Path) -> tuple[object, ...]:
    return tuple(int(t) if t.isdigit() else t for t in re.split(r"(\d+)", path.name))


def find_scenarios(entries: Iterable[str | Path]) -> list[Path]:
    """``.scen`` files named directly or found (recursively) in the given folders, in order."""
    found: list[Path] = []
    for entry in entries:
        path = Path(entry).expanduser()
        if path.is_dir():
            files = sorted(path.rglob("*.scen"), key=_natural_key)
            if not files:
                raise FileNotFoundError(f"no .scen files under {path}")
            found.extend(files)
        elif path.is_file():
            found.append(path)
        else:
            raise FileNotFoundError(f"scenario path {path} does not exist")
    return list(dict.fromkeys(found))


def _map_for(scen_path: Path, scen: Scenario, explicit: str | None) -> Path:
    if explicit is not None:
        explicit_path = Path(explicit).expanduser()
        if explicit_path.is_dir():
            explicit_path = explicit_path / scen.map_name
        if not explicit_path.is_file():
            raise FileNotFoundError(f"map {explicit_path} (for {scen_path.name}) does not exist")
        scen.check_map_file(explicit_path)
        return explicit_path
    found = find_map_for(scen_path, scen)
    if found is None:
        raise FileNotFoundError(
            f"{scen.map_name} (named by {scen_path}) was not found next to it or in a maps/ "
            "folder; pass map=/path/to/the.map"
        )
    return found


def scenario_instances(
    entries: Iterable[str | Path],
    agents: Iterable[int],
    *,
    map_path: str | None = None,
    limit_per_map: int | None = None,
) -> list[Instance]:
    """The first N agents of each scenario, for every N in ``agents`` (order: N, then file).

    Scenarios with fewer than N agents are skipped for that N. ``map_path`` (a file or folder)
    overrides the map lookup next to each scenario.
    """
    loaded = []
    for scen_path, scen in _selected(entries, limit_per_map):
        grid_path = _map_for(scen_path, scen, map_path)
        grid = cached_map(str(grid_path))
        scen.check_against(grid)
        loaded.append((scen_path, scen, grid_path, grid))
    out: list[Instance] = []
    for n in agents:
        for scen_path, scen, grid_path, grid in loaded:
            if scen.num_agents < n:
                continue
            part = scen.first(n)
            out.append(
                Instance(
                    grid.name,
                    str(grid_path),
                    0,
                    scen_path.stem,
                    part.starts.astype(np.int64),
                    part.goals.astype(np.int64),
                )
            )
    return out


def _selected(entries: Iterable[str | Path], limit_per_map: int | None
              ) -> Iterator[tuple[Path, Scenario]]:
    """The scenario files in order, at most ``limit_per_map`` per map."""
    per_map: dict[str, int] = {}
    for scen_path in find_scenarios(entries):
        scen = load_scenario(scen_path)
        if limit_per_map is not None and per_map.get(scen.map_name, 0) >= limit_per_map:
            continue
        per_map[scen.map_name] = per_map.get(scen.map_name, 0) + 1
        yield scen_path, scen


def scenario_sizes(entries: Iterable[str | Path], *, limit_per_map: int | None = None
                   ) -> dict[str, int]:
    """Agents per scenario file (by file name) of the files ``scenario_instances`` reads."""
    return {path.name: scen.num_agents for path, scen in _selected(entries, limit_per_map)}


def unserved_counts(agents: Iterable[int], instances: Iterable[Instance]) -> list[int]:
    """The requested agent counts that no instance has (every scenario is smaller)."""
    served = {inst.num_agents for inst in instances}
    return [n for n in dict.fromkeys(agents) if n not in served]


def describe_sizes(sizes: dict[str, int], shown: int = 10) -> str:
    """``a.scen: 3 agents, b.scen: 5 agents and 12 more (largest 40)``."""
    items = [f"{name}: {n} agents" for name, n in sizes.items()]
    text = ", ".join(items[:shown])
    if len(items) > shown:
        text += f" and {len(items) - shown} more (largest {max(sizes.values())})"
    return text or "none"


def generated_instances(
    family: str, agents: Iterable[int], *, count: int, seed: int = 0, swap_fraction: float = 1.0
) -> list[Instance]:
    """``count`` seeded instances per N on fresh maps of ``family`` (map ``k`` uses seed+k).

    Starts and goals come from ``panama.maps.sample_instance`` with a generator seeded by
    ``(seed, k, N)``, so adding an agent count does not change the other instances.
    """
    out: list[Instance] = []
    name = Path(family).stem if family.endswith(".map") else family
    for n in agents:
        for k in range(count):
            grid = cached_map(family, seed + k)
            rng = np.random.default_rng([seed, k, n])
            starts, goals = sample_instance(grid, n, rng, swap_fraction=swap_fraction)
            out.append(Instance(name, family, seed + k, f"{name}-gen-{seed + k}", starts, goals))
    return out


def blocked_of(instance: Instance) -> np.ndarray:
    """(H, W) bool obstacle array of the instance's map."""
    return as_blocked(instance.grid())


__all__ = [
    "Instance",
    "blocked_of",
    "describe_sizes",
    "find_scenarios",
    "generated_instances",
    "scenario_instances",
    "scenario_sizes",
    "unserved_counts",
]
