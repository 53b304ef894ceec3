"""Walking anywhere: turning in place, point goals, routes around obstacles, and
the CLI's goal options (the heading and turning problems interpreted, tests/conftest.py)."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from ptinto_opt.cli import main
from ptinto_opt.errors import NoSolutionFound
from ptinto_opt.navigation.goals import Goal
from ptinto_opt.planners.optimiser import plan
from ptinto_opt.planners.optimiser.attempt import PaceFailure
from ptinto_opt.planners.optimiser.pace import PacePlanner
from ptinto_opt.planners.optimiser.params import PlannerParams, Search
from ptinto_opt.robot.frames import rpy_from_rot
from ptinto_opt.terrain.ground import load_terrain
from ptinto_opt.verify.checker import check_trajectory

FLAT = load_terrain("flat")



def _heading(result) -> float:
    return float(rpy_from_rot(result.trajectory.body_rot[-1])[2])


def test_turning_in_place_by_90_degrees_reaches_the_heading_on_the_spot():
    x, y = FLAT.start_xy
    r = plan(FLAT, goal=Goal(x, y, heading=math.radians(90.0)))
    assert r.status == "reached", r.reason
    assert abs(math.degrees(_heading(r)) - 90.0) <= 5.0
    assert math.hypot(*(r.trajectory.body_pos[-1, :2] - (x, y))) <= 0.25
    assert np.ptp(r.trajectory.body_pos[:, 0]) < 0.5  # it turned, it did not walk about
    report = check_trajectory(r.trajectory, FLAT)
    assert report.ok, report.problems
    assert report.min_margin_m >= 0.05 - 1e-9


def test_a_point_to_the_side_is_walked_to_without_turning():
    x, y = FLAT.start_xy
    r = plan(FLAT, goal=Goal(x, y - 2.0))
    assert r.status == "reached", r.reason
    end = r.trajectory.body_pos[-1]
    assert math.hypot(end[0] - x, end[1] - (y - 2.0)) <= 0.25
    assert abs(_heading(r)) < math.radians(1.0)
    assert check_trajectory(r.trajectory, FLAT).ok


@pytest.mark.slow
def test_a_wall_with_a_gap_is_walked_around_along_a_route():
    t = load_terrain("wall-gap")
    r = plan(t)
    assert r.status == "reached", r.reason
    route = np.asarray(r.extra["route"])
    assert len(route) > 2  # not the straight way through the wall
    report = check_trajectory(r.trajectory, t)
    assert report.ok, report.problems
    # The body kept out of the 150 cm blocks' footprint (their rows and columns).
    h = t.height_at(r.trajectory.body_pos[:, 0], r.trajectory.body_pos[:, 1])
    assert h.max() < 1.0


@pytest.mark.slow
def test_plan_reports_the_point_goal_and_its_distance(tmp_path, capsys):
    out = tmp_path / "run"
    x, y = FLAT.start_xy
    code = main(["plan", "--terrain", "flat", "--goal-x-m", str(x + 1.0), "--goal-y-m",
                 str(y + 1.0), "--out", str(out), "--quiet"])
    assert code == 0, capsys.readouterr().err
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "reached"
    assert s["goal"]["y_m"] == pytest.approx(y + 1.0)
    end = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1, usecols=(4, 5))[-1]
    assert s["distance_m"] == pytest.approx(math.hypot(end[0] - x, end[1] - y), abs=1e-5)
    assert main(["check", str(out / "trajectory.csv"), "--terrain", "flat"]) == 0


@pytest.mark.parametrize("args, words", [
    (["--goal-heading-deg", "90"], "needs a goal point"),
    (["--goal-y-m", "1.0"], "needs a goal x"),
    (["--goal-x-m", "2e5", "--goal-y-m", "0"], "coordinate limit"),
    (["--goal-x-m", "3", "--goal-y-m", "1", "--goal-radius-m", "-1"], "positive"),
    (["--goal-x-m", "0.5"], "not ahead of the start"),
])
def test_bad_goals_are_one_error_line_and_nothing_written(tmp_path, capsys, args, words):
    out = tmp_path / "run"
    code = main(["plan", "--terrain", "flat", "--out", str(out), *args])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and words in err[0]
    assert not out.exists()


@pytest.mark.slow
def test_the_body_turns_while_it_walks_over_rough_ground():
    paper = load_terrain("paper")
    r = plan(paper, goal=Goal(3.5, 1.5, heading=math.radians(-60.0)))
    assert r.status == "reached", r.reason
    assert abs(math.degrees(_heading(r)) + 60.0) <= 5.0
    feet_z = r.trajectory.feet_world[:, :, 2]
    yaw = rpy_from_rot(r.trajectory.body_rot)[:, 2]
    turning = np.abs(np.diff(yaw)) > 1e-6
    uneven = np.ptp(feet_z[1:], axis=1) > 0.01
    assert (turning & uneven).any()  # turned while standing on blocks of different heights
    assert check_trajectory(r.trajectory, paper).ok


HIDDEN = (2.6, 3.6, 2.0, 3.0)  # [m] x0, x1, y0, y1: a block the route cannot see


class HiddenBlock(PacePlanner):
    """Every pace ending in ``HIDDEN`` fails: an obstacle the route cannot see."""

    def plan_pace(self, *args, **kwargs):
        try:
            out = super().plan_pace(*args, **kwargs)
        except PaceFailure as exc:  # a reserved pace ending there fails too
            if exc.reserve is not None and self.hidden(exc.reserve):
                raise PaceFailure(str(exc)) from None
            raise
        if self.hidden(out):
            raise NoSolutionFound("an obstacle the route cannot see")
        return out

    @staticmethod
    def hidden(plan) -> bool:
        x, y = plan.end.body[:2]
        return bool(HIDDEN[0] <= x <= HIDDEN[1] and HIDDEN[2] <= y <= HIDDEN[3])


@pytest.mark.slow
def test_a_stretch_found_blocked_is_routed_around():
    """An obstacle the route cannot see (every pace ending in it fails): the straight walk
    is blocked, the planner routes again without the stretch ahead, and goes around."""
    hidden = HIDDEN
    # Without widening: its other directions would walk round the block before a re-route.
    params = PlannerParams(search=Search(wide_expansions=()))
    r = plan(FLAT, params=params, pace_planner=HiddenBlock(FLAT, params))
    assert r.status == "reached", r.reason
    assert r.extra["reroutes"] >= 1
    route = np.asarray(r.extra["route"])
    assert np.abs(route[:, 1] - FLAT.start_xy[1]).max() > 1.0  # it went round
    pace = r.trajectory.pace
    body = r.trajectory.body_pos[np.r_[pace[1:] != pace[:-1], True]]  # pace ends
    inside = ((body[:, 0] >= hidden[0]) & (body[:, 0] <= hidden[1])
              & (body[:, 1] >= hidden[2]) & (body[:, 1] <= hidden[3]))
    assert not inside.any()
    assert check_trajectory(r.trajectory, FLAT).ok


def test_a_wall_across_the_grid_is_no_proof_when_a_route_leaves_the_grid():
    from ptinto_opt.planners.optimiser.course import WayCourse
    from ptinto_opt.planners.optimiser.planner import make_course

    t = load_terrain("step-up:300")
    course, why = make_course(t, t.start_xy, Goal(t.goal_x))
    assert why is None and isinstance(course, WayCourse)
    rows, cols = t.heights_cm.shape
    outside = (course.way[:, 1] < 0.0) | (course.way[:, 1] > 0.5 * cols)
    assert outside.any()  # round the plateau's end, on the plane beside the grid


def test_a_turned_start_walks_to_a_line_goal_keeping_its_heading():
    r = plan(FLAT, goal_x=FLAT.start_xy[0] + 1.5, start_heading=math.radians(90.0))
    assert r.status == "reached", r.reason
    yaw = rpy_from_rot(r.trajectory.body_rot)[:, 2]
    assert np.abs(yaw - math.radians(90.0)).max() < 1e-9  # it crabbed along +x
    assert check_trajectory(r.trajectory, FLAT).ok


@pytest.mark.slow
def test_compare_reports_the_baselines_against_the_same_point_goal(tmp_path, capsys):
    out = tmp_path / "cmp"
    x, y = FLAT.start_xy
    code = main(["compare", "--terrain", "flat", "--goal-x-m", str(x), "--goal-y-m",
                 str(y - 1.5), "--out", str(out), "--quiet"])
    assert code == 0, capsys.readouterr().err
    rows = {line.split(",")[0]: line.split(",")
            for line in (out / "comparison.csv").read_text().splitlines()[1:]}
    assert rows["optimised"][1] == "reached"
    for method in ("baseline", "baseline_lift25"):
        s = json.loads((out / method / "summary.json").read_text())
        assert s["status"] == "blocked" and "walks straight ahead only" in s["reason"]
        assert s["goal"]["y_m"] == pytest.approx(y - 1.5)


@pytest.mark.parametrize("height_cm, cleared", [(40, True), (150, False)])
def test_the_free_landing_clears_what_a_swing_can_and_leaves_walls_to_the_candidates(
        height_cm, cleared):
    from ptinto_opt.planners.optimiser.candidates import LandingChooser
    from ptinto_opt.planners.optimiser.params import PaceParams
    from ptinto_opt.terrain.ground import Terrain

    h = np.zeros((10, 10), dtype=int)
    h[4, 5] = height_cm  # x 2.0-2.5 m, y 2.5-3.0 m: within a foot's reach ahead
    chooser = LandingChooser(Terrain(h, "block", (1.0, 2.5), 4.0), PaceParams())
    foot = np.array([1.2, 2.6, 0.0])
    free = chooser.free_landing(foot, rough=True)
    assert bool(free.min_lift_z >= height_cm / 100) is cleared
    assert free.min_lift_z >= foot[2] + PaceParams().min_lift_rough


def test_a_blocked_way_names_the_blocks_along_its_direction_not_along_x():
    from ptinto_opt.planners.optimiser.blockage import blocks_along
    from ptinto_opt.planners.optimiser.densify import Knot

    paper = load_terrain("paper")
    knot = Knot(np.array([2.0, 2.5, 1.2]), 0.0, 0.0, np.zeros((6, 3)), 0.0)
    text = blocks_along(paper, knot, (0.0, 1.0))  # along +y: row 4 throughout
    assert "along its way" in text and "(4, 5): 0 cm" in text and "(4, 8): 0 cm" in text
    assert "(5, " not in text
    text = blocks_along(paper, knot, (1.0, 0.0))
    assert "(7, 5): 10 cm" in text  # paper's row 7 is 10 cm high at column 5


@pytest.mark.slow
def test_the_comparison_table_gives_section_7s_distance_path_and_heading(tmp_path):
    out = tmp_path / "cmp"
    x, y = FLAT.start_xy
    assert main(["compare", "--terrain", "flat", "--goal-x-m", str(x), "--goal-y-m",
                 str(y - 1.0), "--out", str(out), "--quiet"]) == 0
    with open(out / "comparison.csv") as fh:
        row = next(r for r in csv.DictReader(fh) if r["method"] == "optimised")
    s = json.loads((out / "optimised" / "summary.json").read_text())
    assert float(row["distance_m"]) == pytest.approx(s["distance_m"], abs=1e-4)
    assert float(row["distance_m"]) > 0.7  # the displacement, not the x advance
    assert float(row["path_length_m"]) >= float(row["distance_m"]) - 1e-4
    assert float(row["heading_deg"]) == pytest.approx(s["heading_deg"], abs=1e-4)


@pytest.mark.parametrize("option", [["--goal-y-m", "1"], ["--goal-heading-deg", "90"],
                                    ["--goal-radius-m", "0.5"]])
def test_baseline_takes_line_goals_only(tmp_path, capsys, option):
    out = tmp_path / "b"
    code = main(["baseline", "--terrain", "flat", "--goal-x-m", "3", *option,
                 "--out", str(out)])
    assert code == 2 and not out.exists()
    assert "unrecognized arguments" in capsys.readouterr().err


def test_a_baseline_heading_away_from_its_line_goal_makes_no_pace():
    from ptinto_opt.planners.baseline import walk_stepwise

    r = walk_stepwise(FLAT, lift=0.25, start_heading=math.radians(180.0))
    assert r.status == "blocked" and r.paces == 0 and "away from the line goal" in r.reason


def test_a_goal_heading_beyond_a_turn_is_refused(tmp_path, capsys):
    code = main(["plan", "--terrain", "flat", "--goal-x-m", "2", "--goal-y-m", "2.5",
                 "--goal-heading-deg", "1e308", "--out", str(tmp_path / "o")])
    assert code == 2 and "within +-360" in capsys.readouterr().err


@pytest.mark.slow
def test_plan_takes_a_start_heading_and_reports_it(tmp_path):
    out = tmp_path / "o"
    assert main(["plan", "--terrain", "flat", "--start-heading-deg", "180", "--goal-x-m",
                 "1.0", "--goal-y-m", "2.5", "--goal-heading-deg", "90", "--out", str(out),
                 "--quiet"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "reached" and -180.0 < s["heading_deg"] <= 180.0
    assert abs(s["heading_deg"] - 90.0) <= 5.0


@pytest.mark.slow
def test_a_point_to_the_side_with_a_quarter_turn_is_reached():
    """Turning while walking sideways right up to the goal once found no landing."""
    x, y = FLAT.start_xy
    r = plan(FLAT, goal=Goal(x, y - 1.5, heading=math.radians(90.0)))
    assert r.status == "reached", r.reason
    assert check_trajectory(r.trajectory, FLAT).ok


def test_a_route_turning_in_place_is_walked_up_to_then_turned_on_the_spot():
    """A pose route's heading changes only where it turns in place (there the turned
    footprint fits): the course holds the heading up to that pivot, never ends a pace
    past it, turns on the spot there, and counts the turn as progress."""
    from ptinto_opt.planners.optimiser.course import PIVOT_NEAR, WayCourse
    from ptinto_opt.planners.optimiser.densify import Knot

    quarter = math.pi / 2
    course = WayCourse(Goal(8.0, 2.0), np.array([[1.0, 2.0], [3.0, 2.0], [3.0, 2.0],
                                                 [8.0, 2.0]]),
                       headings=np.array([0.0, -quarter / 2, quarter, quarter]))

    def knot(x, yaw):
        return Knot(np.array([x, 2.0, 1.14]), 0.0, 0.0, np.zeros((6, 3)), yaw)

    assert course.pivots == ((2.0, 0.0, quarter),)
    before = course.intent(knot(2.5, 0.0))
    assert before.direction == (1.0, 0.0) and before.turn_to is None
    assert before.body_box[1] <= 3.0 + PIVOT_NEAR / 2  # no pace ends past the pivot
    there = course.intent(knot(3.0 - PIVOT_NEAR / 2, 0.0))
    assert there.direction == (0.0, 0.0) and there.turn_to == pytest.approx(-quarter)
    turned = [course.progress(knot(3.0 - PIVOT_NEAR / 2, -a)) for a in (0.0, 0.5, 1.0)]
    assert turned[0] < turned[1] < turned[2]
    # Arriving at the pivot is no loss: the turn ahead was counted before it.
    assert course.progress(knot(3.0, 0.0)) >= course.progress(knot(2.85, 0.0))
    after = course.intent(knot(3.0, -quarter))
    assert after.direction == (1.0, 0.0) and after.turn_to is None


def test_a_place_blocked_at_one_heading_is_kept_out_of_at_that_heading_then_at_every_one():
    from ptinto_opt.planners.optimiser.planner import learned_keepouts

    first = (2.0, 3.5, 1.0, 2.5)
    avoid, poses = learned_keepouts(first, 0.3, (), ())
    assert avoid == () and poses == ((*first, 0.3),)
    elsewhere = (6.0, 7.5, 1.0, 2.5)
    avoid, poses = learned_keepouts(elsewhere, 1.2, avoid, poses)
    assert avoid == () and poses == ((*first, 0.3), (*elsewhere, 1.2))
    again = (3.0, 4.5, 1.5, 3.0)  # blocked again where the first was: every heading
    avoid, poses = learned_keepouts(again, 1.0, avoid, poses)
    assert avoid == ((2.0, 4.5, 1.0, 3.0),) and poses == ((*elsewhere, 1.2),)
