"""The files the product reads (trajectory CSVs, summary.json, sweep.json) are bounded
before anything is allocated (docs/reliability.md, "Input limits"): oversized, endless,
deeply nested or out-of-range input is one error line and exit code 2 in every command
that reads it, within seconds and a few hundred MB."""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ptinto_opt import input_limits
from ptinto_opt.cli import main
from ptinto_opt.errors import LoadError, SweepError, TrajectoryFormatError
from ptinto_opt.jsonio import json_depth, parse_json, read_json
from ptinto_opt.robot.trajectory import COLUMNS, read_csv
from ptinto_opt.sweep.store import SweepStore
from ptinto_opt.sweep.tasks import SweepOptions

ROOT = Path(__file__).resolve().parent.parent
DEEP = b"[" * 200_000  # far beyond Python's recursion limit
READERS = ("check", "view", "show")


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """A one-pace baseline run on flat ground: trajectory.csv (with statics) and summary."""
    out = tmp_path_factory.mktemp("read") / "run"
    assert main(["baseline", "--terrain", "flat", "--paces", "1", "--out", str(out),
                 "--quiet"]) == 0
    return out


def _with(run_dir: Path, where: Path, cells: dict[str, str]) -> Path:
    """A copy of the run's trajectory with ``cells`` (column: text) in every row."""
    lines = (run_dir / "trajectory.csv").read_text().splitlines()
    header = lines[0].split(",")
    out = [lines[0]]
    for line in lines[1:]:
        fields = line.split(",")
        for name, text in cells.items():
            fields[header.index(name)] = text
        out.append(",".join(fields))
    where.mkdir(parents=True, exist_ok=True)
    path = where / "trajectory.csv"
    path.write_text("\n".join(out) + "\n")
    return path


def _argv(command: str, path: Path, tmp: Path) -> list[str]:
    out = [] if command == "check" else ["--out", str(tmp / f"o.{command}.html"
                                                   if command == "show" else tmp / "o.png")]
    return [command, str(path), "--terrain", "flat", *out]


def _refused(capsys, argv: list[str], pattern: str) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    lines = err.strip("\n").splitlines()
    assert len(lines) == 1 and lines[0].startswith("ptinto-opt: error: "), err
    assert pattern in lines[0], lines[0]
    return lines[0]


# --- the readers, in the library ---------------------------------------------------------

def test_json_depth_counts_brackets_outside_strings():
    assert json_depth(b"3") == 0
    assert json_depth(b'{"a": [[1], {"b": []}]}') == 4
    assert json_depth(b'["[[[[", "\\"[[[", {"k]": "{{"}]') == 2
    assert json_depth(DEEP) == 200_000


def test_json_nesting_up_to_the_limit_is_read_and_one_level_more_refused():
    depth = input_limits.MAX_JSON_DEPTH
    assert parse_json(b"[" * depth + b"]" * depth, "f", "summary", LoadError) == eval(
        "[" * depth + "]" * depth)
    with pytest.raises(LoadError, match=f"nests {depth + 1} levels deep, beyond the limit "
                                        f"of {depth}"):
        parse_json(b"[" * (depth + 1) + b"]" * (depth + 1), "f", "summary", LoadError)


@pytest.mark.parametrize("data", [DEEP, b"{", b"\xff", b"1" * 5000, b'{"a": 1}}'])
def test_every_json_parse_failure_is_the_error_class_given(data):
    with pytest.raises(SweepError, match="^f: "):
        parse_json(data, "f", "sweep record", SweepError)


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")
def test_json_and_trajectory_readers_stop_at_their_size_limits():
    with pytest.raises(LoadError, match="larger than the limit of 8388608 bytes"):
        read_json("/dev/zero", "summary", LoadError, input_limits.MAX_SUMMARY_BYTES)
    with pytest.raises(TrajectoryFormatError, match="larger than the limit of 33554432 bytes"):
        read_csv("/dev/zero")


def test_trajectory_rows_are_bounded_before_they_are_split(tmp_path):
    p = tmp_path / "rows.csv"
    p.write_text(",".join(COLUMNS) + "\n" + "\n" * input_limits.MAX_TRAJECTORY_ROWS + "x\n")
    rows = input_limits.MAX_TRAJECTORY_ROWS
    with pytest.raises(TrajectoryFormatError, match=f"{rows + 2} lines, "
                                                    "beyond the limit of a header and "
                                                    f"{rows} rows"):
        read_csv(p)


