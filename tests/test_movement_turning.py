"""Movement lists with the optimiser's navigation: ``turn A``, ``walk-to X Y [H]``, and
``walk`` / ``plan-to`` on a turned body."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ptinto_opt.cli import main
from ptinto_opt.errors import MovementListError
from ptinto_opt.movement import Turn, WalkTo, parse_movement_list, run_movement_list
from ptinto_opt.navigation.goals import wrap_angle
from ptinto_opt.robot.trajectory import read_csv
from ptinto_opt.runs.metrics import heading_deg
from ptinto_opt.terrain.ground import load_terrain
from ptinto_opt.verify.checker import check_trajectory

SRC = "t.moves"
FLAT = load_terrain("flat")



def _run(text: str):
    res = run_movement_list(parse_movement_list(text, SRC), FLAT)
    report = check_trajectory(res.trajectory, FLAT)
    assert report.ok, report.problems
    return res


def test_turn_and_walk_to_parse_into_frozen_commands():
    assert parse_movement_list("turn -45.5\nwalk-to 1 2\nwalk-to -3 0.5 90\n", SRC) == [
        Turn(SRC, 1, -45.5), WalkTo(SRC, 2, 1.0, 2.0, None), WalkTo(SRC, 3, -3.0, 0.5, 90.0)]


@pytest.mark.parametrize("line, message", [
    ("turn", "turn takes 1 argument"),
    ("turn 0", "not 0"),
    ("turn inf", "finite number"),
    ("turn 4000", "within +-3600"),
    ("turn 90 lift=25", "unknown option"),
    ("walk-to 1", "walk-to takes 2 or 3 arguments"),
    ("walk-to 1 2 3 4", "walk-to takes 2 or 3 arguments"),
    ("walk-to nan 2", "X (body centre x [m]) must be a finite number"),
    ("walk-to 1 1e6", "Y (body centre y [m]) must be a finite number within +-100000"),
    ("walk-to 1 -inf", "Y (body centre y [m])"),
    ("walk-to 1 2 north", "H (heading [deg]) must be a finite number"),
    ("walk-to 1 2 720", "within +-360"),
    ("walk-to 1 2 radius=1", "unknown option"),
])
def test_bad_turn_and_walk_to_lines_name_the_line(line, message):
    with pytest.raises(MovementListError, match=rf"^{SRC}:2: ") as err:
        parse_movement_list(f"walk 1\n{line}\n", SRC)
    assert message in str(err.value)
    assert len(str(err.value).splitlines()) == 1


@pytest.mark.slow
def test_turn_90_on_flat_turns_in_place_and_is_certified():
    res = _run("turn 90\n")
    traj = res.trajectory
    assert res.status == "completed", res.reason
    assert abs(heading_deg(traj) - 90.0) < 0.5
    assert res.extra["optimiser_paces"] == res.paces >= 5  # at most 0.35 rad a pace
    # in place: the body centre stays in its box
    assert np.abs(traj.body_pos[:, :2] - traj.body_pos[0, :2]).max() <= 0.1 + 1e-9


@pytest.mark.slow
def test_turns_add_up_across_commands_past_a_half_turn():
    res = _run("turn 120\nturn 120\n")  # 240 deg in all: through the +-180 deg seam
    assert res.status == "completed", res.reason
    assert abs(math.degrees(wrap_angle(math.radians(heading_deg(res.trajectory) - 240.0)))
               ) < 1.0


@pytest.mark.slow
def test_walk_to_a_point_to_the_side_is_reached_and_certified():
    start = np.array(FLAT.start_xy)
    goal = start + (0.0, 1.5)
    res = _run(f"walk-to {goal[0]:g} {goal[1]:g}\n")
    end = res.trajectory.body_pos[-1, :2]
    assert res.status == "reached", res.reason
    assert np.linalg.norm(end - goal) <= 0.25 and "walk-to" in res.reason
    assert f"{SRC}:1" in res.reason


def test_walk_to_a_point_already_reached_takes_no_pace():
    x, y = FLAT.start_xy
    res = _run(f"walk-to {x + 0.1:g} {y:g}\n")
    assert res.status == "reached" and res.paces == 0 and len(res.trajectory) == 1


def test_walk_after_a_rotate_goes_along_the_new_heading():
    res = _run("rotate 90 lift=25\nwalk 2\n")
    traj = res.trajectory
    assert res.status == "completed", res.reason
    assert res.extra["optimiser_paces"] == 2 and res.extra["rotating_paces"] >= 2
    walked = traj.pace > res.paces - 2
    first = np.flatnonzero(walked)[0] - 1  # the row the walk starts from
    move = traj.body_pos[-1, :2] - traj.body_pos[first, :2]
    assert move[1] > 0.3 and abs(move[0]) < 0.2 * move[1]  # along +y
    assert abs(heading_deg(traj) - 90.0) < 1.0  # it kept its heading


@pytest.mark.slow
def test_cli_run_with_turn_and_walk_to_writes_a_trajectory_check_accepts(tmp_path, capsys):
    x, y = FLAT.start_xy
    moves = tmp_path / "nav.moves"
    moves.write_text(f"turn 45\nwalk-to {x:g} {y - 1.0:g}\n")
    out = tmp_path / "run"
    assert main(["run", str(moves), "--terrain", "flat", "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "reached" and summary["checker_ok"]
    traj = read_csv(out / "trajectory.csv")
    assert np.hypot(*(traj.body_pos[-1, :2] - (x, y - 1.0))) <= 0.25
    capsys.readouterr()
    assert main(["check", str(out / "trajectory.csv"), "--terrain", "flat"]) == 0
    assert "all invariants hold" in capsys.readouterr().out


def test_cli_bad_walk_to_is_one_error_line_and_writes_nothing(tmp_path, capsys):
    moves = tmp_path / "bad.moves"
    moves.write_text("turn 10\nwalk-to 1 nan\n")
    out = tmp_path / "run"
    assert main(["run", str(moves), "--terrain", "flat", "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{moves}:2: walk-to" in err[0]
    assert not out.exists()


@pytest.mark.slow
def test_plan_to_after_a_turn_crabs_along_x_keeping_the_heading():
    x0 = FLAT.start_xy[0]
    res = _run(f"turn 90\nplan-to {x0 + 1.0:g}\n")
    assert res.status == "reached", res.reason
    assert res.trajectory.body_pos[-1, 0] >= x0 + 1.0
    assert abs(heading_deg(res.trajectory) - 90.0) < 1.0


def _fake_knot(yaw: float):
    from ptinto_opt.planners.optimiser import Knot

    return Knot(np.zeros(3), 0.0, 0.0, np.zeros((6, 3)), yaw)


def test_turn_blocks_after_two_paces_that_turned_less_than_one_deg():
    from ptinto_opt.movement.steer import Stepped, turn_in_place

    yaws = [0.0, 0.3, 0.305, 0.31]  # one good pace, then two of 0.3 deg

    def step(pace, intent_of):
        start = _fake_knot(yaws[pace - 1])
        assert intent_of(start).direction == (0.0, 0.0)
        return Stepped(start, _fake_knot(yaws[pace]), 0.0)

    end = turn_in_place(step, 1, _fake_knot(0.0), math.radians(90.0), 400, "l:3")
    assert end.status == "blocked" and "2 paces in a row turned less than one Deg" in end.reason
    assert "l:3" in end.reason


def test_turn_that_cannot_be_planned_is_blocked_with_the_reason():
    from ptinto_opt.movement.steer import turn_in_place

    end = turn_in_place(lambda pace, intent_of: f"pace {pace}: no landing", 7,
                        _fake_knot(0.0), -1.0, 400, "l:1")
    assert end.status == "blocked" and "pace 7: no landing" in end.reason


def _same_paces(a, b) -> None:
    """Two trajectories with the same paces: rows, pace numbers and body path (1e-6)."""
    assert len(a) == len(b)
    assert np.array_equal(a.pace, b.pace)
    assert np.allclose(a.body_pos, b.body_pos, atol=1e-6, rtol=0.0)
    assert np.allclose(a.angles, b.angles, atol=1e-6, rtol=0.0)


@pytest.mark.parametrize("text, goal", [
    ("walk-to 12 2.5\n", (12.0, 2.5)),  # more paces than the search's window
    ("walk 1\nwalk-to 12 2.5\n", None),
    ("walk-to -5 2.5 180\n", None),
    pytest.param("walk-to 36 2.5\n", (36.0, 2.5), marks=pytest.mark.slow),  # 39 paces
])
@pytest.mark.slow
def test_a_walk_to_longer_than_the_search_window_keeps_every_row(text, goal):
    from ptinto_opt import plan
    from ptinto_opt.navigation.goals import Goal

    res = _run(text)  # certified by the checker
    assert res.status == "reached", res.reason
    assert res.paces > 10  # the search window is 10 paces
    counts = np.bincount(np.asarray(res.trajectory.pace))[1:]
    assert counts.min() > 2, counts  # no pace cut down to its last row
    if goal is not None:  # one walk-to: the same paces as `plan` to the same point
        ref = plan(FLAT, goal=Goal(*goal))
        assert ref.status == "reached"
        _same_paces(res.trajectory, ref.trajectory)


def test_cli_run_of_a_long_walk_to_writes_what_check_accepts(tmp_path, capsys):
    moves = tmp_path / "wt.moves"
    moves.write_text("walk-to 12 2.5\n")
    out = tmp_path / "o"
    assert main(["run", str(moves), "--terrain", "flat", "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "reached" and summary["checker_ok"], summary["reason"]
    assert not (out / "trajectory_rejected.csv").exists()
    capsys.readouterr()
    assert main(["check", str(out / "trajectory.csv"), "--terrain", "flat"]) == 0
