"""Movement lists: the format, its errors (parser and CLI), and runs as one trajectory."""

from __future__ import annotations

import dataclasses
import json
import math
import re

import numpy as np
import pytest

from ptinto_opt.cli import main
from ptinto_opt.errors import MovementListError
from ptinto_opt.movement import (
    Angles,
    Baseline,
    Height,
    Lower,
    PlanTo,
    Progress,
    Raise,
    Walk,
    knot_from_state,
    parse_movement_list,
    run_movement_list,
)
from ptinto_opt.planners.optimiser.params import PlannerParams, Search
from ptinto_opt.robot.geometry import TRIPODS
from ptinto_opt.robot.trajectory import read_csv
from ptinto_opt.terrain.ground import Terrain, load_terrain
from ptinto_opt.verify.checker import check_trajectory

SRC = "test.moves"

# --- parsing -------------------------------------------------------------------------


def test_every_command_with_comments_and_blank_lines():
    text = """# walk the paper's terrain

walk 3            # 3 paces with the optimiser
baseline 2 lift=25   # lift in cm
  baseline 1
raise
progress
lower
angles
height
raise lift=12.5
progress
lower
    # indented comment
plan-to 6.0
plan-to -1e1
"""
    assert parse_movement_list(text, SRC) == [
        Walk(SRC, 3, 3),
        Baseline(SRC, 4, 2, 25.0),
        Baseline(SRC, 5, 1, None),
        Raise(SRC, 6),
        Progress(SRC, 7),
        Lower(SRC, 8),
        Angles(SRC, 9),
        Height(SRC, 10),
        Raise(SRC, 11, 12.5),
        Progress(SRC, 12),
        Lower(SRC, 13),
        PlanTo(SRC, 15, 6.0),
        PlanTo(SRC, 16, -10.0),
    ]


def test_commands_are_frozen_and_name_their_line():
    cmd = parse_movement_list("\n\nwalk 2\n", SRC)[0]
    assert cmd.where == f"{SRC}:3" and cmd.name == "walk"
    with pytest.raises(dataclasses.FrozenInstanceError):
        cmd.paces = 5


# text, line of the error, what the message must say
BAD_LISTS = [
    ("walk 1\nfly 2\n", 2, "unknown command 'fly'"),
    ("Walk 1\n", 1, "unknown command"),
    ("walk\n", 1, "walk takes 1 argument"),
    ("walk 1 2\n", 1, "walk takes 1 argument"),
    ("# x\n\nprogress 3\n", 3, "progress takes 0 arguments"),
    ("raise 2\n", 1, "raise takes 0 arguments"),
    ("plan-to\n", 1, "plan-to takes 1 argument"),
    ("baseline lift=25\n", 1, "baseline takes 1 argument"),
    ("walk x\n", 1, "integer >= 1"),
    ("walk 0\n", 1, "integer >= 1"),
    ("walk -2\n", 1, "integer >= 1"),
    ("walk 2.5\n", 1, "integer >= 1"),
    ("baseline 2 lift=0\n", 1, "lift .* > 0"),
    ("baseline 2 lift=-5\n", 1, "lift .* > 0"),
    ("baseline 2 lift=abc\n", 1, "lift .* > 0"),
    ("raise lift=nan\nlower\n", 1, "lift .* > 0"),
    ("baseline 2 lift=25 lift=20\n", 1, "given twice"),
    ("baseline 2 height=3\n", 1, "unknown option 'height=3'"),
    ("walk 2 lift=25\n", 1, "unknown option"),
    ("plan-to abc\n", 1, "finite number"),
    ("plan-to inf\n", 1, "finite number"),
    ("plan-to 1e999\n", 1, "finite number"),
    ("# only comments\n\n", 2, "no commands"),
    ("progress\n", 1, "progress: no tripod is lifted"),
    ("walk 1\nlower\n", 2, "lower: no tripod is lifted"),
    ("raise\nprogress\nlower\nprogress\n", 4, "no tripod is lifted"),
    ("raise\nraise\n", 2, r"already lifted \(raise on line 1\)"),
    ("raise\nwalk 1\n", 2, r"walk: needs all six feet down.*line 1"),
    ("walk 1\nraise\nprogress\nplan-to 3\n", 4, "plan-to: needs all six feet down"),
    ("raise\nbaseline 1\n", 2, "baseline: needs all six feet down"),
    ("raise\nangles\n", 2, "angles: needs all six feet down"),
    ("raise\nheight\n", 2, "height: needs all six feet down"),
]


@pytest.mark.parametrize("text,line,pattern", BAD_LISTS)
def test_parser_errors_name_the_file_and_line(text, line, pattern):
    with pytest.raises(MovementListError, match=rf"^{SRC}:{line}: .*{pattern}"):
        parse_movement_list(text, SRC)


def _one_error_line(err: str) -> str:
    assert "Traceback" not in err
    lines = err.strip("\n").splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("ptinto-opt: error: "), err
    return lines[0]


def test_cli_errors_are_one_line_exit_2_and_write_nothing(tmp_path, capsys):
    for k, (text, line, pattern) in enumerate(BAD_LISTS):
        path = tmp_path / f"bad{k}.moves"
        path.write_text(text)
        out = tmp_path / f"out{k}"
        assert main(["run", str(path), "--terrain", "flat", "--out", str(out),
                     "--quiet"]) == 2
        msg = _one_error_line(capsys.readouterr().err)
        assert re.search(rf"error: {re.escape(str(path))}:{line}: .*{pattern}", msg), msg
        assert not out.exists()


