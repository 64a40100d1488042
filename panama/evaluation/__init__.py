"""Evaluation: run policies (planners, random, checkpoints) on instances, check every solution,
and write results, summaries, plots and animations.

The planners, the checker and the paths file are :mod:`panama.mapf`'s (import them from there).
Importing this package is cheap: the runner's entry points (``run_evaluation``, ``EvalConfig``,
``summarize``, ...) load on first use.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # what __getattr__ loads on first use, for type checkers and IDEs
    from panama.evaluation.config import EvalConfig
    from panama.evaluation.reports import read_csv, summarize
    from panama.evaluation.runner import run_evaluation
    from panama.evaluation.types import EvalRun

# name -> module, imported on first access (the runner's dependencies).
_ON_FIRST_USE = {
    "EvalConfig": "panama.evaluation.config",
    "EvalRun": "panama.evaluation.types",
    "run_evaluation": "panama.evaluation.runner",
    "read_csv": "panama.evaluation.reports",
    "summarize": "panama.evaluation.reports",
}


def __getattr__(name: str) -> Any:
    if name in _ON_FIRST_USE:
        return getattr(importlib.import_module(_ON_FIRST_USE[name]), name)
    raise AttributeError(f"module 'panama.evaluation' has no attribute {name!r}")


__all__ = ["EvalConfig", "EvalRun", "read_csv", "run_evaluation", "summarize"]
