"""panama.mapf's public surface: one object per name, planners by name through the registry, and
an import that compiles nothing."""

from __future__ import annotations

import subprocess
import sys

import panama.mapf as mapf


def test_names_are_the_modules_objects_and_planners_come_from_the_registry():
    from panama.mapf import checker, lacam, pibt, registry, solutions, types

    assert mapf.get_planner("lacam") is lacam.plan_lacam
    assert mapf.get_planner("pibt_swap_env") is pibt.plan_pibt_swap_env
    assert mapf.get_planner is registry.get_planner and mapf.load_paths is solutions.load_paths
    assert (
        mapf.validate_solution is checker.validate_solution and mapf.PlanResult is types.PlanResult
    )
    for name in mapf.__all__:
        assert getattr(mapf, name) is not None, name


def test_importing_mapf_loads_no_kernel_env_or_torch():
    code = (
        "import sys, panama.mapf as m\n"
        "heavy = ['panama.mapf.pibt_kernels', 'panama.mapf.pibt', 'panama.mapf.lacam',\n"
        "         'panama.env', 'panama.evaluation', 'panama.training', 'torch']\n"
        "print([x for x in heavy if x in sys.modules])\n"
        "m.get_planner('pibt')\n"
        "print([x for x in heavy if x in sys.modules])\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    ).stdout.splitlines()
    assert out == ["[]", "['panama.mapf.pibt_kernels', 'panama.mapf.pibt']"]
