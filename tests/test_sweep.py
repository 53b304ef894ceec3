"""``ptinto-opt sweep``: one row per run, the same table however it runs (one process, two,
a Dask LocalCluster), resumed after an interruption, failing runs kept as rows, bad input
one line with nothing written, no process or connection left behind."""

from __future__ import annotations

import contextlib
import csv
import fcntl
import json
import os
import signal
import socket
import subprocess
import sys
import time
from multiprocessing import resource_tracker
from pathlib import Path

import psutil
import pytest
from test_outputs import interruptible

from ptinto_opt.cli import main
from ptinto_opt.errors import PtintoError
from ptinto_opt.sweep import LocalPool, SweepOptions, Task, sweep_options
from ptinto_opt.sweep.row import COLUMNS, ERROR, STATUSES, run_task
from ptinto_opt.sweep.store import FORMAT, HEADER

ROOT = Path(__file__).resolve().parent.parent
# Cheap: both baselines blocked within a few paces, the optimiser down both steps at once.
STEPS = ["--family", "step-up", "--values", "30,40"]
BASELINES = ["--methods", "baseline,baseline_lift25"]
MIXED = ["--family", "step-down", "--values", "20,30", "--methods",
         "optimised,baseline_lift25"]
RANDOM = ["--family", "random", "--values", "30,25", "--seeds", "2", "--methods",
          "baseline_lift25"]


def _rows(out: Path) -> list[dict]:
    with open(out / "sweep.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def _timeless(out: Path) -> list[dict]:
    """sweep.csv without wall_time_s, the one column that may differ between runs."""
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in _rows(out)]


def _sweep(out: Path, *args: str) -> int:
    return main(["sweep", *args, "--out", str(out), "--quiet"])


def _one_error_line(err: str) -> str:
    assert "Traceback" not in err
    lines = err.strip("\n").splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("ptinto-opt: error:"), err
    return lines[0]


