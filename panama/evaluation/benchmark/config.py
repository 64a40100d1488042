"""What ``benchmark=pogema`` selects: which suites of a benchmark folder, which N, how many.

Only values live here (no evaluation import), so :class:`panama.evaluation.config.EvalConfig`
can hold a :class:`BenchmarkConfig` without importing the runner.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from panama.utils.validate import require_int

DEFAULT_ROOT = "../shared/pogema-benchmark"


def _as_list(value: Any) -> list[Any]:
    if value is None:
        return []
    if isinstance(value, str | int):
        return [value]
    return list(value)


@dataclass
class BenchmarkConfig:
    """A suite-based benchmark with published per-instance results.

    Attributes:
        name: the benchmark's layout; ``pogema`` (the POGEMA benchmark's four suites of
            one-shot instances, :data:`panama.evaluation.benchmark.suites.POGEMA_SUITES`).
        suites: the suites to run, in this order (``random``, ``mazes``, ``warehouse``,
            ``movingai``); empty = all of them.
        agents: the agent counts N to run; a suite runs those of its own N that are listed
            (the others are reported as skipped); empty = every N of every suite.
        limit: at most this many instances per (suite, N), the first in name order, for quick
            runs; ``None`` = all (64 per (suite, N) in the shared half of the benchmark).
        root: the benchmark folder: ``<suite>/maps/*.map``, ``<suite>/scen/n<N>/*.scen`` (each
            file one instance of exactly N agents) and ``published.csv``. Relative paths are
            taken from the current directory; the default is the team's shared copy beside
            the repository.
    """

    name: str = "pogema"
    suites: Any = None
    agents: Any = None
    limit: int | None = None
    root: str = DEFAULT_ROOT

    def __post_init__(self) -> None:
        if self.name != "pogema":
            raise ValueError(f"benchmark.name must be 'pogema', got {self.name!r}")
        self.suites = [str(s) for s in _as_list(self.suites)]
        try:
            self.agents = [int(n) for n in _as_list(self.agents)]
        except (TypeError, ValueError):
            raise ValueError(
                f"benchmark.agents must list agent counts (ints), got {self.agents!r}"
            ) from None
        for n in self.agents:
            require_int("benchmark.agents", n, 1)
        if self.limit is not None:
            require_int("benchmark.limit", self.limit, 1)
        self.root = str(self.root)


__all__ = ["DEFAULT_ROOT", "BenchmarkConfig"]
