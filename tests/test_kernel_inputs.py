"""No input that Python can pass makes a compiled kernel read or write out of bounds.

Numba compiles without bounds checks, so an index taken from outside data (an action, a
position, a map size) must be checked before, or inside, the kernel that uses it. The audit,
kernel by kernel (``entry point -> kernel``: where its outside indices are checked):

- ``PanamaEnv.step -> kernels._move_phase``: actions, in ``actions.action_indices`` (and again
  in the kernel for direct callers); cells, goals, map ids and ranks come from a reset or
  ``set_state``, which check starts, goals, tie-breaks, ``map_index`` and ``env_ids``.
- ``kernels._vector``, ``kernels._bookkeeping``: read only the state ``_move_phase`` wrote.
- ``fields._path_tables``: successors are computed in range from any field values.
- ``maps.component_labels -> _label``: any 2-D grid (checked).
- ``planning.distance_fields / bfs_fields``: goals must be (A, 2); goals off the map give an
  unreachable field. ``next_cells / greedy_descent``: positions checked on the map.
- ``pibt.plan_pibt / lacam.plan_lacam -> pibt, lacam, refine kernels``: ``pibt.prepare`` checks
  starts and goals; the env-priority ``tiebreak`` must be a permutation of the agents.
- ``mapf.cs_pibt_grid``: the ranking is checked before the kernel (``check_ranking``).
- ``evaluation.blackout_lower_bound -> _fewest``: starts and goals checked on the map.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

from panama.env import EnvConfig, PanamaEnv, kernels
from panama.env.fields import path_tables
from panama.evaluation.blackout_bound import blackout_lower_bound
from panama.mapf.cs_pibt import cs_pibt_grid
from panama.mapf.independent import plan_independent
from panama.mapf.lacam import plan_lacam
from panama.mapf.pibt import plan_pibt
from panama.planning import distance_fields, next_cells
from panama.planning.bfs import bfs_fields, greedy_descent

NO_OBSTACLES = np.zeros((4, 4), dtype=bool)  # (H, W) blocked: an open 4x4 map
STARTS, GOALS = np.array([[0, 0], [3, 3]]), np.array([[3, 3], [0, 0]])


# ---------------------------------------------------------------------------------- the env
def test_move_phase_refuses_an_action_its_callers_did_not_check():
    env = PanamaEnv(EnvConfig(map="empty-8-8", num_agents=2, seed=0, map_pool_size=1),
                    batch_size=[1], backend="compiled")
    env.reset()
    s, o = env.state, env.observer
    for value in (5, -1, 10**9):
        with pytest.raises(ValueError, match=r"move_phase: an action is outside 0\.\.4"):
            kernels.move_phase(s.cell, torch.full((1, 2), value), s.rank, s.goal, s.map_id,
                               env.step_backend.moves, s.paths, s.plan, s.tiebreak, o.dynamic,
                               o.pad_index, o.m, o.exact_by_rank, kernels.NumpyViews())


def test_set_state_checks_every_index_it_writes_into_the_state():
    env = PanamaEnv(EnvConfig(map="empty-8-8", num_agents=2, seed=0, map_pool_size=1),
                    batch_size=[2])
    starts, goals = np.array([[0, 0], [1, 1]]), np.array([[7, 7], [6, 6]])
    with pytest.raises(ValueError, match=r"^set_state: map_index must be in 0..0 \(the pool's "
                                         r"maps\), got -1$"):
        env.set_state(starts, goals, map_index=-1)
    with pytest.raises(ValueError, match=r"^set_state: env_ids must be in 0..1, got \[2, -1\]$"):
        env.set_state(starts, goals, env_ids=[0, 2, -1])
    with pytest.raises(ValueError, match=r"^set_state: env_ids must be distinct, got \[1, 1\]$"):
        env.set_state(starts, goals, env_ids=[1, 1])
    with pytest.raises(ValueError, match="starts must be free cells of the map"):
        env.set_state(np.array([[0, 0], [8, 1]]), goals)
    with pytest.raises(ValueError, match="goals must be free cells of the map"):
        env.set_state(starts, np.array([[-1, 0], [6, 6]]))
    with pytest.raises(ValueError, match=r"tiebreak must be a permutation of 0\.\.N-1"):
        env.set_state(starts, goals, tiebreak=np.array([0, 7]))
    env.set_state(starts, goals, env_ids=[1])
    assert env.state.cell[1].tolist() == [0, 9]


def test_path_tables_stay_on_the_map_for_any_field_values():
    rng = np.random.default_rng(0)
    fields = rng.integers(-5, 50, size=(3, 5, 4)).astype(np.int32)
    rows = path_tables(fields, 4)
    assert rows[..., 1:].min() >= 0 and rows[..., 1:].max() < 20


# --------------------------------------------------------------------------------- planning
def test_bfs_and_descent_check_their_indices():
    with pytest.raises(ValueError, match=r"bfs_fields: goals must be \(A, 2\)"):
        bfs_fields(~NO_OBSTACLES, np.array([[1], [2]], dtype=np.int64))
    off = distance_fields(NO_OBSTACLES, np.array([[9, 9], [-1, 0]]), cache=None)
    assert (off == -1).all()  # a goal off the map: unreachable everywhere, no write off it
    fields = distance_fields(NO_OBSTACLES, GOALS, cache=None)
    with pytest.raises(ValueError, match=r"^next_cells: agent 1 at \(row, col\) \(4, 0\) is off "
                                         r"the 4x4 map$"):
        next_cells(fields, np.array([[0, 0], [4, 0]]), 3)
    with pytest.raises(ValueError, match=r"next_cells: agent 0 at \(row, col\) \(-1, 2\)"):
        next_cells(fields, np.array([[-1, 2], [0, 0]]), 3)
    with pytest.raises(ValueError, match="greedy_descent: a position is off the map"):
        greedy_descent(fields, np.array([[0, 0], [0, -7]], dtype=np.int64), 2)
    with pytest.raises(ValueError, match=r"greedy_descent: pos must be \(A, 2\)"):
        greedy_descent(fields, np.array([[0, 0]], dtype=np.int64), 2)


# ------------------------------------------------------------------------------------ mapf
@pytest.mark.parametrize("planner", [plan_pibt, plan_lacam])
@pytest.mark.parametrize(("starts", "message"), [
    ([[0, 0], [4, 3]], "start of agent 1 is outside the map"),
    ([[-1, 0], [3, 3]], "start of agent 0 is outside the map"),
])
def test_planners_check_starts_before_their_kernels(planner, starts, message):
    with pytest.raises(ValueError, match=message):
        planner(NO_OBSTACLES, np.array(starts), GOALS, time_limit_s=1.0)


def test_pibt_env_priority_needs_a_permutation():
    for tiebreak in (np.array([0]), np.array([0, 5]), np.array([[0, 1]])):
        with pytest.raises(ValueError, match=r"tiebreak must be a permutation of 0..1 \(one per "
                                             r"agent\)"):
            plan_pibt(NO_OBSTACLES, STARTS, GOALS, tiebreak=tiebreak)
    assert plan_pibt(NO_OBSTACLES, STARTS, GOALS, tiebreak=np.array([1, 0])).solved


def test_independent_planner_refuses_off_map_starts():
    with pytest.raises((ValueError, IndexError)):
        plan_independent(NO_OBSTACLES, np.array([[0, 0], [9, 9]]), GOALS)
    with pytest.raises(ValueError, match=r"next_cells: agent 0 at \(row, col\) \(-1, 0\)"):
        plan_independent(NO_OBSTACLES, np.array([[-1, 0], [3, 3]]), GOALS)  # numpy wraps -1; not us


def test_cs_pibt_checks_the_ranking_before_its_kernel():
    free = np.ones((1, 16), dtype=bool)
    cell = np.array([[0, 15]])
    ranked = np.array([[[0, 1], [15, 99]]])
    with pytest.raises(ValueError, match="env 0, agent 1: candidate 99"):
        cs_pibt_grid(cell, ranked, np.zeros((1, 2)), free, 4)


def test_blackout_bound_checks_starts_and_goals():
    free, black = ~NO_OBSTACLES, np.zeros((4, 4), dtype=bool)
    with pytest.raises(ValueError, match=r"^agent 1: start \(-100, 0\) is not a free cell of the "
                                         r"4x4 map$"):
        blackout_lower_bound(free, black, np.array([[0, 0], [-100, 0]]), GOALS)
    with pytest.raises(ValueError, match=r"^agent 0: goal \(3, 4\) is not a free cell"):
        blackout_lower_bound(free, black, STARTS, np.array([[3, 4], [0, 0]]))
    with pytest.raises(ValueError, match=r"starts and goals must be \(N, 2\)"):
        blackout_lower_bound(free, black, np.array([[0], [1]]), GOALS)
    with pytest.raises(ValueError, match=r"free and blackout must be \(H, W\) of one shape"):
        blackout_lower_bound(free, black[:2], STARTS, GOALS)
    assert blackout_lower_bound(free, black, STARTS, GOALS).tolist() == [0, 0]
