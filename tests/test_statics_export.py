"""Statics in the exports and in ``check``: section 8's columns and summary fields, the
checks 9-13 on tampered files, the load options and their errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ptinto_opt.cli import main
from ptinto_opt.errors import TrajectoryFormatError
from ptinto_opt.robot.trajectory import (
    COLUMNS,
    STATICS_COLUMNS,
    parse_csv_text,
    read_csv,
    trajectory_csv_text,
)
from ptinto_opt.statics.stream import compute_statics
from ptinto_opt.terrain.ground import load_terrain
from ptinto_opt.verify.checker import check_trajectory

STATICS_KEYS = {"payload_kg", "payload_at_m", "mu", "actuator_work_J", "cost_of_transport",
                "peak_hip_force_N", "peak_knee_force_N", "peak_a1_torque_Nm",
                "statics_time_s"}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("statics") / "run"
    assert main(["baseline", "--terrain", "flat", "--paces", "2", "--lift-cm", "25",
                 "--out", str(out), "--quiet"]) == 0
    return out


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ptinto-opt: error: "), err
    return lines[0]


def test_the_export_carries_the_statics_columns_and_summary_fields(run_dir):
    header = (run_dir / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header == COLUMNS + STATICS_COLUMNS
    assert header[len(COLUMNS):len(COLUMNS) + 6] == [
        "fx_1_N", "fy_1_N", "fz_1_N", "tau_a1_1_Nm", "hip_force_1_N", "knee_force_1_N"]
    summary = json.loads((run_dir / "summary.json").read_text())
    assert STATICS_KEYS <= set(summary), STATICS_KEYS - set(summary)
    traj = read_csv(run_dir / "trajectory.csv")
    st = compute_statics(traj)  # from the file's own states: what was written
    np.testing.assert_allclose(traj.foot_force, st.foot_force, atol=1e-5)
    np.testing.assert_allclose(traj.hip_force, st.hip_force, atol=1e-5)
    assert summary["actuator_work_J"] == pytest.approx(st.work_j, rel=1e-6)
    assert summary["payload_kg"] == 0 and summary["mu"] == 0.5
    assert summary["peak_hip_force_N"] == pytest.approx(np.abs(st.hip_force).max(), abs=1e-3)
    # A planning time leaves the statics out: they are timed on their own.
    assert summary["statics_time_s"] > 0


def test_files_with_and_without_the_statics_columns_are_read_and_partial_ones_refused(
        run_dir):
    text = (run_dir / "trajectory.csv").read_text()
    traj = parse_csv_text(text)
    assert traj.has_statics
    bare = trajectory_csv_text(traj.slice(0).with_statics(None, None, None, None))
    assert bare.splitlines()[0].split(",") == COLUMNS
    assert not parse_csv_text(bare).has_statics
    lines = text.splitlines()
    cut = len(COLUMNS) + 6  # section 6's columns and leg 1's statics only
    partial = "\n".join(",".join(ln.split(",")[:cut]) for ln in lines) + "\n"
    with pytest.raises(TrajectoryFormatError, match="6 of PTINTO.md section 8's 36"):
        parse_csv_text(partial, "f.csv")
    # A streamed part without the header: its fields say whether the columns are there.
    part = parse_csv_text("\n".join(lines[5:9]) + "\n", first_row=4)
    np.testing.assert_array_equal(part.hip_force, traj.hip_force[4:8])


def test_a_file_without_the_statics_columns_checks_as_before(run_dir, tmp_path, capsys):
    traj = read_csv(run_dir / "trajectory.csv")
    bare = tmp_path / "plain.csv"
    bare.write_text(trajectory_csv_text(traj.slice(0).with_statics(None, None, None, None)))
    assert main(["check", str(bare), "--terrain", "flat"]) == 0
    out = capsys.readouterr().out
    assert "all invariants hold" in out and "statics (" not in out
    assert len(out.strip().splitlines()) == 1


def test_check_verifies_the_statics_and_reports_the_loads(run_dir, capsys):
    assert main(["check", str(run_dir / "trajectory.csv"), "--terrain", "flat"]) == 0
    out = capsys.readouterr().out
    assert "all invariants hold" in out
    assert "statics (payload 0 kg at 0,0,0 m, mu 0.5): peak hip force" in out
    assert "(summary: " in out  # the work was checked against summary.json


def _tamper(src: Path, dst: Path, edit) -> Path:
    """A copy of the run with its CSV edited by ``edit(traj)`` (summary.json beside)."""
    dst.mkdir()
    traj = read_csv(src / "trajectory.csv")
    edit(traj)
    (dst / "trajectory.csv").write_text(trajectory_csv_text(traj))
    (dst / "summary.json").write_text((src / "summary.json").read_text())
    return dst / "trajectory.csv"


def _broken(out: str) -> set[int]:
    return {int(ln.split()[1]) for ln in out.splitlines() if ln.startswith("invariant ")}


def _set(traj, name: str, index, value) -> None:
    a = getattr(traj, name).copy()
    a[index] = value
    setattr(traj, name, a)


@pytest.mark.parametrize("edit, expect", [
    (lambda t: _set(t, "hip_force", (7, 2), t.hip_force[7, 2] + 5.0), {12}),
    (lambda t: _set(t, "a1_torque", (3, 0), 2.0), {12}),
    (lambda t: _set(t, "foot_force", (5, 0), [0.0, 0.0, 3.0]), {9, 11, 12}),  # leg 1 swings
    (lambda t: _set(t, "foot_force", (5, 1, 2), t.foot_force[5, 1, 2] + 2.0), {9, 12}),
    (lambda t: _set(t, "foot_force", (5, 1, 0), t.foot_force[5, 1, 2]), {9, 10, 12}),
], ids=["hip_force", "a1_torque", "swing_foot_force", "unbalanced", "friction"])
def test_check_finds_tampered_statics(run_dir, tmp_path, capsys, edit, expect):
    path = _tamper(run_dir, tmp_path / "t", edit)
    assert main(["check", str(path), "--terrain", "flat"]) == 1
    out = capsys.readouterr().out
    assert _broken(out) == expect, out


def test_check_holds_the_work_to_the_summary(run_dir, tmp_path, capsys):
    path = _tamper(run_dir, tmp_path / "w", lambda t: None)
    summary = json.loads((run_dir / "summary.json").read_text())
    summary["actuator_work_J"] *= 1.02
    (path.parent / "summary.json").write_text(json.dumps(summary))
    assert main(["check", str(path), "--terrain", "flat"]) == 1
    out = capsys.readouterr().out
    assert _broken(out) == {13} and "actuator_work_J" in out
    # Load options on the line leave the work check on: the work needs no loads.
    assert main(["check", str(path), "--terrain", "flat", "--mu", "0.5"]) == 1
    assert _broken(capsys.readouterr().out) == {13}


def test_a_payload_is_carried_into_the_forces_the_margin_and_check(tmp_path, capsys):
    out = tmp_path / "p"
    assert main(["baseline", "--terrain", "flat", "--paces", "1", "--lift-cm", "25",
                 "--payload-kg", "80", "--payload-at-m", "0.3,0,0.1", "--mu", "0.6",
                 "--out", str(out), "--quiet"]) == 0
    capsys.readouterr()
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["payload_kg"], summary["payload_at_m"], summary["mu"]) == (
        80.0, [0.3, 0.0, 0.1], 0.6)
    traj = read_csv(out / "trajectory.csv")
    weight = traj.foot_force[..., 2].sum(axis=1)
    np.testing.assert_allclose(weight, (234 + 80) * 9.81, atol=1e-3)
    # The payload forward moves the centre of mass and so the margin.
    alone = check_trajectory(traj.slice(0).with_statics(None, None, None, None),
                             load_terrain("flat"))
    assert summary["min_stability_margin_m"] != pytest.approx(alone.min_margin_m, abs=1e-4)
    # check reads the loads beside the file; other loads given on the line break it.
    assert main(["check", str(out / "trajectory.csv"), "--terrain", "flat"]) == 0
    assert "payload 80 kg at 0.3,0,0.1 m, mu 0.6" in capsys.readouterr().out
    assert main(["check", str(out / "trajectory.csv"), "--terrain", "flat",
                 "--payload-kg", "0"]) == 1
    assert 9 in _broken(capsys.readouterr().out)
    # An option given replaces that value alone: the others still come from the summary.
    assert main(["check", str(out / "trajectory.csv"), "--terrain", "flat",
                 "--mu", "0.7"]) == 0
    said = capsys.readouterr().out
    assert "payload 80 kg at 0.3,0,0.1 m, mu 0.7" in said and "(summary: " in said


def test_a_payload_the_robot_cannot_stand_with_is_one_error_line(tmp_path, capsys):
    out = tmp_path / "heavy"
    assert main(["baseline", "--terrain", "flat", "--paces", "1", "--payload-kg", "1000",
                 "--payload-at-m", "2,0,0", "--out", str(out), "--quiet"]) == 2
    line = _one_line(capsys.readouterr().err)
    assert "row 0 (pace 1, section raise): no static equilibrium" in line
    assert "outside the support polygon" in line
    assert not out.exists()


@pytest.mark.parametrize("command", ["baseline", "plan", "compare", "run", "check"])
@pytest.mark.parametrize("option, value", [
    ("--payload-kg", "-1"), ("--payload-kg", "nan"), ("--payload-kg", "5000"),
    ("--payload-at-m", "1,2"), ("--payload-at-m", "0,0,9"), ("--payload-at-m", "a,b,c"),
    ("--mu", "0"), ("--mu", "inf")])
def test_bad_load_options_are_one_error_line_and_nothing_written(tmp_path, capsys, run_dir,
                                                                 command, option, value):
    out = tmp_path / "out"
    if command == "check":
        args = ["check", str(run_dir / "trajectory.csv")]
    elif command == "run":
        moves = tmp_path / "l.moves"
        moves.write_text("raise\n")
        args = ["run", str(moves), "--out", str(out)]
    else:
        args = [command, "--out", str(out), "--paces", "1"]
    assert main(args + ["--terrain", "flat", option, value]) == 2
    _one_line(capsys.readouterr().err)
    assert not out.exists()
