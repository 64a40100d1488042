"""The shielded-policy expert: the same paths the evaluation's ``panama_cs`` takes on the same
instance, a checked solution, its labels cached under its weights, and a clear refusal."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from panama.env import EnvConfig
from panama.evaluation.instances import Instance
from panama.evaluation.rollout import run_env_policy
from panama.evaluation.types import PolicySpec, Settings
from panama.mapf.checker import validate_solution
from panama.mapf.registry import available_planners, get_planner
from panama.maps import make_map
from panama.training.imitation.collect import label_key
from panama.training.imitation.policy_expert import EXPERTS, expert_weights
from panama.training.imitation.sources import SourceConfig


def _instance(n: int = 8) -> tuple[Instance, np.ndarray, np.ndarray]:
    grid = make_map("random-20-20-10", seed=4)
    free = np.argwhere(~grid.blocked)
    pick = np.random.default_rng(2).choice(len(free), 2 * n, replace=False)
    starts, goals = free[pick[:n]], free[pick[n:]]
    return Instance("random-20-20-10", "random-20-20-10", 4, "t", starts, goals), starts, goals


def test_expert_is_registered_and_replays_what_panama_cs_does():
    assert EXPERTS["panama_cs_c2"] == ("panama", 2) and EXPERTS["panama_cs_c0"] == ("panama", 0)
    assert "panama_cs_c2" in available_planners()
    inst, starts, goals = _instance()
    grid = inst.grid()
    # blackout cost 0: exactly the evaluation's panama_cs (network off) on this instance
    plain = get_planner("panama_cs_c2")(grid, starts, goals, blackout_cost=0, max_steps=128,
                                        seed=3)
    spec = PolicySpec("panama_cs", "shielded", "panama")
    [out] = run_env_policy(spec, [inst], Settings(max_steps=128, time_limit_s=1.0, seed=3,
                                                  network=False))
    assert plain.solved and np.array_equal(plain.paths, out.paths)
    assert validate_solution(grid, starts, goals, plain.paths).violations == ()


def test_expert_with_its_cost_is_a_valid_solution_and_needs_the_map():
    from panama.evaluation.links import sinr_map

    inst, starts, goals = _instance()
    grid = inst.grid()
    res = get_planner("panama_cs_c2")(grid, starts, goals, sinr=sinr_map(grid, 0), max_steps=128,
                                      seed=1, time_limit_s=0.2)
    assert res.solved and (res.paths[-1] == goals).all() and (res.paths[0] == starts).all()
    assert validate_solution(grid, starts, goals, res.paths).violations == ()
    with pytest.raises(ValueError, match="needs the SINR map"):
        get_planner("panama_cs_c2")(grid, starts, goals, max_steps=128)


def test_labels_of_a_policy_expert_are_keyed_by_its_weights(monkeypatch):
    import panama.training.imitation.policy_expert as pe

    assert expert_weights("lacam") == "" and len(expert_weights("panama_cs_c2")) == 16
    src = SourceConfig(map="random-20-20-10", num_agents=8, max_steps=64, episodes=4)
    env = dataclasses.replace(EnvConfig(), network=True)

    def keys() -> tuple[str, str]:
        return (label_key(src, env, "panama_cs_c2", 0.2, 0, 4, "reset", False),
                label_key(src, env, "pibt_swap_net", 0.2, 0, 4, "reset", False))

    a, b = keys()
    assert a != b and len(a) == 16
    # other expert weights: the expert's key changes, a planner's does not
    monkeypatch.setattr(pe, "expert_weights", lambda p: "0" * 16 if p in EXPERTS else "")
    a2, b2 = keys()
    assert a2 != a and b2 == b
