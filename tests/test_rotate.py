"""The baseline's rotation and headings (PTINTO.md section 7): ``rotate A`` paces, the
turned rest pose, a straight walk along a heading, and the summary's path and heading."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ptinto_opt.cli import main
from ptinto_opt.errors import MovementListError, StartError
from ptinto_opt.movement import Rotate, parse_movement_list, run_movement_list
from ptinto_opt.planners.baseline import Walker, rotate, walk_stepwise
from ptinto_opt.robot.frames import heading, rot_x, rotation_angle
from ptinto_opt.robot.geometry import DEG_STEP, PTINTO
from ptinto_opt.robot.trajectory import read_csv
from ptinto_opt.runs.metrics import path_length_m
from ptinto_opt.terrain.ground import Terrain, load_terrain
from ptinto_opt.verify.checker import check_trajectory

FLAT = load_terrain("flat")


def _rotate(terrain: Terrain, angle_deg: float, lift: float | None, start=None,
            max_paces: int = 60):
    start = terrain.start_xy if start is None else start
    w = Walker(terrain, PTINTO, start, 0.0)

    def at(n: int) -> Walker:
        w.pace = n
        return w

    return rotate(at, math.radians(angle_deg), lift, 1, max_paces), w.trajectory()


@pytest.mark.parametrize("angle", [90.0, 180.0, -90.0])
@pytest.mark.parametrize("lift", [None, 0.25])
def test_rotate_turns_in_place_to_the_angle_and_passes_the_checker(angle, lift):
    end, traj = _rotate(FLAT, angle, lift)
    assert end.status == "completed", end.reason
    assert abs(math.degrees(end.turned) - angle) < 0.5
    want = math.remainder(angle, 360.0) if abs(angle) != 180 else 180.0
    assert abs(math.degrees(float(heading(traj.body_rot[-1]))) - want) < 0.5
    # In place: the body centre comes back over its start.
    assert np.abs(traj.body_pos[-1, :2] - FLAT.start_xy).max() < 1e-9
    report = check_trajectory(traj, FLAT)
    assert report.ok, report.problems


def test_turn_section_yaws_the_body_at_most_one_deg_per_step_and_keeps_stance_feet():
    _, traj = _rotate(FLAT, 45.0, 0.25)
    turn = np.flatnonzero(traj.section == "turn")
    assert len(turn) >= 10
    for i in turn:
        step = rotation_angle(traj.body_rot[i - 1].T @ traj.body_rot[i])
        assert step <= DEG_STEP + 1e-12
        # The body turns about its own vertical axis only (Lz unchanged).
        assert np.allclose(traj.body_rot[i][:, 2], traj.body_rot[i - 1][:, 2], atol=1e-12)
        supp = traj.supp[i] & traj.supp[i - 1]
        assert np.abs(traj.feet_world[i, supp] - traj.feet_world[i - 1, supp]).max() < 1e-9
    # Every rotating pace is raise, turn, lower, angles, height, in that order.
    order = [traj.section[0]] + [s for k, s in enumerate(traj.section[1:])
                                 if s != traj.section[k]]
    assert set(order) <= {"raise", "turn", "lower", "angles", "height"}
    assert order[:3] == ["raise", "turn", "lower"]


def test_lift_25_turns_at_least_as_far_per_pace_as_the_literal_raise():
    literal, _ = _rotate(FLAT, 180.0, None)
    lifted, _ = _rotate(FLAT, 180.0, 0.25)
    assert lifted.last_pace <= literal.last_pace


def test_rotate_next_to_a_pillar_ends_blocked_after_two_short_paces():
    h = np.zeros((9, 9), dtype=int)
    h[5, 6] = 150  # where foot 1 swings to when the body turns counter-clockwise
    terrain = Terrain(h, "pillar", (2.25, 2.25), 8.0)
    end, _ = _rotate(terrain, 90.0, None)
    assert end.status == "blocked"
    assert "2 rotating paces in a row turned less than one Deg" in end.reason
    assert math.degrees(end.turned) < 89.0


def test_a_start_heading_turns_the_rest_pose_and_the_checker_accepts_it():
    res = walk_stepwise(FLAT, lift=0.25, max_paces=3, start_heading=math.radians(90.0))
    traj = res.trajectory
    assert math.degrees(float(heading(traj.body_rot[0]))) == pytest.approx(90.0)
    # Straight along the heading: +y, x unchanged.
    assert traj.body_pos[-1, 1] - traj.body_pos[0, 1] > 0.3
    assert abs(traj.body_pos[-1, 0] - traj.body_pos[0, 0]) < 1e-6
    assert abs(math.degrees(float(heading(traj.body_rot[-1]))) - 90.0) < 1e-6
    assert check_trajectory(traj, FLAT).ok


def test_the_checker_still_refuses_a_tilted_first_row():
    traj = walk_stepwise(FLAT, lift=0.25, max_paces=1).trajectory
    tilted = traj.slice(0)
    tilted.body_rot[0] = rot_x(0.05)
    report = check_trajectory(tilted, FLAT)
    assert any("invariant 0" in p for p in report.problems)


def test_a_start_heading_that_puts_a_foot_on_a_block_is_a_start_error():
    h = np.zeros((9, 9), dtype=int)
    h[5, 6] = 20  # clear of the rest feet at heading 0, under leg 1's at heading 20
    terrain = Terrain(h, "step", (2.25, 2.25), 8.0)
    walk_stepwise(terrain, lift=0.25, max_paces=1)
    with pytest.raises(StartError, match="not flat"):
        walk_stepwise(terrain, lift=0.25, max_paces=1, start_heading=math.radians(20.0))


# --- movement lists and the CLI --------------------------------------------------------


def test_rotate_in_a_movement_list_then_walks_along_the_new_heading():
    commands = parse_movement_list("rotate 90 lift=25\nbaseline 3 lift=25\n", "t.moves")
    assert commands[0] == Rotate("t.moves", 1, 90.0, 25.0)
    res = run_movement_list(commands, FLAT)
    traj = res.trajectory
    assert res.status == "completed", res.reason
    assert res.extra["rotating_paces"] >= 2 and res.extra["baseline_paces"] == 3
    assert abs(math.degrees(float(heading(traj.body_rot[-1]))) - 90.0) < 0.5
    assert traj.body_pos[-1, 1] - traj.body_pos[0, 1] > 0.3
    assert check_trajectory(traj, FLAT).ok


@pytest.mark.parametrize("line, message", [
    ("rotate", "rotate takes 1 argument"),
    ("rotate 0", "must be a finite number, not 0"),
    ("rotate nan", "must be a finite number"),
    ("rotate 4000", "within +-3600"),
    ("rotate 90 lift=0", "lift (cm) must be a finite number > 0"),
    ("rotate 90 speed=2", "unknown option"),
])
def test_bad_rotate_lines_name_the_line(line, message):
    with pytest.raises(MovementListError, match=r"t\.moves:2: ") as err:
        parse_movement_list(f"baseline 1\n{line}\n", "t.moves")
    assert message in str(err.value)


def test_summary_reports_path_length_and_heading(tmp_path, capsys):
    moves = tmp_path / "turn.moves"
    moves.write_text("rotate -90 lift=25\nbaseline 2 lift=25\n")
    out = tmp_path / "run"
    assert main(["run", str(moves), "--terrain", "flat", "--out", str(out), "--quiet",
                 "--start-heading-deg", "30"]) == 0
    record = json.loads((out / "summary.json").read_text())
    assert abs(record["heading_deg"] - (-60.0)) < 0.5
    traj_path = path_length_m(read_csv(out / "trajectory.csv"))
    assert record["path_length_m"] == pytest.approx(traj_path, abs=1e-6)
    assert record["path_length_m"] > 0.2
    # x advance of a walk along -60 deg: half its length.
    assert record["distance_m"] == pytest.approx(0.5 * record["path_length_m"], rel=0.05)


@pytest.mark.parametrize("value", ["nan", "inf", "361", "abc"])
def test_bad_start_heading_is_one_error_line(tmp_path, capsys, value):
    out = tmp_path / "run"
    code = main(["baseline", "--terrain", "flat", "--out", str(out), "--quiet",
                 "--start-heading-deg", value])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "error" in err[0]
    assert not out.exists()


def test_top_view_draws_the_heading_arrow_and_the_title_names_the_heading():
    import matplotlib.pyplot as plt

    from ptinto_opt.viz.draw import HEADING_ARROW, Robot2D
    from ptinto_opt.viz.scene import robot_frames
    from ptinto_opt.viz.views import frame_title

    traj = walk_stepwise(FLAT, lift=0.25, max_paces=1,
                         start_heading=math.radians(120.0)).trajectory
    frame = robot_frames(traj, [0])[0]
    assert math.degrees(frame.heading) == pytest.approx(120.0)
    assert "heading 120.0 deg" in frame_title(frame, FLAT, len(traj))
    fig, ax = plt.subplots()
    try:
        top = Robot2D(ax, "top")
        top.update(frame)
        tip = top.heading.get_xy() - frame.body_pos[:2]
        far = tip[np.argmax(np.hypot(tip[:, 0], tip[:, 1]))]
        assert np.hypot(*far) == pytest.approx(HEADING_ARROW, abs=1e-6)
        assert math.degrees(math.atan2(far[1], far[0])) == pytest.approx(120.0, abs=1e-6)
    finally:
        plt.close(fig)
