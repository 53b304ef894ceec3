"""The ``ptinto-opt`` command: bad input, baseline export, check of good and tampered files."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ptinto_opt.cli import main
from ptinto_opt.robot.trajectory import COLUMNS, STATICS_COLUMNS

SUMMARY_KEYS = {"method", "terrain", "status", "reason", "paces", "distance_m",
                "min_stability_margin_m", "wall_time_s"}


def _terrain_text(rows: np.ndarray) -> str:
    return "\n".join(",".join(str(v) for v in r) for r in rows) + "\n"


def _not_flat() -> str:
    rows = np.zeros((14, 10), dtype=int)
    rows[3, 6] = 5  # under foot 1 at the default start (1.0 m, 2.5 m)
    return _terrain_text(rows)


# name, file text (None: no file), what the message must name besides the file
BAD_TERRAINS = [
    ("missing", None, []),
    ("empty", "", []),
    ("ragged", "0,0,0\n0,0,0\n0,0\n", [r"row 3\b"]),
    ("non_integer", "0,0,0\n0,2.5,0\n", [r"row 2\b", r"column 2\b"]),
    ("negative", "0,0,0\n0,0,0\n-10,0,0\n", [r"row 3\b", r"column 1\b"]),
    ("nan", "0,nan,0\n", [r"row 1\b", r"column 2\b"]),
    ("underscore_digits", "0,1_0,0\n", [r"row 1\b", r"column 2\b"]),
    ("absurd_height", "0,0,99999999999999999999\n", [r"row 1\b", r"column 3\b"]),
    ("start_not_flat", _not_flat(), [r"start", r"\b5\b"]),
]


def _bad_terrain(tmp_path: Path, name: str, text: str | None) -> Path:
    p = tmp_path / f"{name}.csv"
    if text is not None:
        p.write_text(text)
    return p


def _assert_one_error_line(err: str) -> str:
    assert "Traceback" not in err
    lines = err.strip("\n").splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("ptinto-opt: error:"), err
    return lines[0]


def _assert_nothing_written(out: Path) -> None:
    assert not out.exists() or not any(out.iterdir()), list(out.iterdir())


@pytest.mark.parametrize("name,text,named", BAD_TERRAINS, ids=[b[0] for b in BAD_TERRAINS])
def test_bad_terrain_is_one_error_line_exit_2_and_no_output(tmp_path, capsys, name, text,
                                                            named):
    terrain = _bad_terrain(tmp_path, name, text)
    out = tmp_path / "out"
    code = main(["baseline", "--terrain", str(terrain), "--paces", "2", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    line = _assert_one_error_line(err)
    assert str(terrain) in line
    for pattern in named:
        assert re.search(pattern, line), line
    _assert_nothing_written(out)


@pytest.mark.parametrize("name,text,named", BAD_TERRAINS[:-1],
                         ids=[b[0] for b in BAD_TERRAINS[:-1]])
def test_check_with_a_bad_terrain_is_exit_2(tmp_path, capsys, baseline_dir, name, text,
                                            named):
    terrain = _bad_terrain(tmp_path, name, text)
    code = main(["check", str(baseline_dir / "trajectory.csv"), "--terrain", str(terrain)])
    assert code == 2
    _assert_one_error_line(capsys.readouterr().err)


def test_console_script_is_installed_and_reports_bad_input_in_one_line(tmp_path):
    exe = shutil.which("ptinto-opt")
    assert exe, "the ptinto-opt console script is not on PATH (pip install -e .)"
    terrain = _bad_terrain(tmp_path, "ragged", "0,0\n0\n")
    out = tmp_path / "out"
    proc = subprocess.run([exe, "baseline", "--terrain", str(terrain), "--out", str(out)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert proc.stdout == ""
    line = _assert_one_error_line(proc.stderr)
    assert str(terrain) in line and "row 2" in line
    _assert_nothing_written(out)


def test_module_entry_point_runs_the_same_main(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "ptinto_opt.cli", "check",
                           str(tmp_path / "none.csv"), "--terrain", "flat"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    _assert_one_error_line(proc.stderr)


# --- baseline and check ----------------------------------------------------------------

@pytest.fixture(scope="module")
def baseline_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("cli") / "flat"
    t0 = time.perf_counter()
    assert main(["baseline", "--terrain", "flat", "--paces", "2", "--out", str(out),
                 "--quiet"]) == 0
    (out.parent / "elapsed_s").write_text(repr(time.perf_counter() - t0))
    return out


def test_baseline_writes_trajectory_and_summary(baseline_dir):
    assert (baseline_dir / "trajectory.csv").is_file()
    summary = json.loads((baseline_dir / "summary.json").read_text())
    assert SUMMARY_KEYS <= set(summary), SUMMARY_KEYS - set(summary)
    assert summary["method"] == "baseline"
    assert summary["terrain"] == "flat"
    assert summary["paces"] == 2
    assert summary["status"] == "paces_exhausted"  # 2 paces cannot walk 5 m
    assert isinstance(summary["reason"], str) and summary["reason"]
    assert summary["distance_m"] > 0
    assert summary["min_stability_margin_m"] > 0
    elapsed = float((baseline_dir.parent / "elapsed_s").read_text())
    assert 0 < summary["wall_time_s"] <= elapsed + 1e-4  # the planning, within the command


def test_baseline_trajectory_follows_the_schema(baseline_dir):
    lines = (baseline_dir / "trajectory.csv").read_text().splitlines()
    assert lines[0].split(",") == COLUMNS + STATICS_COLUMNS
    first = lines[1].split(",")
    assert first[:3] == ["1", "raise", "0"]
    paces = {int(ln.split(",")[0]) for ln in lines[1:]}
    assert paces == {1, 2}
    x = [float(ln.split(",")[4]) for ln in lines[1:]]
    summary = json.loads((baseline_dir / "summary.json").read_text())
    assert x[-1] - x[0] == pytest.approx(summary["distance_m"], abs=1e-6)


def test_baseline_prints_a_summary(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["baseline", "--terrain", "flat", "--paces", "1", "--out", str(out),
                 "--quiet"]) == 0
    captured = capsys.readouterr()
    assert "baseline on flat" in captured.out
    assert captured.err == ""


def test_check_accepts_the_baseline_trajectory(baseline_dir, capsys):
    code = main(["check", str(baseline_dir / "trajectory.csv"), "--terrain", "flat"])
    out = capsys.readouterr().out
    assert code == 0, out
    assert not re.search(r"^invariant \d", out, re.M), out
    assert "all invariants hold" in out


def _tampered(src: Path, dst: Path, edit) -> int:
    """Copy the CSV with ``edit(fields)`` applied to one supported row; returns its step."""
    lines = src.read_text().splitlines()
    col = {c: i for i, c in enumerate(COLUMNS)}
    for k, line in enumerate(lines[1:], start=0):
        fields = line.split(",")
        if k >= 5 and fields[col["supp_1"]] == "1" and fields[1] == "progress":
            edit(fields, col)
            lines[k + 1] = ",".join(fields)
            dst.write_text("\n".join(lines) + "\n")
            return k
    raise AssertionError("no supported row of leg 1 in a progress section")


def _lines_of(out: str, invariant: int) -> list[str]:
    return [ln for ln in out.splitlines() if ln.startswith(f"invariant {invariant} ")]


def test_check_finds_a_supported_foot_lowered_by_5_cm(baseline_dir, tmp_path, capsys):
    def lower(fields, col):
        fields[col["foot_1_z_m"]] = f"{float(fields[col['foot_1_z_m']]) - 0.05:.10f}"

    bad = tmp_path / "lowered.csv"
    row = _tampered(baseline_dir / "trajectory.csv", bad, lower)
    code = main(["check", str(bad), "--terrain", "flat"])
    out = capsys.readouterr().out
    assert code == 1
    floor = _lines_of(out, 4)
    assert floor and re.search(rf"\brow {row}\b", floor[0]), out
    geometry = _lines_of(out, 2)
    assert geometry and re.search(rf"\brow {row}\b", geometry[0]), out


def test_check_finds_an_angle_outside_table_one(baseline_dir, tmp_path, capsys):
    def bend(fields, col):
        fields[col["a2_1_deg"]] = "95.0000000000"

    bad = tmp_path / "bent.csv"
    row = _tampered(baseline_dir / "trajectory.csv", bad, bend)
    code = main(["check", str(bad), "--terrain", "flat"])
    out = capsys.readouterr().out
    assert code == 1
    ranges = _lines_of(out, 1)
    assert ranges and re.search(rf"\brow {row}\b", ranges[0]), out
    assert "A2" in ranges[0] and "95" in ranges[0]


def test_check_of_a_trajectory_on_the_wrong_terrain_fails(baseline_dir, tmp_path, capsys):
    terrain = tmp_path / "plateau.csv"
    terrain.write_text(_terrain_text(np.full((14, 10), 10, dtype=int)))
    code = main(["check", str(baseline_dir / "trajectory.csv"), "--terrain", str(terrain)])
    out = capsys.readouterr().out
    assert code == 1  # every foot is 10 cm below the plateau from the first row
    floor = _lines_of(out, 4)
    assert floor and re.search(r"\brow 0\b", floor[0]), out


# --- bad arguments ---------------------------------------------------------------------

@pytest.mark.parametrize("argv", [
    ["baseline", "--terrain", "no/such/terrain.csv", "--out", "{out}"],
    ["baseline", "--terrain", "flat", "--paces", "0", "--out", "{out}"],
    ["baseline", "--terrain", "flat", "--paces", "-3", "--out", "{out}"],
    ["baseline", "--terrain", "flat", "--paces", "two", "--out", "{out}"],
    ["baseline", "--terrain", "random:abc", "--out", "{out}"],
    ["baseline", "--terrain", "flat", "--lift-cm", "0", "--out", "{out}"],
    ["baseline", "--terrain", "flat", "--start-x-m", "1.0", "--out", "{out}"],
    ["baseline", "--out", "{out}"],
    ["baseline", "--terrain", "flat", "--out", "{out}", "--bogus"],
    ["check", "{out}/none.csv", "--terrain", "flat"],
    ["nonsense"],
    [],
], ids=["unknown_terrain_file", "paces_0", "paces_negative", "paces_not_int",
        "bad_random_spec", "lift_0", "start_x_without_y", "no_terrain", "unknown_option",
        "missing_trajectory", "unknown_command", "no_command"])
def test_bad_arguments_exit_2_with_one_line(tmp_path, capsys, argv):
    out = tmp_path / "out"
    code = main([a.replace("{out}", str(out)) for a in argv])
    assert code == 2
    _assert_one_error_line(capsys.readouterr().err)
    _assert_nothing_written(out)


def test_check_of_a_malformed_csv_is_exit_2(baseline_dir, tmp_path, capsys):
    bad = tmp_path / "short.csv"
    lines = (baseline_dir / "trajectory.csv").read_text().splitlines()
    lines[3] = ",".join(lines[3].split(",")[:-1])
    bad.write_text("\n".join(lines) + "\n")
    code = main(["check", str(bad), "--terrain", "flat"])
    assert code == 2
    line = _assert_one_error_line(capsys.readouterr().err)
    assert str(bad) in line and "line 4" in line


@pytest.mark.parametrize("option, value", [("--lift-cm", "nan"), ("--lift-cm", "inf"),
                                           ("--start-x-m", "nan"), ("--goal-x-m", "inf")])
def test_non_finite_numbers_are_one_error_line(tmp_path, capsys, option, value):
    out = tmp_path / "out"
    args = ["baseline", "--terrain", "flat", "--paces", "1", "--out", str(out), option, value]
    if option == "--start-x-m":
        args += ["--start-y-m", "2.5"]
    assert main(args) == 2
    _assert_one_error_line(capsys.readouterr().err)
    _assert_nothing_written(out)


def test_an_output_directory_that_is_a_file_is_one_error_line(tmp_path, capsys):
    out = tmp_path / "taken"
    out.write_text("not a directory")
    assert main(["baseline", "--terrain", "flat", "--paces", "1", "--out", str(out)]) == 2
    _assert_one_error_line(capsys.readouterr().err)
    assert out.read_text() == "not a directory"


def _traj_with(tmp_path, baseline_dir, edit) -> Path:
    lines = (baseline_dir / "trajectory.csv").read_text().splitlines()
    rows = [ln.split(",") for ln in lines[1:]]
    edit(rows)
    p = tmp_path / "edited.csv"
    p.write_text("\n".join([lines[0]] + [",".join(r) for r in rows]) + "\n")
    return p


@pytest.mark.parametrize("column, value, message", [
    ("foot_1_x_m", "nan", r"line 3, column \d+ \(foot_1_x_m\)"),
    ("body_x_m", "inf", r"line 3, column 5 \(body_x_m\)"),
    ("step", "7", r"line 3: step"),
    ("pace", "1.5", r"line 3: pace"),
    ("supp_2", "0.7", r"line 3: a supp_j"),
])
def test_check_refuses_a_file_off_the_schema_in_one_line(tmp_path, capsys, baseline_dir,
                                                         column, value, message):
    c = COLUMNS.index(column)

    def edit(rows):
        rows[1][c] = value

    p = _traj_with(tmp_path, baseline_dir, edit)
    assert main(["check", str(p), "--terrain", "flat"]) == 2
    assert re.search(message, _assert_one_error_line(capsys.readouterr().err))


def test_check_flags_a_quaternion_that_is_not_unit(tmp_path, capsys, baseline_dir):
    c = COLUMNS.index("body_qw")

    def edit(rows):
        rows[2][c] = "2.0"

    p = _traj_with(tmp_path, baseline_dir, edit)
    assert main(["check", str(p), "--terrain", "flat"]) == 1
    assert re.search(r"invariant 7 .*row 2\b.*unit quaternion", capsys.readouterr().out)


def test_check_refuses_a_binary_file_in_one_line(tmp_path, capsys):
    p = tmp_path / "binary.csv"
    p.write_bytes(b"\xff\xfe\x00\x81" * 100)
    assert main(["check", str(p), "--terrain", "flat"]) == 2
    _assert_one_error_line(capsys.readouterr().err)
