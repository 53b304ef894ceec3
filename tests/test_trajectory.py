"""The trajectory CSV schema of PTINTO.md section 6, atomic writes."""

from __future__ import annotations

import os
import stat

import numpy as np
import pytest

from ptinto_opt.errors import TrajectoryFormatError
from ptinto_opt.robot.geometry import feet_local, rest_angles
from ptinto_opt.robot.trajectory import (
    COLUMNS,
    State,
    Trajectory,
    atomic_write_text,
    read_csv,
    write_csv,
    write_json,
)

# PTINTO.md section 6, spelled out.
SPEC_HEAD = ("pace, section, step, t_s, body_x_m, body_y_m, body_z_m, body_qw, body_qx, "
             "body_qy, body_qz").split(", ")
SPEC_LEG = ("supp_j, foot_j_x_m, foot_j_y_m, foot_j_z_m, a1_j_deg, a2_j_deg, a3_j_deg, "
            "hip_act_j_m, knee_act_j_m").split(", ")


def _rest_trajectory(n: int = 3) -> Trajectory:
    pos = np.array([1.0, 2.5, 1.1426])
    feet = pos + feet_local(rest_angles())
    s = State(1, "raise", pos, np.eye(3), rest_angles(), feet, np.ones(6, bool))
    return Trajectory.from_states([s] * n)


# --- the CSV schema --------------------------------------------------------------------

def test_columns_are_those_of_ptinto_md_section_6_in_order():
    expected = SPEC_HEAD + [c.replace("_j", f"_{j}") for j in range(1, 7) for c in SPEC_LEG]
    assert COLUMNS == expected
    assert len(COLUMNS) == 11 + 6 * 9


def test_written_csv_header_is_the_column_list(tmp_path):
    p = tmp_path / "t.csv"
    write_csv(p, _rest_trajectory())
    lines = p.read_text().splitlines()
    expected = SPEC_HEAD + [c.replace("_j", f"_{j}") for j in range(1, 7) for c in SPEC_LEG]
    assert lines[0] == ",".join(expected)
    assert len(lines) == 4
    first = dict(zip(expected, lines[1].split(","), strict=True))
    assert (first["pace"], first["section"], first["step"]) == ("1", "raise", "0")
    assert float(first["a2_3_deg"]) == pytest.approx(75.0)
    assert float(first["body_qw"]) == pytest.approx(1.0)


def test_step_counts_rows_and_time_increases(tmp_path):
    p = tmp_path / "t.csv"
    write_csv(p, _rest_trajectory(5))
    rows = [ln.split(",") for ln in p.read_text().splitlines()[1:]]
    assert [int(r[2]) for r in rows] == [0, 1, 2, 3, 4]
    t = [float(r[3]) for r in rows]
    assert t[0] == 0.0 and all(b > a for a, b in zip(t[:-1], t[1:], strict=True))


def test_reading_a_file_with_a_wrong_header_fails(tmp_path):
    p = tmp_path / "t.csv"
    write_csv(p, _rest_trajectory())
    lines = p.read_text().splitlines()
    lines[0] = lines[0].replace("body_qw", "body_w")
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(TrajectoryFormatError, match="line 1"):
        read_csv(p)


def test_reading_a_row_with_an_unknown_section_names_the_line(tmp_path):
    p = tmp_path / "t.csv"
    write_csv(p, _rest_trajectory())
    lines = p.read_text().splitlines()
    lines[2] = lines[2].replace(",raise,", ",jump,", 1)
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(TrajectoryFormatError, match=r"line 3\b.*jump"):
        read_csv(p)


def test_reading_a_missing_file_fails(tmp_path):
    with pytest.raises(TrajectoryFormatError, match="not found"):
        read_csv(tmp_path / "none.csv")


# --- atomic writes ---------------------------------------------------------------------

def test_atomic_write_leaves_only_the_target(tmp_path):
    target = tmp_path / "out" / "trajectory.csv"
    write_csv(target, _rest_trajectory())
    write_json(tmp_path / "out" / "summary.json", {"a": 1})
    atomic_write_text(target, "replaced\n")
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["summary.json",
                                                                  "trajectory.csv"]
    assert target.read_text() == "replaced\n"


def test_failed_atomic_write_keeps_the_old_file_and_leaves_no_temp(tmp_path, monkeypatch):
    target = tmp_path / "a.txt"
    target.write_text("old\n")

    def broken_replace(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError, match="disk full"):
        atomic_write_text(target, "new\n")
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]
    assert target.read_text() == "old\n"


def test_atomic_write_gives_the_permissions_of_an_ordinary_write(tmp_path):
    ordinary = tmp_path / "plain.txt"
    ordinary.write_text("x")
    atomic = tmp_path / "atomic.txt"
    atomic_write_text(atomic, "x")
    assert stat.S_IMODE(atomic.stat().st_mode) == stat.S_IMODE(ordinary.stat().st_mode)
