"""Bad inputs to the env fail at the argument that is wrong: batch sizes, explicit instances
with two agents on one cell, MovingAI scenarios with duplicate starts."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from panama.env import EnvConfig, FixedInstances, PanamaEnv
from panama.maps import MapFormatError, empty_map, save_map

TINY = EnvConfig(map="empty-8-8", num_agents=2, max_steps=8, map_pool_size=1)


@pytest.mark.parametrize("batch_size", [[0], [-1], [2, 0], 0, [1.5]])
def test_batch_size_must_be_positive(batch_size):
    with pytest.raises(ValueError, match=r"PanamaEnv batch_size must be \(\) or a list of sizes"):
        PanamaEnv(TINY, batch_size=batch_size)


def test_explicit_instances_with_duplicate_cells_name_the_agents():
    grid = empty_map(4, 4)
    starts, goals = np.array([[0, 0], [1, 1], [0, 0]]), np.array([[3, 3], [2, 2], [3, 0]])
    with pytest.raises(ValueError, match=r"starts must be distinct cells: agents 0 and 2"):
        FixedInstances(grid, starts, goals)
    cfg = EnvConfig(map="empty-4-4", num_agents=3, max_steps=8, starts=[[0, 0], [1, 1], [2, 2]],
                    goals=[[3, 3], [3, 3], [0, 3]])
    with pytest.raises(ValueError, match=r"goals must be distinct cells: agents 0 and 1"):
        PanamaEnv(cfg)
    env = PanamaEnv(EnvConfig(map="empty-4-4", num_agents=2, max_steps=8), batch_size=[2])
    with pytest.raises(ValueError, match=r"starts must be distinct cells \(row 1\): agents 0 and 1"):
        env.set_state(np.array([[[0, 0], [1, 1]], [[2, 2], [2, 2]]]), np.array([[3, 3], [0, 3]]))


def test_scenario_with_duplicate_starts_fails_at_env_construction(tmp_path: Path):
    save_map(empty_map(8, 8), tmp_path / "m.map")
    (tmp_path / "dup.scen").write_text(
        "version 1\n0\tm.map\t8\t8\t1\t1\t5\t5\t1\n0\tm.map\t8\t8\t1\t1\t6\t6\t1\n"
    )
    cfg = EnvConfig(map=str(tmp_path / "m.map"), num_agents=2, max_steps=8,
                    scenario=str(tmp_path / "dup.scen"))
    with pytest.raises(MapFormatError, match=r"dup\.scen:3: agent 1 start"):
        PanamaEnv(cfg)
