"""benchmarks/soak_env.py: its rule checks catch each kind of violation, and a short soak of the
real env (network on, random and greedy actions) finds none."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import torch

REPO = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("soak_env", REPO / "benchmarks" / "soak_env.py")
soak_env = sys.modules["soak_env"] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(soak_env)

W = 4  # a 4x4 map, flat cells row * 4 + col; cell 5 = (1, 1) is an obstacle
BLOCKED = torch.zeros(1, 16, dtype=torch.bool)
BLOCKED[0, 5] = True
STAY, UP, DOWN, LEFT, RIGHT = range(5)


def _check(before, after, action, rank):
    t = lambda x: torch.tensor([x])  # noqa: E731
    return soak_env.check_step(t(before), t(after), t(action), t(rank), BLOCKED, W)


def test_each_rule_is_checked():
    ok = _check([0, 2], [1, 3], [RIGHT, RIGHT], [0, 1])
    assert sum(ok.values()) == 0
    assert _check([0, 2], [1, 1], [RIGHT, LEFT], [0, 1])["vertex"] == 2
    assert _check([0, 1], [1, 0], [RIGHT, LEFT], [0, 1])["swap"] == 2
    assert _check([4, 0], [5, 0], [RIGHT, STAY], [0, 1])["obstacle"] == 1
    assert _check([0, 2], [8, 2], [RIGHT, STAY], [0, 1])["move"] == 1  # two cells down
    # agents 0 and 1 both head for cell 1; agent 1 (rank 0, higher) must get it
    assert _check([0, 2], [1, 2], [RIGHT, LEFT], [1, 0])["priority"] == 1
    fair = _check([0, 2], [0, 1], [RIGHT, LEFT], [1, 0])
    assert fair["priority"] == 0 and fair["contested"] == 2
    # a bump into the obstacle or the map edge is a stay, not an illegal move
    assert sum(_check([4, 0], [4, 0], [RIGHT, UP], [0, 1]).values()) == 0  # bumps: no movers


def test_short_soak_finds_no_violation(capsys):
    rc = soak_env.main(["--families", "empty-8-8,random-16-16-20", "--agent-steps", "4000",
                        "--agents", "6", "--batch", "8"])
    out = capsys.readouterr().out.splitlines()
    assert rc == 0 and out[-1] == "violations: none"
    rows = [line.split() for line in out[1:-1]]
    assert [(r[0], r[1]) for r in rows] == [
        ("empty-8-8", "random"), ("empty-8-8", "greedy"),
        ("random-16-16-20", "random"), ("random-16-16-20", "greedy"),
    ]
    assert all(int(r[2]) >= 2000 and r[3:8] == ["0"] * 5 for r in rows)
    assert sum(int(r[8]) for r in rows if r[1] == "greedy") > 0  # the priority rule was tested
