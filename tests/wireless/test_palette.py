"""One palette: exact SINR colours and range, agent colours, and the env, viz and twin plot all
draw with it."""

from __future__ import annotations

import numpy as np

from panama.env.viewer import render_frame
from panama.wireless import SinrNormConfig
from panama.wireless.palette import (
    FREE_RGB,
    OBSTACLE_RGB,
    SINR_RANGE_DB,
    agent_colors,
    sinr_colormap,
    sinr_colors,
    sinr_rgb,
)

LOW, MID, HIGH = [150, 30, 30], [240, 220, 90], [80, 190, 110]


def test_palette_stops_and_clipping():
    rgb = sinr_colors(np.array([-1.0, 0.0, 0.25, 0.5, 1.0, 2.0, np.nan]))
    assert rgb.dtype == np.uint8
    assert rgb.tolist() == [LOW, LOW, [195, 125, 60], MID, HIGH, HIGH, LOW]


def test_the_range_is_the_normalisation_default():
    assert SINR_RANGE_DB == (-10.0, 30.0)
    assert (SinrNormConfig().lo_db, SinrNormConfig().hi_db) == SINR_RANGE_DB


def test_sinr_rgb_from_db_and_normalised_values():
    blocked = np.array([[False, True, False, False]])
    db = np.array([[-10.0, 0.0, 10.0, 30.0]])
    assert sinr_rgb(blocked, sinr_db=db).tolist() == [[LOW, OBSTACLE_RGB.tolist(), MID, HIGH]]
    np.testing.assert_array_equal(sinr_rgb(blocked, np.array([[0.0, 0.3, 0.5, 1.0]])),
                                  sinr_rgb(blocked, sinr_db=db))
    assert sinr_rgb(blocked).tolist() == [[FREE_RGB.tolist(), OBSTACLE_RGB.tolist()]
                                          + [FREE_RGB.tolist()] * 2]
    washed = sinr_rgb(blocked, sinr_db=db, alpha=0.5)
    assert washed[0, 0].tolist() == [202, 142, 142] and washed[0, 1].tolist() == [40, 40, 48]


def test_colormap_matches_the_palette():
    cmap = sinr_colormap(3)
    np.testing.assert_allclose(np.asarray(cmap.colors) * 255, [LOW, MID, HIGH])


def test_env_frames_and_viz_heat_maps_use_the_palette():
    from panama.viz.heatmap import draw_sinr, new_figure

    blocked = np.array([[False, True], [False, False]])
    norm = np.array([[0.0, 0.0], [0.5, 1.0]])
    frame = render_frame(blocked, cells=np.array([], dtype=np.int64),
                         goals=np.array([], dtype=np.int64), sinr=norm, scale=3)
    np.testing.assert_array_equal(frame[::3, ::3], sinr_rgb(blocked, norm))
    ax = new_figure(2, 2).add_subplot(1, 1, 1)
    image = draw_sinr(ax, blocked, np.array([[-10.0, 0.0], [10.0, 30.0]]), colorbar=False)
    np.testing.assert_array_equal(np.asarray(image.get_array()), sinr_rgb(blocked, norm))


def test_agent_colours_are_distinct_and_shared_by_env_frames():
    colors = agent_colors(25)
    assert colors.shape == (25, 3) and colors.dtype == np.uint8
    assert len({tuple(c) for c in colors.tolist()}) == 25  # no repeat after 10 or 20 agents
    assert agent_colors(0).shape == (0, 3)
    blocked = np.zeros((1, 2), dtype=bool)
    frame = render_frame(blocked, cells=np.array([0, 1]), goals=np.array([1, 0]), scale=6)
    assert frame[3, 3].tolist() == colors[0].tolist() and frame[3, 9].tolist() == colors[1].tolist()
