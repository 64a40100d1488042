"""The published per-instance results of a benchmark folder (``published.csv``).

One row per (instance, algorithm): ``suite, map, seed, agents, algorithm, scenario`` (the
``.scen`` file's stem, the join key), ``CSR, ISR, SoC, makespan, runtime_s``. A bad cell is
refused with its file, line and column, so a hand-edited file cannot skew a table silently.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

COLUMNS = (
    "suite",
    "map",
    "seed",
    "agents",
    "algorithm",
    "scenario",
    "CSR",
    "ISR",
    "SoC",
    "makespan",
    "runtime_s",
)
REFERENCE = "LaCAM"  # the solver SoC ratios are taken against (lacam3, as the field does)


@dataclass(frozen=True)
class PublishedResult:
    """One published episode: ``solved`` is CSR = 1 (every agent on its goal in time)."""

    suite: str
    scenario: str
    agents: int
    algorithm: str
    solved: bool
    isr: float
    soc: float
    makespan: float
    runtime_s: float


def _number(file: Path, line: int, column: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValueError(
            f"{file}:{line}: column {column!r} must be a number, got {text!r}"
        ) from None
    if math.isnan(value):
        raise ValueError(f"{file}:{line}: column {column!r} is NaN")
    return value


def read_published(file: str | Path) -> list[PublishedResult]:
    """Every row of ``published.csv``; ValueError naming the file, line and column otherwise."""
    file = Path(file)
    if not file.is_file():
        raise FileNotFoundError(f"{file}: no published results (the benchmark folder needs it)")
    out: list[PublishedResult] = []
    with open(file, newline="") as fh:
        reader = csv.DictReader(fh)
        missing = [c for c in COLUMNS if c not in (reader.fieldnames or [])]
        if missing:
            raise ValueError(
                f"{file}:1: header lacks column(s) {missing}; expected {list(COLUMNS)}"
            )
        for line, rec in enumerate(reader, start=2):
            csr = _number(file, line, "CSR", rec["CSR"])
            if csr not in (0.0, 1.0):
                raise ValueError(f"{file}:{line}: column 'CSR' must be 0 or 1, got {rec['CSR']!r}")
            agents = _number(file, line, "agents", rec["agents"])
            if agents != int(agents) or agents < 1:
                raise ValueError(f"{file}:{line}: column 'agents' must be a count, got {agents}")
            out.append(
                PublishedResult(
                    suite=rec["suite"],
                    scenario=rec["scenario"],
                    agents=int(agents),
                    algorithm=rec["algorithm"],
                    solved=csr == 1.0,
                    isr=_number(file, line, "ISR", rec["ISR"]),
                    soc=_number(file, line, "SoC", rec["SoC"]),
                    makespan=_number(file, line, "makespan", rec["makespan"]),
                    runtime_s=_number(file, line, "runtime_s", rec["runtime_s"]),
                )
            )
    return out


def algorithms(results: list[PublishedResult]) -> list[str]:
    """The published algorithms, the reference first, then in the file's order."""
    names = list(dict.fromkeys(r.algorithm for r in results))
    return sorted(names, key=lambda a: a != REFERENCE)


__all__ = ["COLUMNS", "REFERENCE", "PublishedResult", "algorithms", "read_published"]
