"""Output errors name what the user gave (never a temporary), in one line, and leave --out
as it was; an output directory holding anything else is refused; summary.json is strict."""

from __future__ import annotations

import errno
import io
import json
import os
import resource
import signal
import subprocess
import sys
from dataclasses import replace

import pytest
from test_outputs import ENV, hidden, snapshot

from ptinto_opt import fileio
from ptinto_opt.cli import main
from ptinto_opt.fileio import atomic_write_text, output_set
from ptinto_opt.planners.baseline import walk_stepwise
from ptinto_opt.robot.trajectory import write_json
from ptinto_opt.runs.export import RUN_FILES, certify_and_export
from ptinto_opt.terrain.ground import load_terrain

BASELINE = ["baseline", "--terrain", "flat", "--paces", "1", "--quiet"]


def _one_line(err: str) -> str:
    lines = err.strip("\n").splitlines()
    assert len(lines) == 1 and lines[0].startswith("ptinto-opt: error: "), err
    return lines[0]


@pytest.fixture
def old_run(tmp_path):
    """``tmp_path/out`` holding an earlier run's set."""
    out = tmp_path / "out"
    assert main([*BASELINE, "--out", str(out)]) == 0
    return out


def test_a_directory_holding_other_files_is_refused_before_planning(old_run, capsys):
    capsys.readouterr()
    (old_run / "notes.txt").write_text("mine")
    before = snapshot(old_run.parent)
    assert main([*BASELINE, "--out", str(old_run)]) == 2
    line = _one_line(capsys.readouterr().err)
    assert f"{old_run}: holds notes.txt" in line
    assert snapshot(old_run.parent) == before


def test_the_current_directory_is_refused(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main([*BASELINE, "--out", "."]) == 2
    assert "current directory" in _one_line(capsys.readouterr().err)
    assert list(tmp_path.iterdir()) == []


def test_a_full_disk_names_the_file_and_leaves_out_as_it_was(old_run, monkeypatch, capsys):
    class Full(io.StringIO):
        def write(self, text):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    capsys.readouterr()
    before = snapshot(old_run.parent)
    monkeypatch.setattr(fileio, "open", lambda *args, **kwargs: Full(), raising=False)
    assert main([*BASELINE, "--out", str(old_run)]) == 2
    line = _one_line(capsys.readouterr().err)
    assert line == f"ptinto-opt: error: No space left on device: {old_run / 'trajectory.csv'}"
    assert snapshot(old_run.parent) == before


def _small_files() -> None:
    resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # the write fails (EFBIG) instead


def test_a_write_the_system_refuses_names_the_file(old_run):
    before = snapshot(old_run.parent)
    proc = subprocess.run([sys.executable, "-m", "ptinto_opt.cli", *BASELINE, "--out", "out"],
                          cwd=old_run.parent, env=ENV, capture_output=True, text=True,
                          timeout=120, preexec_fn=_small_files)
    assert proc.returncode == 2, proc.stderr
    assert _one_line(proc.stderr) == "ptinto-opt: error: File too large: out/trajectory.csv"
    assert snapshot(old_run.parent) == before


def test_view_into_a_directory_names_it(old_run, tmp_path, capsys):
    target = tmp_path / "pictures"
    target.mkdir()
    assert main(["view", str(old_run / "trajectory.csv"), "--terrain", "flat", "--out",
                 str(target)]) == 2
    assert _one_line(capsys.readouterr().err) == (
        f"ptinto-opt: error: --out {target}: is a directory, give a file name")
    with pytest.raises(IsADirectoryError) as caught:  # below the CLI, the same name
        atomic_write_text(target, "text")
    assert caught.value.filename == str(target)
    assert list(target.iterdir()) == [] and hidden(tmp_path) == []


def test_a_temporary_of_an_ended_process_is_removed_by_the_next_write(tmp_path):
    ended = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                           capture_output=True, text=True, check=True)
    dead = tmp_path / f".view.tmp-{int(ended.stdout)}-0123abcd.png"
    live = tmp_path / f".view.tmp-{os.getpid()}-0123abcd.png"  # a write under way
    dead.write_text("killed half-way")
    live.write_text("being written")
    atomic_write_text(tmp_path / "view.png", "picture")
    assert sorted(p.name for p in tmp_path.iterdir()) == [live.name, "view.png"]


def test_an_error_in_the_set_leaves_out_as_it_was(old_run):
    before = snapshot(old_run.parent)
    with pytest.raises(ValueError), output_set(old_run, RUN_FILES) as stage:
        atomic_write_text(stage / "summary.json", "{}")
        raise ValueError("the run broke before its set was complete")
    assert snapshot(old_run.parent) == before


def _strict(text: str):
    def refuse(name):
        raise AssertionError(f"{name} in summary.json")
    return json.loads(text, parse_constant=refuse)


def test_summary_json_is_strict_where_a_figure_is_undefined(tmp_path):
    terrain = load_terrain("flat")
    result = walk_stepwise(terrain, max_paces=1)
    supp = result.trajectory.supp.copy()
    supp[3] = False  # a row without a support polygon: no stability margin
    broken = replace(result, trajectory=replace(result.trajectory, supp=supp),
                     extra={"lift_cm": float("nan"), "per_pace": [1.0, float("inf")]})
    record = certify_and_export(broken, terrain, tmp_path / "out")
    assert record["min_stability_margin_m"] == float("-inf")  # in memory, as computed
    summary = _strict((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "check_failed"
    assert summary["min_stability_margin_m"] is None
    assert summary["lift_cm"] is None and summary["per_pace"] == [1.0, None]


def test_write_json_maps_every_non_finite_number_to_null(tmp_path):
    write_json(tmp_path / "x.json", {"a": float("nan"), "b": {"c": [float("-inf"), 2.5]}})
    assert _strict((tmp_path / "x.json").read_text()) == {"a": None, "b": {"c": [None, 2.5]}}