def test_positions_are_bounded_and_the_limit_itself_is_read(run_dir, tmp_path):
    edge = f"{-input_limits.MAX_TRAJECTORY_COORD_M:.1f}"
    assert read_csv(_with(run_dir, tmp_path / "a", {"foot_6_z_m": edge})).feet_world[
        0, 5, 2] == -input_limits.MAX_TRAJECTORY_COORD_M
    with pytest.raises(TrajectoryFormatError, match=r"line 2 \(foot_6_z_m\): -200000\.001 m "
                                                    r"is beyond the limit of \+-200000 m"):
        read_csv(_with(run_dir, tmp_path / "b", {"foot_6_z_m": "-200000.001"}))


@pytest.mark.parametrize("quat", [("0", "0", "0", "0"), ("1e-300", "0", "0", "0"),
                                  ("1e308", "1e308", "0", "0")])
def test_a_quaternion_that_cannot_be_normalised_is_a_format_error(run_dir, tmp_path, quat):
    path = _with(run_dir, tmp_path, dict(zip(COLUMNS[7:11], quat, strict=True)))
    with pytest.raises(TrajectoryFormatError, match=r"line 2: the body quaternion .* cannot "
                                                    r"be normalised"):
        read_csv(path)


def test_a_non_unit_quaternion_is_read_for_the_checker_to_flag(run_dir, tmp_path):
    path = _with(run_dir, tmp_path, {"body_qw": "2"})
    assert read_csv(path).quat_norm[0] == pytest.approx(2.0)
    assert main(["check", str(path), "--terrain", "flat"]) == 1


# --- the commands ----------------------------------------------------------------------

@pytest.mark.parametrize("command", READERS)
@pytest.mark.parametrize("cells, pattern", [
    ({"body_x_m": "1e308"}, "(body_x_m): 1e+308 m is beyond the limit"),
    ({"foot_3_y_m": "-1e308"}, "(foot_3_y_m): -1e+308 m is beyond the limit"),
    (dict.fromkeys(COLUMNS[7:11], "0"), "the body quaternion (0, 0, 0, 0) cannot be"),
])
def test_out_of_range_cells_are_one_error_line_in_every_reader(run_dir, tmp_path, capsys,
                                                               command, cells, pattern):
    path = _with(run_dir, tmp_path / "run", cells)
    _refused(capsys, _argv(command, path, tmp_path), pattern)
    assert not list(tmp_path.glob("o.*"))


def test_view_refuses_a_zero_quaternion_at_any_row(run_dir, tmp_path, capsys):
    path = _with(run_dir, tmp_path / "run", dict.fromkeys(COLUMNS[7:11], "0"))
    _refused(capsys, ["view", str(path), "--terrain", "flat", "--row", "3", "--out",
                      str(tmp_path / "v.png")], "cannot be normalised")


@pytest.mark.parametrize("command", READERS)
def test_a_deep_summary_beside_the_file_is_one_error_line(run_dir, tmp_path, capsys,
                                                          command):
    path = _with(run_dir, tmp_path / "run", {})
    (path.parent / "summary.json").write_bytes(DEEP)
    _refused(capsys, _argv(command, path, tmp_path), "summary nests 200000 levels deep")


def test_a_deep_sweep_record_is_a_sweep_error(tmp_path, capsys):
    out = tmp_path / "sweep"
    out.mkdir()
    (out / "sweep.json").write_bytes(DEEP)
    options = SweepOptions("step-up", (5,), None, ("baseline",))
    with pytest.raises(SweepError, match="sweep.json is not a sweep's record"):
        SweepStore(out, options)
    _refused(capsys, ["sweep", "--family", "step-up", "--values", "5", "--methods",
                      "baseline", "--out", str(out), "--quiet"], "not a sweep's record")
    assert SweepStore(out, options, restart=True).exists


# --- in a child process: time and memory -------------------------------------------------

# The CLI in a child, its peak resident memory written at exit from /proc/self/status
# (VmHWM belongs to the child's own address space; ru_maxrss of a child forked from this
# process would count this process's memory too).
LAUNCH = """
import sys
out = sys.argv[1]
code = 1
try:
    from ptinto_opt.cli import main
    code = main(sys.argv[2:])
finally:
    with open("/proc/self/status") as fh:
        hwm = [line.split()[1] for line in fh if line.startswith("VmHWM")]
    with open(out, "w") as fh:
        fh.write(hwm[0])
sys.exit(code)
"""


