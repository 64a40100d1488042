"""Pictures: GIF animation frames, intentions, SINR heat map episode PNG, result plots."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
from PIL import Image

from panama.evaluation.types import ResultRow
from panama.viz.animation import frame_indices, render_gif
from panama.viz.heatmap import plot_episode
from panama.viz.plots import plot_results

BLOCKED = np.zeros((6, 8), dtype=bool)
BLOCKED[2, 2:6] = True
PATHS = np.array([[[0, 0], [5, 7]], [[0, 1], [5, 6]], [[0, 2], [4, 6]], [[0, 3], [4, 6]]])
GOALS = PATHS[-1]
SINR = np.linspace(-15, 25, 48, dtype=np.float32).reshape(6, 8)


def test_importing_viz_does_not_import_matplotlib():
    assert "panama.viz" in sys.modules or __import__("panama.viz")
    code = "import sys, panama.viz.plots, panama.viz.animation; print('matplotlib' in sys.modules)"
    import subprocess

    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_frame_indices_keep_the_first_and_last_step():
    assert list(frame_indices(4, 10)) == [0, 1, 2, 3]
    picked = frame_indices(1001, 50)
    assert picked[0] == 0 and picked[-1] == 1000 and len(picked) <= 50


def test_gif_has_one_frame_per_step_and_frames_change(tmp_path: Path):
    ahead = np.repeat(GOALS[None, :, None], len(PATHS), axis=0)  # (T+1, N, 1, 2)
    gif = render_gif(
        tmp_path / "ep.gif", BLOCKED, PATHS, GOALS, sinr_db=SINR, intentions=ahead,
        kappa_db=-8.47, title="demo"
    )
    im = Image.open(gif)
    assert im.n_frames == 4 and im.size[0] > 200
    first = np.asarray(im.convert("RGB"))
    im.seek(3)
    last = np.asarray(im.convert("RGB"))
    assert first.shape == last.shape and (first != last).any()
    short = render_gif(
        tmp_path / "short.gif", BLOCKED, np.repeat(PATHS, 10, axis=0), GOALS, max_frames=5
    )
    assert Image.open(short).n_frames == 5


def test_episode_png(tmp_path: Path):
    png = plot_episode(tmp_path / "ep.png", BLOCKED, PATHS, GOALS, sinr_db=SINR, title="x")
    assert Image.open(png).size[0] > 200


def _rows() -> list[ResultRow]:
    rows = []
    for policy in ("pibt", "lacam", "independent"):
        for net in (False, True):
            for n in (8, 16, 32):
                solved = policy != "independent" and not (policy == "pibt" and n == 32)
                rows.append(
                    ResultRow(
                        map="random-32-32-10",
                        scenario="s",
                        agents=n,
                        policy=policy,
                        network=net,
                        seed=0,
                        solved=solved,
                        valid=policy != "independent",
                        reached=True,
                        makespan=40.0 + n,
                        sum_of_costs=30.0 * n,
                        isr=1.0,
                        steps=40 + n,
                        soc_lower_bound=25 * n,
                        wall_s=0.1,
                        step_wall_s=0.002,
                        first_solution_s=math.nan,
                        mean_sinr_db=5.0 + net,
                        min_sinr_db=-9.0,
                        blackout_steps=10.0 - 5 * net,
                        violations=0,
                        error="",
                        instance=f"s/n{n}",
                    )
                )
    return rows


def test_result_plots(tmp_path: Path):
    files = plot_results(_rows(), tmp_path, frozenset({"independent"}))
    assert set(files) == {"plot_success", "plot_cost", "plot_sinr"}
    for file in files.values():
        assert Image.open(file).size[1] > 300
