"""Pick solutions of a run and decide what to draw; ``panama.viz`` draws it (GIF + PNG).

Intentions drawn in the animation are the "next planned cells" of each policy kind
(:func:`intentions`): for a planner, the next cells of its own plan; for env-based policies
(learned, random), the cells the env broadcasts as intentions (greedy descent of the agent's
distance field, docs/env.md).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from panama.evaluation.config import EvalConfig
from panama.evaluation.links import kappa_db, sinr_db_map
from panama.evaluation.policies import resolve_policies
from panama.evaluation.types import EvalRun
from panama.mapf.types import SavedSolution
from panama.planning import distance_fields, next_cells
from panama.viz.animation import render_gif
from panama.viz.heatmap import plot_episode

INTENTION_STEPS = 5  # m, the communicated steps of docs/env.md


def future_cells(paths: np.ndarray, m: int) -> np.ndarray:
    """(T+1, N, m, 2): each agent's next m cells of its own path (padded with the last cell)."""
    steps = paths.shape[0]
    idx = np.minimum(np.arange(steps)[:, None] + np.arange(1, m + 1)[None, :], steps - 1)
    return paths[idx].transpose(0, 2, 1, 3)  # (T+1, m, N, 2) -> (T+1, N, m, 2)


def broadcast_intentions(sol: SavedSolution, m: int = INTENTION_STEPS) -> np.ndarray:
    """(T+1, N, m, 2): at every step, each agent's next m cells on its shortest path."""
    grid = sol.grid()
    fields = distance_fields(grid, sol.goals)  # (N, H, W) int32
    return np.stack([next_cells(fields, pos, m) for pos in sol.paths]).astype(np.int64)


def intentions(sol: SavedSolution, kind: str, m: int = INTENTION_STEPS) -> np.ndarray:
    """(T+1, N, m, 2) the intentions of a policy of ``kind`` ("planner": its own plan; any
    other kind: what the env would broadcast)."""
    return future_cells(sol.paths, m) if kind == "planner" else broadcast_intentions(sol, m)


def choose(run: EvalRun, cfg: EvalConfig) -> list[int]:
    """Indices of the solutions to animate: the first ``cfg.animations`` instances of the first
    seed, for every (policy, network) pair."""
    picked: list[int] = []
    counts: dict[tuple[str, bool], int] = {}
    for i, row in enumerate(run.rows):
        key = (row.policy, row.network)
        if row.seed != cfg.seeds[0] or counts.get(key, 0) >= cfg.animations:
            continue
        counts[key] = counts.get(key, 0) + 1
        picked.append(i)
    return picked


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_")


def animate_solution(
    sol: SavedSolution,
    file: Path,
    *,
    kind: str,
    max_frames: int = 200,
    wireless_seed: int = 0,
    title: str = "",
    dpi: int = 90,
) -> dict[str, Path]:
    """GIF of ``sol`` (plus a PNG of its trajectories on the SINR heat map); ``dpi`` sets the
    GIF's resolution (its size grows with its square)."""
    grid = sol.grid()
    sinr = sinr_db_map(grid, wireless_seed)
    kappa = kappa_db() if sinr is not None else None
    gif = render_gif(
        file,
        grid.blocked,
        sol.paths,
        sol.goals,
        sinr_db=sinr,
        intentions=intentions(sol, kind),
        kappa_db=kappa,
        title=title,
        max_frames=max_frames,
        dpi=dpi,
    )
    png = plot_episode(
        file.with_suffix(".png"), grid.blocked, sol.paths, sol.goals, sinr_db=sinr, title=title
    )
    return {f"gif_{file.stem}": gif, f"episode_{file.stem}": png}


def animate_run(
    run: EvalRun, cfg: EvalConfig, out_dir: Path, kinds: Sequence[tuple[str, str]] | None = None
) -> dict[str, Path]:
    """Render the chosen solutions of ``run`` into ``out_dir``; returns {name: file}."""
    if kinds is None:
        kinds = [(spec.name, spec.kind) for spec in resolve_policies(cfg.policies)]
    kind_of = dict(kinds)
    files: dict[str, Path] = {}
    for i in choose(run, cfg):
        row, sol = run.rows[i], run.solutions[i]
        if sol.paths.ndim != 3 or sol.paths.shape[0] < 2:
            continue
        net = "net-on" if row.network else "net-off"
        stem = _slug(f"{row.policy}__{net}__{row.scenario}_n{row.agents}")
        verdict = "solved" if row.solved else ("INVALID" if not row.valid else "unsolved")
        title = (
            f"{row.policy} (network {'on' if row.network else 'off'}) · {row.scenario} · "
            f"N={row.agents} · {verdict}"
        )
        files.update(
            animate_solution(
                sol,
                out_dir / f"{stem}.gif",
                kind=kind_of.get(row.policy, "planner"),
                max_frames=cfg.animation_max_frames,
                wireless_seed=cfg.wireless_seed,
                title=title,
            )
        )
    return files


__all__ = ["animate_run", "animate_solution", "broadcast_intentions", "choose", "future_cells",
           "intentions"]
