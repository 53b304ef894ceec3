"""Gentle slopes after level ground: blocks that each step 1 cm (2 cm/m), up or down, begun
after a level stretch longer than the landing chooser looks ahead. The pace before the
first one that sees the slope already promises, in its look-ahead, the lift the slope's
paces demand, so the optimiser walks onto the slope without going back."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ptinto_opt.navigation.goals import Goal
from ptinto_opt.planners.optimiser.candidates import LandingChooser
from ptinto_opt.planners.optimiser.params import PlannerParams
from ptinto_opt.planners.optimiser.planner import plan
from ptinto_opt.terrain.grid import MapFrame, Terrain
from ptinto_opt.verify.checker import check_trajectory

LEVEL_ROWS = 14  # blocks of level ground (7 m) before the slope
START = (1.5, 2.5)  # [m]
GOAL_X = 14.0  # [m]


def _slope(sign: int, survey: bool = False) -> Terrain:
    """40 x 10 blocks: level for LEVEL_ROWS rows, then 1 cm higher (``sign`` +1) or lower
    (-1) every row, over 20 cm."""
    rows = np.arange(40)
    steps = np.clip(rows - (LEVEL_ROWS - 1), 0, 20)
    h = np.tile((steps if sign > 0 else 20 - steps)[:, None], (1, 10)).astype(int)
    if survey:
        return Terrain(h, "slope", None, math.nan, np.zeros(h.shape, bool), False,
                       MapFrame("EPSG:32633", (400000.0, 5000000.0), 100.0))
    return Terrain(h, "slope", START, GOAL_X)


def test_the_next_pace_sees_the_slope_before_this_one_does():
    p = PlannerParams()
    chooser = LandingChooser(_slope(+1), p.pace, p.limits)
    feet = np.zeros((6, 3))
    slope_x = LEVEL_ROWS * 0.5  # [m] where the first 1 cm block begins
    near = np.array([slope_x - 2.5, 2.5, 1.14])  # the slope beyond rough_ahead's 2 m
    assert not chooser.rough_ahead(near, feet)
    assert chooser.rough_next(near, feet)
    far = np.array([slope_x - 2.0 - p.pace.max_reach_x - 0.3, 2.5, 1.14])
    assert not chooser.rough_next(far, feet)
    assert chooser.rough_next(near, feet, (0.0, 0.0)) is chooser.rough_ahead(
        near, feet, (0.0, 0.0))  # without a direction, the pace's own view


@pytest.mark.parametrize("sign", [+1, -1], ids=["up", "down"])
def test_a_gentle_slope_after_level_ground_is_planned_without_going_back(sign):
    terrain = _slope(sign)
    run = plan(terrain, start_xy=START, goal_x=GOAL_X, max_paces=30)
    assert run.status == "reached", run.reason
    report = check_trajectory(run.trajectory, terrain)
    assert report.ok, report.problems
    feet_z = run.trajectory.feet_world[-1, :, 2]
    assert abs(feet_z.mean() - (0.2 if sign > 0 else 0.0)) < 0.06  # on the slope's far end
    assert run.extra["search_backtracks"] == 0
    assert run.extra["solves"] <= 3 * run.paces


@pytest.mark.slow
def test_a_gentle_survey_slope_to_a_point_goal_is_reached_and_certified():
    terrain = _slope(-1, survey=True)
    run = plan(terrain, start_xy=START, goal=Goal(GOAL_X, 3.0), max_paces=30)
    assert run.status == "reached", run.reason
    report = check_trajectory(run.trajectory, terrain)
    assert report.ok, report.problems
    assert run.extra["search_backtracks"] == 0
