"""A trade-off panel: entry names from their knobs, the common instance set, the means on it,
the figure, and the page block two scripts share."""

from __future__ import annotations

import math

import pytest
from test_tradeoff import row  # the same hand-built rows

from panama.evaluation.reports import kept_block, splice_block
from panama.evaluation.tradeoff_sweep import DRAWN_SHARE, common_keys, points, tagged


def test_entry_names_say_which_knob_is_set():
    assert tagged("panama_cs", False).name == "panama_cs"
    assert tagged("panama_cs", False, shield=2).name == "panama_cs@c2"
    net = tagged("panama_net_cs", True, env=0)
    assert (net.name, net.blackout_cost, net.shield_blackout_cost) == ("panama_net_cs@e0", 0, 0)
    both = tagged("panama_net_cs", True, env=1, shield=2)
    assert (both.name, both.curve) == ("panama_net_cs@e1s2", "panama_net_cs")
    assert tagged("panama_net", True).blackout_cost is None  # the policy's own


def test_common_set_ignores_entries_that_solve_too_little():
    assert DRAWN_SHARE == 0.8
    rows = []
    for i in range(5):
        rows.append(row("a", f"i{i}", 100 + i, 10))  # solves all 5
        rows.append(row("b", f"i{i}", 110 + i, 4, solved=i != 4))  # 4/5 = 0.8: drawn
        rows.append(row("raw", f"i{i}", 90, 0, solved=i == 0))  # 1/5: not drawn
    keys, drawn = common_keys(rows)
    assert drawn == ["a", "b"]
    assert keys == {(f"i{i}", 0) for i in range(4)}
    pts, common = points(rows, "w", 8)
    assert common == keys
    by = {p.entry: p for p in pts}
    assert by["a"].makespan == pytest.approx((100 + 101 + 102 + 103) / 4)
    assert (by["a"].blackout, by["b"].blackout, by["a"].sinr_db) == (10, 4, 5.0)
    assert (by["raw"].solved, by["raw"].runs) == (1, 5) and math.isnan(by["raw"].makespan)
    assert points(rows, "w", 16) == ([], set())  # another N: nothing


def test_splice_replaces_only_its_own_block_and_appends_when_absent():
    page = "# Results\n\ntable\n"
    once = splice_block(page, "tradeoff", "## T\nv1")
    assert once == "# Results\n\ntable\n\n<!-- tradeoff:begin -->\n## T\nv1\n<!-- tradeoff:end -->\n"
    twice = splice_block(once + "after\n", "tradeoff", "## T\nv2")
    assert twice == ("# Results\n\ntable\n\n<!-- tradeoff:begin -->\n## T\nv2\n"
                     "<!-- tradeoff:end -->\nafter\n")
    assert kept_block(twice, "tradeoff") == "<!-- tradeoff:begin -->\n## T\nv2\n<!-- tradeoff:end -->"
    assert kept_block(page, "tradeoff") == "" and kept_block(twice, "other") == ""
    assert splice_block("", "x", "b") == "<!-- x:begin -->\nb\n<!-- x:end -->\n"


def test_figure_draws_every_n(tmp_path):
    from panama.viz.tradeoff import plot_tradeoff

    rows = [row("panama_cs", "i0", 100, 10), row("panama_cs@c2", "i0", 104, 2),
            row("lacam_net", "i0", 99, 8)]
    pts, keys = points(rows, "w", 8)
    file = plot_tradeoff({8: (pts, len(keys), 1.5), 16: ([], 0, math.nan)}, "t",
                         tmp_path / "f.png")
    assert file.is_file() and file.stat().st_size > 10_000


def test_frontier_keeps_the_settings_no_other_beats_on_both_axes():
    from panama.viz.tradeoff import _frontier

    xs, ys = [200.0, 180.0, 190.0, 185.0], [10.0, 50.0, 20.0, 60.0]
    assert _frontier(xs, ys, -1) == [(180.0, 50.0), (190.0, 20.0), (200.0, 10.0)]  # blackouts
    assert _frontier(xs, ys, 1) == [(180.0, 50.0), (185.0, 60.0)]  # SINR: higher is better
