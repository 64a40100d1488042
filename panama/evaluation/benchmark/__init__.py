"""Benchmarks with published per-instance results (the POGEMA benchmark's suites).

``python -m panama.evaluate benchmark=pogema`` runs any policies on a benchmark folder's
instances at each suite's horizon through the usual evaluation (checked, journaled, resumable)
and compares them, instance by instance, with the published solvers (:mod:`.compare`).
The runner (:func:`run_benchmark`) is imported lazily: the config alone needs no torch.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from panama.evaluation.benchmark.config import DEFAULT_ROOT, BenchmarkConfig

if TYPE_CHECKING:
    from panama.evaluation.benchmark.run import BenchmarkRun


def run_benchmark(cfg: Any, out_dir: Any) -> BenchmarkRun:
    """See :func:`panama.evaluation.benchmark.run.run_benchmark`."""
    from panama.evaluation.benchmark.run import run_benchmark as run

    return run(cfg, out_dir)


__all__ = ["DEFAULT_ROOT", "BenchmarkConfig", "run_benchmark"]
