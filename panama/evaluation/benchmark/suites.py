"""The POGEMA benchmark's suites on disk: which instances exist and under which rules.

A suite folder holds ``maps/<map>.map`` and ``scen/n<N>/<suite-id>__<map>__s<seed>__n<N>.scen``;
every ``.scen`` is one instance of exactly N agents (the instances of different N are drawn
independently, so they are not prefixes of one another). Each suite is run at its own horizon:
128 steps, 256 for the city crops (``movingai``), as the published results were.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from panama.evaluation.benchmark.config import BenchmarkConfig

# suite -> horizon (steps) of the POGEMA benchmark's one-shot MAPF suites, in the order the
# field reports them. The sources/<NN-suite>.yaml configs of a benchmark folder state the same.
POGEMA_SUITES: dict[str, int] = {"random": 128, "mazes": 128, "warehouse": 128, "movingai": 256}
_N_FOLDER = re.compile(r"n(\d+)")


class BenchmarkNotFound(FileNotFoundError):
    """The benchmark folder (or a part the run needs) is not there."""


@dataclass(frozen=True)
class SuiteSlice:
    """The instances of one (suite, N) that a run covers.

    Attributes:
        suite: the suite's name (its folder).
        agents: N.
        horizon: episode length in steps; longer solutions count as failures.
        maps: the suite's ``maps/`` folder.
        scenarios: the ``.scen`` files, in name order (seed numbers compared as numbers).
    """

    suite: str
    agents: int
    horizon: int
    maps: Path
    scenarios: tuple[Path, ...]


def _natural(path: Path) -> tuple[object, ...]:
    return tuple(int(t) if t.isdigit() else t for t in re.split(r"(\d+)", path.name))


def resolve_root(root: str | Path) -> Path:
    """The benchmark folder, or :class:`BenchmarkNotFound` saying what it should hold."""
    path = Path(root).expanduser()
    if not path.is_dir():
        raise BenchmarkNotFound(
            f"benchmark.root={root}: no such folder ({path.resolve()}). It should hold the "
            "POGEMA benchmark's suites (<suite>/maps/*.map, <suite>/scen/n<N>/*.scen) and "
            "published.csv; pass benchmark.root=DIR to use another copy."
        )
    return path


def suite_agents(suite_dir: Path) -> list[int]:
    """The N of a suite folder (its ``scen/n<N>`` folders), ascending."""
    scen = suite_dir / "scen"
    found = [_N_FOLDER.fullmatch(p.name) for p in scen.iterdir()] if scen.is_dir() else []
    return sorted(int(m.group(1)) for m in found if m)


def plan_slices(cfg: BenchmarkConfig, root: Path) -> tuple[list[SuiteSlice], list[str]]:
    """The (suite, N) slices a run covers, and one line per requested (suite, N) skipped.

    Raises:
        ValueError: an unknown suite, or a requested N that no requested suite has.
        BenchmarkNotFound: a requested suite folder is missing or empty.
    """
    suites = cfg.suites or list(POGEMA_SUITES)
    unknown = [s for s in suites if s not in POGEMA_SUITES]
    if unknown:
        raise ValueError(
            f"benchmark.suites: unknown suite(s) {unknown}; expected some of {list(POGEMA_SUITES)}"
        )
    slices: list[SuiteSlice] = []
    skipped: list[str] = []
    offered: set[int] = set()
    for suite in suites:
        folder = root / suite
        have = suite_agents(folder)
        if not have:
            raise BenchmarkNotFound(f"{folder}: no scen/n<N>/ folders (benchmark.root={root})")
        offered.update(have)
        wanted = cfg.agents or have
        skipped += [f"{suite}: no N={n} (it has N={have})" for n in wanted if n not in have]
        for n in (n for n in have if n in wanted):
            files = sorted((folder / "scen" / f"n{n}").glob("*.scen"), key=_natural)
            if cfg.limit is not None:
                files = files[: cfg.limit]
            if not files:
                raise BenchmarkNotFound(f"{folder / 'scen' / f'n{n}'}: no .scen files")
            slices.append(SuiteSlice(suite, n, POGEMA_SUITES[suite], folder / "maps", tuple(files)))
    missing = sorted(set(cfg.agents) - offered)
    if missing:
        raise ValueError(
            f"benchmark.agents: no suite of {suites} has N={missing} (they have N={sorted(offered)})"
        )
    return slices, skipped


__all__ = [
    "POGEMA_SUITES",
    "BenchmarkNotFound",
    "SuiteSlice",
    "plan_slices",
    "resolve_root",
    "suite_agents",
]