def _alive(procs: list[psutil.Process], wait_s: float = 10.0) -> list[psutil.Process]:
    """Those of ``procs`` still running after up to ``wait_s`` (multiprocessing's resource
    tracker ends a moment after the process it served)."""
    deadline = time.monotonic() + wait_s
    while True:
        alive = [p for p in procs if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
        if not alive or time.monotonic() > deadline:
            return alive
        time.sleep(0.1)


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def mixed_one(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sweep") / "one"
    assert _sweep(out, *MIXED, "--jobs", "1") == 0
    return out


@pytest.fixture(scope="module")
def baselines(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sweep") / "baselines"
    assert _sweep(out, *STEPS, *BASELINES, "--jobs", "2") == 0
    return out


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(host="127.0.0.1", n_workers=2, threads_per_worker=1,
                                  processes=True, dashboard_address=None,
                                  worker_dashboard_address=None) as c:
        yield c


# --- what a sweep writes --------------------------------------------------------------

@pytest.mark.slow
def test_a_sweep_writes_a_row_per_method_value_and_seed_its_options_summary_and_plots(
        tmp_path, capsys):
    out = tmp_path / "random"
    assert _sweep(out, *RANDOM, "--jobs", "2") == 0
    rows = _rows(out)
    assert list(rows[0]) == list(COLUMNS)
    assert [(r["method"], r["value"], r["seed"]) for r in rows] == [
        ("baseline_lift25", v, s) for v in ("25", "30") for s in ("1", "2")]
    assert all(r["family"] == "random" and r["status"] in STATUSES and r["reason"]
               for r in rows)
    assert all(r["status"] != ERROR for r in rows)
    record = json.loads((out / "sweep.json").read_text())
    assert record == {"format": FORMAT, "family": "random", "values": [25, 30], "seeds": 2,
                      "methods": ["baseline_lift25"]}
    summary = (out / "summary.md").read_text()
    assert "| baseline_lift25 | 30 | 2 | 0/2 (0%) |" in summary
    assert "random:SEED:20x10:AMP" in summary
    for name in ("success.png", "time.png"):
        assert (out / name).read_bytes()[:4] == b"\x89PNG"
    printed = capsys.readouterr().out
    assert "ran 4 runs, 0 were done before" in printed and str(out / "sweep.csv") in printed


@pytest.mark.slow
def test_a_sweep_row_has_the_numbers_of_the_plan_summary(tmp_path, mixed_one):
    assert main(["plan", "--terrain", "step-down:20", "--out", str(tmp_path / "p"),
                 "--quiet"]) == 0
    summary = json.loads((tmp_path / "p" / "summary.json").read_text())
    row = next(r for r in _rows(mixed_one) if r["method"] == "optimised"
               and r["value"] == "20")
    assert row["status"] == summary["status"] == "reached"
    assert row["reason"] == summary["reason"]
    assert int(row["paces"]) == summary["paces"]
    for key in ("distance_m", "mean_stride_m", "min_stability_margin_m"):
        assert float(row[key]) == pytest.approx(summary[key], abs=1e-6), key


@pytest.mark.slow
def test_the_table_is_the_same_with_one_process_two_processes_and_a_dask_cluster(
        tmp_path, mixed_one, cluster):
    two = tmp_path / "two"
    assert _sweep(two, *MIXED, "--jobs", "2") == 0
    dask = tmp_path / "dask"
    assert _sweep(dask, *MIXED, "--scheduler", cluster.scheduler_address) == 0
    assert len(_timeless(mixed_one)) == 4
    assert _timeless(two) == _timeless(mixed_one)
    assert _timeless(dask) == _timeless(mixed_one)
    assert (dask / "summary.md").is_file()


@pytest.mark.slow
def test_the_dask_sweep_leaves_no_client_on_the_scheduler(tmp_path, cluster):
    assert _sweep(tmp_path / "d", *STEPS, "--methods", "baseline_lift25", "--scheduler",
                  cluster.scheduler_address) == 0
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        clients = [c for c in cluster.scheduler.clients if c != "fire-and-forget"]
        if not clients:
            break
        time.sleep(0.1)
    assert not clients


@pytest.mark.slow
def test_a_local_sweep_leaves_no_worker_process(tmp_path):
    resource_tracker.ensure_running()  # this process's own, for its whole life: not the sweep's
    before = {p.pid for p in psutil.Process().children(recursive=True)}
    assert _sweep(tmp_path / "s", *STEPS, "--methods", "baseline_lift25", "--jobs", "2") == 0
    left = [p for p in psutil.Process().children(recursive=True) if p.pid not in before]
    assert not _alive(left), [p.cmdline() for p in _alive(left)]


# --- resuming ---------------------------------------------------------------------------

def _copy(src: Path, dst: Path) -> Path:
    dst.mkdir()
    for name in ("sweep.json", "sweep.csv"):
        (dst / name).write_bytes((src / name).read_bytes())
    return dst


@pytest.mark.slow
def test_an_interrupted_sweep_runs_only_its_missing_rows_and_ends_as_a_fresh_one(
        tmp_path, baselines, capsys):
    out = _copy(baselines, tmp_path / "cut")
    lines = (out / "sweep.csv").read_text().splitlines(keepends=True)
    assert len(lines) == 5  # header and 4 rows
    # Rows 1 and 3 done; a kill while writing row 2 left half of it without its newline.
    kept = [lines[1], lines[3]]
    (out / "sweep.csv").write_text(lines[0] + "".join(kept) + lines[2][:20])
    (out / "summary.md").write_text("stale")
    capsys.readouterr()
    assert main(["sweep", *STEPS, *BASELINES, "--out", str(out), "--jobs", "1"]) == 0
    captured = capsys.readouterr()
    assert "resuming" in captured.err and "2 of 4 runs already done" in captured.err
    assert "1 unfinished line(s) dropped" in captured.err
    assert "ran 2 runs, 2 were done before" in captured.out
    final = (out / "sweep.csv").read_text().splitlines(keepends=True)
    assert final[1] == lines[1] and final[3] == lines[3]  # kept as written, not rerun
    assert _timeless(out) == _timeless(baselines)
    assert (out / "summary.md").read_text() != "stale"


@pytest.mark.slow
def test_error_rows_are_run_again_when_the_sweep_is_resumed(tmp_path, baselines, capsys):
    out = _copy(baselines, tmp_path / "err")
    rows = _rows(out)
    rows[0].update(status=ERROR, reason="OSError: disk on fire", paces="")
    with open(out / "sweep.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=COLUMNS, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    assert main(["sweep", *STEPS, *BASELINES, "--out", str(out), "--jobs", "1"]) == 0
    captured = capsys.readouterr()
    assert "3 of 4 runs already done (1 error row(s) to run again)" in captured.err
    assert "ran 1 runs" in captured.out
    assert _timeless(out) == _timeless(baselines)


@pytest.mark.slow
def test_other_options_on_a_sweep_directory_are_an_error_unless_restart(
        tmp_path, baselines, capsys):
    out = _copy(baselines, tmp_path / "other")
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert _sweep(out, "--family", "step-up", "--values", "30", *BASELINES) == 2
    line = _one_error_line(capsys.readouterr().err)
    assert "holds another sweep" in line and "--restart" in line and "30,40" in line
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert _sweep(out, "--family", "step-up", "--values", "30", *BASELINES, "--jobs", "1",
                  "--restart") == 0
    assert [(r["method"], r["value"]) for r in _rows(out)] == [
        ("baseline", "30"), ("baseline_lift25", "30")]
    assert json.loads((out / "sweep.json").read_text())["values"] == [30]


@pytest.mark.slow
def test_a_directory_that_is_not_a_sweep_or_is_in_use_is_refused(tmp_path, baselines,
                                                                  capsys):
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    assert _sweep(foreign, *STEPS, *BASELINES, "--restart") == 2
    assert "not a sweep" in _one_error_line(capsys.readouterr().err)
    assert [p.name for p in foreign.iterdir()] == ["notes.txt"]
    busy = _copy(baselines, tmp_path / "busy")
    fd = os.open(busy, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)  # as a sweep writing to it holds it
        assert _sweep(busy, *STEPS, *BASELINES) == 2
        assert "another sweep" in _one_error_line(capsys.readouterr().err)
    finally:
        os.close(fd)


# --- failing runs are rows ----------------------------------------------------------------

def flaky_run(task: Task) -> dict:
    """A row function whose worker dies on value 30, raises on value 40 (in a worker)."""
    if task.value == 30 and task.method == "baseline":
        os._exit(3)
    if task.value == 40 and task.method == "baseline":
        raise MemoryError("no room")
    return run_task(task)


@pytest.mark.slow
def test_a_run_that_raises_or_kills_its_worker_is_an_error_row_and_the_sweep_goes_on():
    tasks = SweepOptions("step-up", (30, 40), None, ("baseline", "baseline_lift25")).tasks()
    with LocalPool(2) as pool:
        rows = {t.key: row for t, row in pool.run(flaky_run, tasks)}
    assert sorted(rows) == sorted(t.key for t in tasks)
    died, raised = rows[("baseline", "30", "")], rows[("baseline", "40", "")]
    assert died["status"] == raised["status"] == ERROR
    assert "worker process" in died["reason"] and "died" in died["reason"]
    assert raised["reason"] == "MemoryError: no room"
    assert all(rows[("baseline_lift25", v, "")]["status"] == "blocked" for v in ("30", "40"))


def test_a_ptinto_error_in_a_run_is_its_reason_and_a_refused_trajectory_is_check_failed(
        monkeypatch):
    import ptinto_opt.planners.methods
    import ptinto_opt.runs.export

    task = Task("baseline_lift25", "step-up", 40, None)

    def refuse(result, terrain, loads=None):
        return {"status": "check_failed", "planner_status": "reached", "reason": "done",
                "checker_problems": ["invariant 8 (...): first broken at row 3"],
                "paces": 2, "distance_m": 0.5, "mean_stride_m": 0.25,
                "min_stability_margin_m": float("-inf"), "wall_time_s": 0.01}

    monkeypatch.setattr(ptinto_opt.runs.export, "certified_summary", refuse)
    row = run_task(task)
    assert row["status"] == "check_failed"
    assert "invariant 8" in row["reason"] and "reached" in row["reason"]
    assert row["min_stability_margin_m"] == ""  # undefined: an empty cell, never -inf

    def fail(*args, **kwargs):
        raise PtintoError("the solver\nfell over")

    monkeypatch.setattr(ptinto_opt.planners.methods, "run_method", fail)
    row = run_task(task)
    assert row["status"] == ERROR
    assert row["reason"] == "PtintoError: the solver fell over"  # one line


# --- bad input ----------------------------------------------------------------------------

BAD = {
    "unknown_family": (["--family", "cliff", "--values", "10"], "cliff"),
    "unknown_method": (["--family", "bump", "--values", "10", "--methods", "astar"], "astar"),
    "empty_values": (["--family", "bump", "--values", ""], "--values"),
    "a_missing_value": (["--family", "bump", "--values", "10,,20"], "--values"),
    "non_integer_value": (["--family", "bump", "--values", "10,2.5"], "2.5"),
    "negative_value": (["--family", "bump", "--values", "-10"], "-10"),
    "amp_not_in_5_cm_steps": (["--family", "random", "--values", "12"], "multiple of 5"),
    "height_beyond_the_limit": (["--family", "trench", "--values", "20000"], "limit"),
    "no_seeds": (["--family", "random", "--values", "20", "--seeds", "0"], "--seeds"),
    "seeds_for_a_family": (["--family", "bump", "--values", "10", "--seeds", "3"], "random"),
    "no_jobs": (["--family", "bump", "--values", "10", "--jobs", "0"], "--jobs"),
    "jobs_and_scheduler": (["--family", "bump", "--values", "10", "--jobs", "2",
                            "--scheduler", "tcp://127.0.0.1:8786"], "not both"),
    "bad_scheduler_address": (["--family", "bump", "--values", "10", "--scheduler",
                               "http://127.0.0.1:1"], "--scheduler"),
    "unreachable_scheduler": (["--family", "bump", "--values", "10", "--scheduler",
                               f"tcp://127.0.0.1:{_closed_port()}", "--scheduler-timeout-s",
                               "1"], "--scheduler"),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_input_is_one_error_line_exit_2_and_nothing_written(tmp_path, capsys, name):
    args, named = BAD[name]
    out = tmp_path / "out"
    assert main(["sweep", *args, "--out", str(out)]) == 2
    captured = capsys.readouterr()
    assert named in _one_error_line(captured.err)
    assert captured.out == ""
    assert not out.exists()


@pytest.mark.parametrize("answer", [None, b"HTTP/1.0 400 Bad request\r\n\r\n" * 4,
                                    b"\xff" * 64])
def test_an_endpoint_that_is_no_scheduler_is_one_error_line_not_a_hang(tmp_path, capsys,
                                                                        answer):
    # Something listening that never answers (Dask's own connect waits for its handshake
    # without a deadline) or answers what no scheduler would, as the dashboard's port.
    import threading

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(4)
    held = []

    def serve() -> None:
        while True:
            try:
                conn, _ = server.accept()
            except OSError:
                return
            held.append(conn)
            if answer is not None:
                conn.sendall(answer)

    threading.Thread(target=serve, daemon=True).start()
    out = tmp_path / "out"
    args = ["sweep", "--family", "bump", "--values", "10", "--out", str(out),
            "--scheduler", f"tcp://127.0.0.1:{server.getsockname()[1]}",
            "--scheduler-timeout-s", "1"]
    code = []
    runner = threading.Thread(target=lambda: code.append(main(args)), daemon=True)
    runner.start()
    runner.join(60)  # far beyond the 1 s asked for: alive now means it hangs
    try:
        assert not runner.is_alive() and code == [2]
        captured = capsys.readouterr()
        assert "--scheduler tcp://127.0.0.1:" in _one_error_line(captured.err)
        assert not out.exists()
    finally:
        server.close()
        for conn in held:
            conn.close()


def test_options_name_the_same_sweep_whatever_their_order():
    a = sweep_options("step-up", "40,30,30", None, "baseline_lift25,optimised")
    b = sweep_options("step-up", "30,40", None, "optimised,baseline_lift25")
    assert a == b and a.values == (30, 40) and a.methods == ("optimised", "baseline_lift25")
    assert HEADER == ",".join(COLUMNS)


# --- Ctrl-C, imports ----------------------------------------------------------------------

def _sweep_args(out: Path) -> list[str]:
    """A two-worker sweep of 10 runs into ``out``, as a command line."""
    return [sys.executable, "-m", "ptinto_opt.cli", "sweep", "--family", "step-up",
            "--values", "20,30,40,50,60", "--methods", "baseline,baseline_lift25",
            "--jobs", "2", "--out", str(out), "--quiet"]


def _until_a_row(out: Path, timeout_s: float = 60.0) -> None:
    """Wait until the sweep in ``out`` has written its first row (or ``timeout_s``)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and (
            not (out / "sweep.csv").exists()
            or len((out / "sweep.csv").read_text().splitlines()) < 2):
        time.sleep(0.05)


@pytest.mark.slow
def test_ctrl_c_stops_the_sweep_and_its_workers_and_a_rerun_resumes_it(tmp_path):
    out = tmp_path / "int"
    args = _sweep_args(out)
    proc = subprocess.Popen(args, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, preexec_fn=interruptible)
    try:
        _until_a_row(out)
        workers = psutil.Process(proc.pid).children(recursive=True)
        assert workers
        os.killpg(proc.pid, signal.SIGINT)  # as Ctrl-C in a terminal: the whole group
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130
    assert err.strip().splitlines() == ["ptinto-opt: interrupted"]
    assert not _alive(workers)
    done = len(_rows(out))
    assert 1 <= done < 10
    rerun = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert rerun.returncode == 0, rerun.stderr
    assert f"ran {10 - done} runs, {done} were done before" in rerun.stdout
    assert len(_rows(out)) == 10


@pytest.mark.slow
def test_a_sigkill_of_the_sweep_leaves_no_process_of_it(tmp_path):
    out = tmp_path / "kill"
    proc = subprocess.Popen(_sweep_args(out), cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        _until_a_row(out)
        children = psutil.Process(proc.pid).children(recursive=True)
        assert len(children) >= 3  # two workers and multiprocessing's resource tracker
        os.kill(proc.pid, signal.SIGKILL)  # the main process only
        proc.wait(timeout=10)
        left = _alive(children, wait_s=10.0)
        assert not left, [p.cmdline() for p in left]
    finally:
        if proc.poll() is None:
            proc.kill()
        with contextlib.suppress(ProcessLookupError):  # what a failure left, not the suite
            os.killpg(proc.pid, signal.SIGKILL)


def test_the_sweep_modules_import_no_dask_matplotlib_or_planner():
    code = ("import json, sys, ptinto_opt.sweep, ptinto_opt.cli.sweep; print(json.dumps("
            "[m for m in ('dask', 'distributed', 'matplotlib', 'casadi', 'pinocchio') "
            "if m in sys.modules]))")
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, timeout=60, check=True)
    assert json.loads(proc.stdout) == []


@pytest.mark.slow
def test_a_payload_is_in_every_rows_margin_and_in_the_sweeps_identity(tmp_path, capsys):
    family = ["--family", "step-up", "--values", "10", "--methods", "baseline_lift25",
              "--jobs", "1"]
    plain, loaded = tmp_path / "plain", tmp_path / "loaded"
    assert _sweep(plain, *family) == 0
    payload = ["--payload-kg", "100", "--payload-at-m", "0,0.4,0", "--mu", "0.6"]
    assert _sweep(loaded, *family, *payload) == 0
    (a,), (b,) = _rows(plain), _rows(loaded)
    assert a["status"] == b["status"] and a["paces"] == b["paces"]
    # The same walk (the paper's method does not plan with it), its margin with the payload.
    assert abs(float(b["min_stability_margin_m"]) - float(a["min_stability_margin_m"])) > 0.01
    record = json.loads((loaded / "sweep.json").read_text())
    assert record["loads"] == {"payload_kg": 100.0, "payload_at_m": [0.0, 0.4, 0.0],
                               "mu": 0.6}
    assert "loads" not in json.loads((plain / "sweep.json").read_text())
    capsys.readouterr()
    assert _sweep(loaded, *family) == 2  # other loads: another sweep
    assert "payload 100 kg at 0,0.4,0 m, mu 0.6" in _one_error_line(capsys.readouterr().err)
    assert _sweep(loaded, *family, *payload) == 0  # the same: resumed, nothing to run


@pytest.mark.parametrize("bad", [["--payload-kg", "-1"], ["--payload-at-m", "0,0"],
                                 ["--mu", "0"]])
def test_bad_loads_are_one_error_line_and_nothing_written(tmp_path, capsys, bad):
    out = tmp_path / "sweep"
    assert _sweep(out, "--family", "step-up", "--values", "10", *BASELINES, *bad) == 2
    _one_error_line(capsys.readouterr().err)
    assert not out.exists()


@pytest.mark.slow
def test_an_optimised_row_plans_with_the_payload(tmp_path, monkeypatch):
    monkeypatch.setenv("PTINTO_OPT_COMPILE", "0")  # the statics variant, interpreted
    out = tmp_path / "sweep"
    assert _sweep(out, "--family", "step-up", "--values", "10", "--methods", "optimised",
                  "--jobs", "1", "--payload-kg", "150", "--payload-at-m", "0.4,0,0") == 0
    (row,) = _rows(out)
    assert row["status"] == "reached", row["reason"]
    assert float(row["min_stability_margin_m"]) >= 0.05 - 1e-9
