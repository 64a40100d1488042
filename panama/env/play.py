"""Play a policy on fixed starts and goals until every row is done; the cells it visited.

The evaluation's rollouts and the imitation's policy experts both turn a policy into paths: set
the env's state, step until each row terminates or the horizon, read the cells. One loop here,
so the two can never disagree about when an episode ends.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import torch

from panama import keys
from panama.env.env import PanamaEnv


def play(
    env: PanamaEnv, policy: Any, starts: np.ndarray, goals: np.ndarray, tiebreak: np.ndarray
) -> tuple[list[np.ndarray], float]:
    """Run ``policy`` (reads the env's TensorDict, writes actions) from ``starts``/``goals``
    ((B, N, 2) row, col) with the priority ``tiebreak`` ((B, N)), greedy.

    Returns:
        paths: per row (T_b+1, N, 2) int64 (row, col), up to the step every agent was on its goal.
        wall_s: seconds for the whole batch.
    """
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    b, w = starts.shape[0], env.width
    t0 = time.perf_counter()
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        td = env.set_state(starts, goals, tiebreak=tiebreak)
        cells = [env.state.cell.cpu().clone()]  # list of (B, N) int64 flat cells
        end = torch.full((b,), -1, dtype=torch.int64)
        end[(env.state.cell == env.state.goal).all(-1).cpu()] = 0
        for t in range(1, env.max_steps + 1):
            if bool((end >= 0).all()):
                break
            td = env.step(policy(td))
            cells.append(env.state.cell.cpu().clone())
            finished = td.get((keys.NEXT, keys.TERMINATED)).reshape(b).cpu()
            end[(end < 0) & finished] = t
            td = td.get(keys.NEXT)
    wall = time.perf_counter() - t0
    flat = torch.stack(cells)  # (T+1, B, N)
    end[end < 0] = flat.shape[0] - 1
    grid_cells = torch.stack([flat // w, flat % w], dim=-1).numpy()  # (T+1, B, N, 2)
    return [grid_cells[: int(end[k]) + 1, k].astype(np.int64) for k in range(b)], wall


__all__ = ["play"]
