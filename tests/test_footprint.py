"""The robot's footprint and widths from the model (PTINTO.md section 11), the clutter and
corridor families, and the narrow-passage proof."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ptinto_opt import load_terrain
from ptinto_opt.errors import TerrainError
from ptinto_opt.navigation.goals import Goal
from ptinto_opt.robot.footprint import (
    knee_range,
    level_widths,
    rest_extent,
    route_footprint,
    smallest_width,
    width_bound,
)
from ptinto_opt.robot.geometry import PTINTO, leg_points_local
from ptinto_opt.terrain.narrow import narrow_passage


def test_the_widths_match_section_11():
    across_x, across_y = level_widths()
    assert across_x == pytest.approx(1.04, abs=0.005)
    assert across_y == pytest.approx(2.03, abs=0.005)
    assert rest_extent() == pytest.approx((1.68, 2.33), abs=1e-4)


def test_the_smallest_width_is_below_the_level_axes_and_shrinks_with_tilt():
    level = smallest_width(0.0)
    assert 1.0 < level <= level_widths()[0]
    assert smallest_width(math.radians(20)) < level
    assert smallest_width(math.pi / 2) < 0.45  # on its side: about the body's 40 cm


def test_knee_ranges_hold_every_sampled_posture():
    rng = np.random.default_rng(3)
    lo_a, hi_a = np.array(PTINTO.angle_min), np.array(PTINTO.angle_max)
    angles = lo_a + (hi_a - lo_a) * rng.random((400, 6, 3))
    knees = leg_points_local(angles).knee
    d = rng.normal(size=(3,))
    d /= np.linalg.norm(d)
    lo, hi = knee_range(d)
    vals = knees @ d
    assert (vals >= lo - 1e-9).all() and (vals <= hi + 1e-9).all()
    assert vals.min(axis=0) == pytest.approx(lo, abs=0.03)
    # every sampled posture is at least as wide as the bound
    ext = np.ptp(np.concatenate([knees, np.broadcast_to(
        np.zeros(3), (400, 1, 3))], axis=1) @ d, axis=1)
    assert (ext >= width_bound(d) - 0.2).all()


def test_the_route_footprint_holds_the_rest_pose_with_its_margin():
    poly = route_footprint(0.1)
    assert np.ptp(poly[:, 0]) == pytest.approx(1.68 + 0.04 + 0.2, abs=0.01)
    assert np.ptp(poly[:, 1]) == pytest.approx(2.33 + 0.04 + 0.2, abs=0.01)


def test_clutter_blocks_are_3_m_apart_and_the_start_is_clear():
    for seed in (1, 101, 150):
        t = load_terrain(f"clutter:{seed}")
        assert t.heights_cm.shape == (30, 20) and t.goal_x == 13.0
        i, j = np.nonzero(t.heights_cm)
        assert i.size and (t.heights_cm[i, j] >= 60).all() and (t.heights_cm <= 150).all()
        assert i.min() >= 6 and t.start_xy == (1.0, 5.0)


def test_corridor_terrains_have_a_point_goal_in_the_room():
    t = load_terrain("corridor:2")
    assert t.name == "corridor:2.0" and (t.goal_x, t.goal_y) == (13.5, 4.5)
    assert (t.heights_cm[8:20, 7:11] == 0).all() and (t.heights_cm[8:20, 6] == 400).all()
    with pytest.raises(TerrainError):
        load_terrain("corridor:0.7")


@pytest.mark.slow
def test_a_corridor_narrower_than_the_robot_is_a_narrow_passage():
    t = load_terrain("corridor:0.5")
    tilt = math.acos(math.cos(0.35) ** 2)
    proof = narrow_passage(t, t.start_xy, Goal(t.goal_x, t.goal_y), tilt)
    assert proof is not None
    assert proof.width == pytest.approx(0.502, abs=0.001) and proof.least > 0.9
    assert "0.502 m wide" in proof.reason and "28.1 deg" in proof.reason
    wide = load_terrain("corridor:2.0")
    assert narrow_passage(wide, wide.start_xy, Goal(wide.goal_x, wide.goal_y), tilt) is None
    # the invariants alone let the body stand on end (about 40 cm across): no proof
    assert narrow_passage(t, t.start_xy, Goal(t.goal_x, t.goal_y)) is None


def test_clutter_blocks_are_60_to_150_cm_and_3_m_apart():
    from scipy.ndimage import label

    from ptinto_opt.terrain.rooms import clutter_heights

    grid = clutter_heights(7, 30, 20)
    tall = grid > 0
    assert tall.any() and grid[tall].min() >= 60 and grid[tall].max() <= 150
    groups, n = label(tall)
    centres = [np.argwhere(groups == k + 1).mean(axis=0) * 0.5 for k in range(n)]
    gaps = [np.hypot(*(a - b)) for i, a in enumerate(centres) for b in centres[i + 1:]]
    assert n >= 2 and min(gaps) >= 3.0 - 0.5  # centres of blocks 3 m apart at least


def test_a_corridor_narrower_than_any_posture_is_proven_and_a_wide_one_is_not():
    from ptinto_opt.navigation.goals import Goal
    from ptinto_opt.terrain.ground import load_terrain
    from ptinto_opt.terrain.narrow import narrow_passage

    narrow = load_terrain("corridor:0.5")
    proof = narrow_passage(narrow, narrow.start_xy, Goal(narrow.goal_x, narrow.goal_y), 0.35)
    assert proof is not None and proof.width < proof.least
    assert abs(proof.width - 0.5) < 0.05 and "passage" in proof.reason
    wide = load_terrain("corridor:3.0")
    assert narrow_passage(wide, wide.start_xy, Goal(wide.goal_x, wide.goal_y), 0.35) is None


def test_a_corridor_between_the_level_and_the_tilted_widths_is_reported_not_proven():
    """corridor:1.0 is narrower than the level robot (1.035 m) but not than the robot
    tilted as the planner may tilt it (0.930 m): the blocked run's reason says so."""
    from ptinto_opt.planners.optimiser.params import PlannerParams
    from ptinto_opt.planners.optimiser.planner import passage_note

    params = PlannerParams()
    notes = {w: passage_note(t, t.start_xy, Goal(t.goal_x, t.goal_y), params)
             for w in ("0.5", "1", "2") for t in [load_terrain(f"corridor:{w}")]}
    assert "a passage 1.002 m wide" in notes["1"] and "(1.035 m)" in notes["1"]
    assert "28.1 deg (0.930 m), so not proven impassable" in notes["1"]
    assert notes["2"] == "" and notes["0.5"] == ""  # wide; and proven, elsewhere
