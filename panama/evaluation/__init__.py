"""Evaluation: run policies (planners, random, checkpoints) on instances, check every solution,
and write results, summaries, plots and animations.

The planners, the checker and the paths file are :mod:`panama.mapf`'s (import them from there).
Importing this package is cheap: the runner's entry points (``run_evaluation``, ``EvalConfig``,
``summarize``, ...) load on first use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from panama.utils.lazy import lazy_attributes

if TYPE_CHECKING:  # what __getattr__ loads on first use, for type checkers and IDEs
    from panama.evaluation.config import EvalConfig
    from panama.evaluation.reports import read_csv, summarize
    from panama.evaluation.runner import run_evaluation
    from panama.evaluation.types import EvalRun

# imported on first access (the runner's dependencies)
__getattr__ = lazy_attributes(
    __name__,
    "panama.evaluation.config:EvalConfig",
    "panama.evaluation.types:EvalRun",
    "panama.evaluation.runner:run_evaluation",
    "panama.evaluation.reports:read_csv",
    "panama.evaluation.reports:summarize",
)


__all__ = ["EvalConfig", "EvalRun", "read_csv", "run_evaluation", "summarize"]
