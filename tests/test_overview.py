"""The overview picture of a survey run: its hillshade shows level ground neutral grey."""

from __future__ import annotations

import matplotlib.image as mpimg
import numpy as np

from ptinto_opt.terrain.grid import MapFrame, Terrain
from ptinto_opt.viz.overview import draw_overview

FRAME = MapFrame("EPSG:32633", (400000.0, 5000000.0), 100.0)
NONE = np.zeros((0, 2))


def survey(heights_cm: np.ndarray) -> Terrain:
    return Terrain(heights_cm, "level.tif", None, float("nan"), outside_is_ground=False,
                   georef=FRAME)


def map_pixel(png, frac_x: float, frac_y: float) -> np.ndarray:
    """The RGB [0, 1] of the pixel at the given shares of the picture's width and height
    from its lower-left corner (the map fills most of the picture: shares well inside
    it fall on the map)."""
    im = mpimg.imread(png)[..., :3]
    rows, cols = im.shape[:2]
    return im[round(rows * (1 - frac_y)), round(cols * frac_x)]


def test_a_level_survey_is_hillshaded_neutral_grey_not_black(tmp_path):
    out = draw_overview(survey(np.zeros((40, 12), dtype=int)), NONE, NONE, None,
                        tmp_path / "overview.png")
    rgb = map_pixel(out, 0.5, 0.5)
    assert np.ptp(rgb) < 0.02  # grey: no tint
    assert 0.4 < rgb.mean() < 0.9  # neither black nor white
    im = mpimg.imread(out)[..., :3]
    assert (im.max(axis=2) < 0.1).mean() < 0.05  # black only in text and lines


def test_level_ground_around_a_boulder_stays_grey_and_the_boulder_stands_out(tmp_path):
    h = np.zeros((40, 40), dtype=int)
    h[18:22, 18:22] = 100
    out = draw_overview(survey(h), NONE, NONE, None, tmp_path / "overview.png")
    im = mpimg.imread(out)[..., :3]
    ground = map_pixel(out, 0.3, 0.8)
    assert np.ptp(ground) < 0.02 and 0.4 < ground.mean() < 0.9
    greyish = np.abs(im - ground).max(axis=2) < 0.02
    assert greyish.mean() > 0.3  # most of the picture is that ground
    assert not greyish.all()
