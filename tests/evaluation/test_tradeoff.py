"""The paired network trade-off: only runs both policies solved, ratios of sums, the bound."""

from __future__ import annotations

import math

from panama.evaluation.tradeoff import paired_tradeoff
from panama.evaluation.types import ResultRow

BASE = ResultRow(map="w", scenario="s", agents=8, policy="a", network=True, seed=0, solved=True,
                 valid=True, reached=True, makespan=100.0, sum_of_costs=500.0, isr=1.0, steps=100,
                 soc_lower_bound=400, wall_s=1.0, step_wall_s=0.01, first_solution_s=math.nan,
                 mean_sinr_db=5.0, min_sinr_db=-10.0, blackout_steps=40.0, violations=0,
                 error="", instance="s/n8")


def row(policy: str, instance: str, makespan: float, blackout: float, solved: bool = True,
        **kw) -> ResultRow:
    return ResultRow(**{**BASE.__dict__, "policy": policy, "instance": instance,
                        "makespan": makespan, "blackout_steps": blackout, "solved": solved, **kw})


def test_pairs_only_the_runs_both_solved():
    rows = [
        row("off", "i1", 100, 40), row("net", "i1", 105, 20),
        row("off", "i2", 200, 60), row("net", "i2", 230, 10),
        row("off", "i3", 300, 90), row("net", "i3", 999, 0, solved=False),  # net failed i3
        row("off", "i4", 50, 5, solved=False), row("net", "i4", 60, 1),  # off failed i4
        row("net", "i1", 10, 0, agents=16),  # another N
        row("net", "i1", 10, 0, map="other"),  # another map
    ]
    t = paired_tradeoff(rows, "off", "net", "w", 8, bound={"i1": 10.0, "i2": 0.0, "i3": 7.0})
    assert t.pairs == 2
    assert (t.blackout_reference, t.blackout_candidate) == (100, 30)
    assert (t.makespan_reference, t.makespan_candidate) == (300, 335)
    assert t.blackout_ratio == 0.3 and math.isclose(t.makespan_ratio, 335 / 300)
    assert t.blackout_bound == 10.0  # i1 + i2 only: the pairs' instances
    assert math.isclose(t.avoidable_cut, 70 / 90)  # 70 of the 90 avoidable steps removed


def test_no_pairs_or_no_bound_give_nan_not_a_number_that_looks_measured():
    rows = [row("off", "i1", 100, 40), row("net", "i1", 100, 40, solved=False)]
    t = paired_tradeoff(rows, "off", "net", "w", 8)
    assert t.pairs == 0 and math.isnan(t.blackout_ratio) and math.isnan(t.makespan_ratio)
    both = paired_tradeoff([row("off", "i1", 100, 40), row("net", "i1", 100, 40)], "off", "net",
                           "w", 8, bound={"other": 1.0})
    assert both.pairs == 1 and both.blackout_ratio == 1.0 and math.isnan(both.blackout_bound)