def _child(argv: list[str], cwd: Path) -> tuple[int, str, float, float]:
    """Run the CLI in a child process (address space capped at 2 GiB so that a reader
    without a bound fails fast); its exit code, stderr, wall time [s] and peak RSS [MB]."""
    def cap() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (2 * 2**30, 2 * 2**30))

    env = dict(os.environ, PYTHONPATH=str(ROOT))
    err, peak = cwd / "stderr.txt", cwd / "peak_kb.txt"
    started = time.perf_counter()
    with open(err, "wb") as fh:
        proc = subprocess.run([sys.executable, "-c", LAUNCH, str(peak), *argv], cwd=cwd,
                              env=env, stdout=subprocess.DEVNULL, stderr=fh,
                              preexec_fn=cap, check=False)
    return (proc.returncode, err.read_text(), time.perf_counter() - started,
            int(peak.read_text()) / 1024)


def _inputs(run_dir: Path, tmp: Path) -> dict[str, Path]:
    big = tmp / "big" / "trajectory.csv"
    big.parent.mkdir()
    with open(big, "wb") as fh:  # a header, then 100 MB of (sparse) zeros
        fh.write((",".join(COLUMNS) + "\n").encode())
        fh.truncate(100 * 10**6)
    deep = _with(run_dir, tmp / "deep", {})
    (deep.parent / "summary.json").write_bytes(DEEP)
    found = {"100 MB": big, "1e308": _with(run_dir, tmp / "far", {"body_x_m": "1e308"}),
             "zero quaternion": _with(run_dir, tmp / "q", dict.fromkeys(COLUMNS[7:11], "0")),
             "deep summary": deep}
    if os.path.exists("/dev/zero"):
        found["/dev/zero"] = Path("/dev/zero")
    return found


@pytest.mark.slow
@pytest.mark.parametrize("command", READERS)
def test_bad_files_are_refused_fast_in_little_memory(run_dir, tmp_path, command):
    for what, path in _inputs(run_dir, tmp_path).items():
        code, err, wall, peak = _child(_argv(command, path, tmp_path), tmp_path)
        lines = err.strip("\n").splitlines()
        assert code == 2 and len(lines) == 1, (what, err)
        assert lines[0].startswith("ptinto-opt: error: ") and "Traceback" not in err, what
        assert wall < 5.0 and peak < 500, (what, wall, peak)
        assert not list(tmp_path.glob("o.*")), what


def test_the_viewer_s_terrain_work_is_bounded_by_the_grid_however_far_a_run_reaches():
    from ptinto_opt.show.terrain import block_quads
    from ptinto_opt.terrain.ground import load_terrain

    terrain = load_terrain("paper")
    near = block_quads(terrain, (-1.0, -1.0), (8.0, 6.0))
    started = time.perf_counter()
    far = block_quads(terrain, (-input_limits.MAX_TRAJECTORY_COORD_M,) * 2,
                      (input_limits.MAX_TRAJECTORY_COORD_M,) * 2)
    assert time.perf_counter() - started < 2.0
    assert sorted(far) == sorted(near) and all(
        len(far[h]) == len(near[h]) for h in near) and near


def test_the_documented_file_limits_are_the_code_s():
    doc = (ROOT / "docs" / "reliability.md").read_text()
    section = doc.split("## Input limits", 1)[1].split("\n## ", 1)[0]
    for value in (input_limits.MAX_TRAJECTORY_BYTES, input_limits.MAX_TRAJECTORY_ROWS,
                  input_limits.MAX_TRAJECTORY_ROWS + 1, int(input_limits.MAX_TRAJECTORY_COORD_M),
                  input_limits.MAX_SUMMARY_BYTES, input_limits.MAX_SWEEP_JSON_BYTES,
                  input_limits.MAX_SWEEP_CSV_BYTES,
                  f"{input_limits.MIN_QUAT_NORM:g}", f"{input_limits.MAX_JSON_DEPTH} levels"):
        assert str(value) in section, value


def test_a_sweep_table_beyond_its_limit_is_a_sweep_error(tmp_path):
    out = tmp_path / "sweep"
    options = SweepOptions("step-up", (5,), None, ("baseline",))
    store = SweepStore(out, options)
    store.open()  # the record of a sweep begun
    store.close()
    with open(out / "sweep.csv", "wb") as f:  # sparse: nothing is written but its end
        f.truncate(input_limits.MAX_SWEEP_CSV_BYTES + 1)
    started = time.perf_counter()
    with pytest.raises(SweepError, match="sweep table"):
        SweepStore(out, options)
    assert time.perf_counter() - started < 5.0
