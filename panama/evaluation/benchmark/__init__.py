"""Benchmarks with published per-instance results (the POGEMA benchmark's suites).

``python -m panama.evaluate benchmark=pogema`` runs any policies on a benchmark folder's
instances at each suite's horizon through the usual evaluation (checked, journaled, resumable)
and compares them, instance by instance, with the published solvers. The pieces, in the order
a run uses them: :mod:`.config` (what to run), :mod:`.suites` (the folder's layout and
horizons), :mod:`.published` (the published results), :mod:`.run` (``run_benchmark``),
:mod:`.compare` (the metrics), :mod:`.tables` (markdown). This package imports only the config,
so ``EvalConfig`` can hold one without loading the runner.
"""

from __future__ import annotations

from panama.evaluation.benchmark.config import DEFAULT_ROOT, BenchmarkConfig

__all__ = ["DEFAULT_ROOT", "BenchmarkConfig"]
