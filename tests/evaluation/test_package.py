"""The package's public surface: lazy entry points, and an import that compiles nothing."""

from __future__ import annotations

import subprocess
import sys

import panama.evaluation as ev


def test_runner_entry_points_are_loaded_on_first_use():
    from panama.evaluation import reports, runner

    assert ev.run_evaluation is runner.run_evaluation and ev.EvalRun is runner.EvalRun
    assert ev.read_csv is reports.read_csv and ev.summarize is reports.summarize
    for name in ev.__all__:
        assert getattr(ev, name) is not None, name


def test_planner_names_are_mapf_s_alone():
    # the registry is the one list of planners: evaluation re-exports none of mapf's names
    assert not hasattr(ev, "get_planner") and not hasattr(ev, "plan_lacam")


def test_importing_the_package_loads_no_planner_runner_or_torch():
    code = (
        "import sys, panama.evaluation as ev\n"
        "heavy = ['panama.mapf.pibt_kernels', 'panama.mapf.pibt',\n"
        "         'panama.mapf.lacam', 'panama.evaluation.runner', 'torch']\n"
        "print([m for m in heavy if m in sys.modules])\n"
        "ev.run_evaluation\n"
        "print([m for m in heavy if m in sys.modules])\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    ).stdout.splitlines()
    assert out == ["[]", "['panama.evaluation.runner']"]