def test_cli_missing_list_and_bad_start(tmp_path, capsys):
    out = tmp_path / "out"
    missing = tmp_path / "nope.moves"
    assert main(["run", str(missing), "--terrain", "flat", "--out", str(out)]) == 2
    assert "movement list not found" in _one_error_line(capsys.readouterr().err)
    good = tmp_path / "ok.moves"
    good.write_text("walk 1\n")
    assert main(["run", str(good), "--terrain", "flat", "--out", str(out),
                 "--start-x-m", "1.0"]) == 2
    assert "--start-y-m" in _one_error_line(capsys.readouterr().err)
    assert not out.exists()


def test_run_movements_checks_hand_built_sequences():
    with pytest.raises(MovementListError, match=r"^l:1: progress: no tripod"):
        run_movement_list([Progress("l", 1)], load_terrain("flat"))


# --- running -------------------------------------------------------------------------


def _assert_one_trajectory(traj, terrain, paces: int) -> None:
    report = check_trajectory(traj, terrain)
    assert report.ok, report.problems
    assert np.all(np.diff(traj.pace) >= 0) and traj.pace[0] == 1
    assert sorted(set(traj.pace.tolist())) == list(range(1, paces + 1))
    for p in range(1, paces + 1):
        rows = traj.pace == p
        lifted = ~traj.supp[rows]
        three = lifted.sum(axis=1) == 3
        swing = np.zeros(6, bool)
        swing[list(TRIPODS[(p - 1) % 2])] = True  # pace 1: {1,3,5}
        assert three.any(), p
        assert np.all(lifted[three] == swing), p


def test_end_to_end_on_flat_through_the_cli(tmp_path, capsys):
    text = ("raise      # pace 1, {1,3,5}, the paper's literal sections\n"
            "progress\n"
            "lower\n"
            "angles\n"
            "height\n"
            "walk 2     # paces 2 and 3, optimiser\n"
            "baseline 1 lift=25   # pace 4, {2,4,6}\n")
    path = tmp_path / "flat.moves"
    path.write_text(text)
    out = tmp_path / "out"
    assert main(["run", str(path), "--terrain", "flat", "--out", str(out), "--quiet"]) == 0
    terrain = load_terrain("flat")
    traj = read_csv(out / "trajectory.csv")
    _assert_one_trajectory(traj, terrain, 4)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["method"] == "movements" and summary["status"] == "completed"
    assert summary["paces"] == 4 and summary["checker_ok"] and summary["rows"] == len(traj)
    assert summary["optimiser_paces"] == 2 and summary["baseline_paces"] == 1
    assert summary["sections"] == 5 and summary["commands_run"] == 7
    assert {"raise", "progress", "lower"} <= set(traj.section[traj.pace == 1])
    assert traj.body_pos[-1, 0] > traj.body_pos[0, 0] + 1.0  # the optimiser's strides
    assert "completed" in capsys.readouterr().out


def test_plan_to_reaches_its_target_and_a_reached_target_takes_no_pace():
    terrain = load_terrain("flat")
    res = run_movement_list(parse_movement_list("plan-to 2.0\nplan-to 1.5\n", SRC), terrain)
    assert res.status == "reached" and res.method == "movements"
    assert res.trajectory.body_pos[-1, 0] >= 2.0
    _assert_one_trajectory(res.trajectory, terrain, res.paces)
    assert f"{SRC}:2" in res.reason
    again = run_movement_list(parse_movement_list("plan-to 0.5\n", SRC), terrain)
    assert again.status == "reached" and again.paces == 0 and len(again.trajectory) == 1


def test_plan_to_out_of_paces_ends_the_run():
    res = run_movement_list(parse_movement_list("plan-to 5.0\nwalk 3\n", SRC),
                            load_terrain("flat"), params=PlannerParams(search=Search(max_paces=1)))
    assert res.status == "paces_exhausted" and res.paces == 1
    assert f"{SRC}:1" in res.reason and res.extra["commands_run"] == 0


def test_a_blocked_section_ends_the_run_with_the_reason_not_an_exception():
    h = np.zeros((14, 10), dtype=int)
    h[4, :] = 60  # a wall at x = 2.0 m no leg can step onto
    wall = Terrain(h, "wall", (1.0, 2.5), 6.0)
    # The impasse (two consecutive stuck baseline paces) spans the two commands.
    res = run_movement_list(parse_movement_list("baseline 3 lift=25\nbaseline 3 lift=25\nwalk 1\n",
                                        SRC), wall)
    assert res.status == "blocked"
    assert "impasse at pace 4" in res.reason and f"{SRC}:2" in res.reason
    assert res.paces == 4 and res.extra["commands_run"] == 1
    report = check_trajectory(res.trajectory, wall)
    assert report.ok, report.problems


def test_an_optimiser_pace_after_a_partial_angles_section_is_certified():
    terrain = load_terrain("random:2")
    first = run_movement_list(parse_movement_list("baseline 2 lift=25\n", SRC), terrain)
    knot = knot_from_state(first.trajectory.state(len(first.trajectory) - 1))
    assert 1e-6 < abs(knot.yaw) < math.radians(0.1)  # the stepwise turn stopped short
    assert np.allclose(knot.rot, first.trajectory.body_rot[-1], atol=1e-12)
    # continuous with a yaw given: the same rotation, a whole turn on
    assert knot_from_state(first.trajectory.state(len(first.trajectory) - 1),
                           near=2 * math.pi).yaw == pytest.approx(knot.yaw + 2 * math.pi)
    res = run_movement_list(parse_movement_list("baseline 2 lift=25\nwalk 1\n", SRC), terrain)
    assert res.extra["optimiser_paces"] == 1, res.reason
    _assert_one_trajectory(res.trajectory, terrain, 3)
