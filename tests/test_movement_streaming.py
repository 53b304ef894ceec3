"""``run`` streams: each pace's rows go to the sink (``trajectory.csv`` in the CLI) as the
pace ends, the run keeping only its last row, so memory does not grow with the list; the
rows, the certificate and the summary are those of the run kept whole."""

from __future__ import annotations

import json
import tracemalloc

import numpy as np
import pytest

from ptinto_opt.cli import main
from ptinto_opt.movement import parse_movement_list, run_movement_list
from ptinto_opt.planners.optimiser.params import Search
from ptinto_opt.robot.trajectory import Trajectory
from ptinto_opt.runs.export import certify_and_export
from ptinto_opt.terrain.ground import load_terrain

SRC = "test.moves"
FLAT = load_terrain("flat")
# every kind of command: sections, optimiser, baseline, steered and rotating paces
LIST = ("rotate -20 lift=25\nraise\nprogress\nlower\nangles\nheight\nwalk 2\n"
        "baseline 1 lift=25\nwalk-to 2.2 2.5\n")
FIELDS = ("pace", "section", "body_pos", "body_rot", "angles", "feet_world", "supp")


def _same_rows(a: Trajectory, b: Trajectory) -> bool:
    return len(a) == len(b) and all(np.array_equal(getattr(a, k), getattr(b, k))
                                    for k in FIELDS)


@pytest.mark.slow
def test_each_paces_rows_reach_the_sink_when_it_ends_and_the_run_keeps_one_row():
    commands = parse_movement_list(LIST, SRC)
    parts: list[Trajectory] = []
    at_report: list[tuple[int, int]] = []  # (pace reported, pace of the last row sunk)

    def report(pace: int) -> None:
        at_report.append((pace, int(parts[-1].pace[-1])))

    res = run_movement_list(commands, FLAT, sink=parts.append, progress=report)
    whole = run_movement_list(commands, FLAT)
    assert res.status == whole.status == "reached", whole.reason
    assert (res.reason, res.paces, res.extra) == (whole.reason, whole.paces, whole.extra)
    assert _same_rows(Trajectory.concatenate(parts), whole.trajectory)
    assert len(parts[0]) == 1  # the rest row, before any command
    # a walk-to's paces are final once its search has moved on, at most its window on
    assert at_report and all(0 <= pace - last <= Search().window_paces
                             for pace, last in at_report), at_report
    assert sum(pace == last for pace, last in at_report) >= 8, at_report  # the rest: at once
    assert len(res.trajectory) == 1
    assert _same_rows(res.trajectory, whole.trajectory.slice(len(whole.trajectory) - 1))
    assert res.heading_deg == whole.heading_deg


def _peak_bytes(text: str) -> int:
    """The most memory [bytes] Python allocated while running ``text`` with a sink that
    drops the rows."""
    commands = parse_movement_list(text, SRC)
    tracemalloc.start()
    try:
        run_movement_list(commands, FLAT, sink=lambda part: None)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_a_streamed_runs_memory_does_not_grow_with_its_paces():
    _peak_bytes("walk 1\n")  # the planner's problems, built once per process
    short, long = _peak_bytes("walk 3\nbaseline 3\n"), _peak_bytes("walk 12\nbaseline 12\n")
    # kept whole, the 4 times longer run would hold about 3 times as much
    assert long < 1.25 * short, (short, long)


def test_cli_run_writes_what_the_run_kept_whole_would_export(tmp_path, capsys):
    moves = tmp_path / "list.moves"
    moves.write_text(LIST)
    assert main(["run", str(moves), "--terrain", "flat", "--out", str(tmp_path / "cli"),
                 "--quiet"]) == 0
    whole = run_movement_list(parse_movement_list(LIST, str(moves)), FLAT)
    certify_and_export(whole, FLAT, tmp_path / "whole")
    csv = "trajectory.csv"
    assert (tmp_path / "cli" / csv).read_bytes() == (tmp_path / "whole" / csv).read_bytes()

    def summary(where: str) -> dict:
        record = json.loads((tmp_path / where / "summary.json").read_text())
        return {k: v for k, v in record.items() if not k.endswith("time_s") and k != "files"}

    assert summary("cli") == summary("whole")
    assert sorted(p.name for p in (tmp_path / "cli").iterdir()) == ["summary.json",
                                                                    "trajectory.csv"]
