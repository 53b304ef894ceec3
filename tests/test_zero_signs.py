"""A value that prints as zero prints without a sign, in CSV output and in messages; a
rotate already within its end rule (less than 0.5 deg) takes no pace."""

from __future__ import annotations

import re

import numpy as np
import pytest

from ptinto_opt.cli import main
from ptinto_opt.input_limits import shown
from ptinto_opt.movement import parse_movement_list, run_movement_list
from ptinto_opt.navigation.goals import make_goal
from ptinto_opt.robot.trajectory import parse_csv_text, read_csv, trajectory_csv_text
from ptinto_opt.terrain.ground import load_terrain

NEGATIVE_ZERO = re.compile(r"(^|,)-0(\.0*)?(,|$)")


def test_no_field_of_a_trajectory_csv_reads_negative_zero(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["baseline", "--terrain", "flat", "--paces", "2", "--start-heading-deg",
                 "-0.0", "--out", str(out), "--quiet"]) == 0
    text = (out / "trajectory.csv").read_text()
    assert not any(NEGATIVE_ZERO.search(line) for line in text.splitlines())
    traj = read_csv(out / "trajectory.csv")
    again = parse_csv_text(trajectory_csv_text(traj), "again")
    assert np.array_equal(again.body_pos, traj.body_pos)
    assert np.array_equal(again.feet_world, traj.feet_world)


def test_tiny_negative_values_print_as_unsigned_zeros_and_others_keep_their_sign():
    traj = read_csv_rows()
    traj.body_pos[0] = [-1e-13, -4e-11, -2e-10]
    line = trajectory_csv_text(traj).splitlines()[1].split(",")
    assert line[4:7] == ["0.0000000000", "0.0000000000", "-0.0000000002"]


def read_csv_rows():
    commands = parse_movement_list("raise\nlower\n")
    return run_movement_list(commands, load_terrain("flat")).trajectory


@pytest.mark.parametrize("value, spec, text", [(-0.0, "g", "0"), (-0.04, ".1f", "0.0"),
                                               (-0.05, ".2f", "-0.05"), (-3.0, "g", "-3"),
                                               (-1e-17, ".3f", "0.000"), (2.0, "g", "2")])
def test_shown_drops_only_the_sign_of_a_zero(value, spec, text):
    assert shown(value, spec) == text


def test_a_goal_heading_of_minus_zero_reads_zero():
    goal = make_goal(load_terrain("flat"), (1.0, 2.5), 3.0, 2.5, None, -0.0)
    assert goal.describe().endswith(", heading 0 deg")


@pytest.mark.parametrize("angle", ["0.3", "-0.49"])
def test_a_rotate_within_the_end_rule_takes_no_pace(angle):
    run = run_movement_list(parse_movement_list(f"rotate {angle}\nraise\nlower\n"),
                            load_terrain("flat"))
    assert run.status == "completed", run.reason
    assert run.extra["rotating_paces"] == 0
    assert set(run.trajectory.pace.tolist()) == {1}
