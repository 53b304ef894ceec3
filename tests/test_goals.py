"""Goals of PTINTO.md section 7."""

import math

import pytest

from ptinto_opt.errors import GoalError
from ptinto_opt.navigation.goals import Goal, make_goal, wrap_angle
from ptinto_opt.terrain.ground import flat_terrain

FLAT = flat_terrain()
START = FLAT.start_xy


def test_wrap_angle_lands_in_the_half_open_interval():
    assert wrap_angle(-math.pi) == math.pi
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert wrap_angle(0.1) == pytest.approx(0.1)


def test_a_line_goal_is_reached_at_its_x_whatever_y():
    g = make_goal(FLAT, START, x=START[0] + 2.0)
    assert g.is_line
    assert not g.reached((START[0] + 1.99, 5.0))
    assert g.reached((START[0] + 2.0, -3.0))
    assert g.distance((START[0] + 1.5, 0.0)) == pytest.approx(0.5)


def test_a_point_goal_needs_the_radius_and_the_heading():
    g = make_goal(FLAT, START, x=3.0, y=4.0, heading_deg=90.0)
    assert not g.is_line and g.radius == 0.25
    assert g.reached((3.1, 4.1), math.radians(87.0))
    assert not g.reached((3.1, 4.1), math.radians(80.0))
    assert not g.reached((3.3, 4.1), math.radians(90.0))
    assert g.distance((3.0, 5.0)) == pytest.approx(0.75)


def test_a_point_goal_at_the_start_with_a_heading_is_a_turn_in_place():
    g = make_goal(FLAT, START, x=START[0], y=START[1], heading_deg=180.0)
    assert g.reached(START, math.pi) and not g.reached(START, 0.0)
    assert Goal(0.0, 0.0, heading=math.pi).heading_error(-math.pi + 0.01) == pytest.approx(0.01)


@pytest.mark.parametrize("kwargs, words", [
    ({"y": 1.0}, "needs a goal x"),
    ({"x": 9.0, "heading_deg": 10.0}, "needs a goal point"),
    ({"x": 9.0, "radius": 0.5}, "needs a goal point"),
    ({"x": 0.5}, "not ahead of the start"),
    ({"x": 9.0, "y": float("nan")}, "coordinate limit"),
    ({"x": 2e5, "y": 0.0}, "coordinate limit"),
    ({"x": 3.0, "y": 1.0, "radius": 0.0}, "positive"),
    ({"x": 3.0, "y": 1.0, "heading_deg": float("inf")}, "within"),
    ({"x": 3.0, "y": 1.0, "heading_deg": 400.0}, "within"),
])
def test_bad_goals_are_goal_errors(kwargs, words):
    with pytest.raises(GoalError, match=words):
        make_goal(FLAT, START, **kwargs)


def test_a_rounded_heading_stays_in_the_half_open_interval():
    from ptinto_opt.runs.metrics import rounded_heading

    assert rounded_heading(-179.99999999, 6) == 180.0
    assert str(rounded_heading(-1e-9, 4)) == "0.0"  # no "-0.0" in a summary
    assert rounded_heading(-180.0, 4) == 180.0
    assert rounded_heading(-179.5, 4) == -179.5
