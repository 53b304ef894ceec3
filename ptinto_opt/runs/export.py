"""A run's export to a directory: certified by the checker, then written atomically."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ptinto_opt.fileio import atomic_write_text, output_set
from ptinto_opt.robot.trajectory import Trajectory, parse_csv_text, trajectory_csv_text, write_json
from ptinto_opt.runs.metrics import gait_paces, rounded_heading, swing_legs
from ptinto_opt.runs.result import RunResult, point_goal_distance
from ptinto_opt.statics.loads import Loads

# A run's --out (trajectory.mcap with --mcap: ptinto_opt.ros.mcap; on a survey, its blocks,
# map frame, GeoJSON and overview picture: PTINTO.md section 9).
RUN_FILES = ("trajectory.csv", "trajectory_rejected.csv", "summary.json", "trajectory.mcap",
             "terrain.csv", "terrain.json", "path.geojson", "route.geojson", "overview.png")


def summary(result: RunResult, report, advances: np.ndarray, distance_m: float, rows: int,
            out: Path | None, path_m: float, heading: float, statics: dict | None,
            gaits: dict[str, int]) -> tuple[dict, str]:
    """The summary.json record of a run whose rows (``rows`` of them, the body advancing
    ``advances`` per pace and ``distance_m`` in all, along a path of ``path_m``, ending at
    ``heading`` [deg], with ``gaits`` paces by the size of their swing sets: its
    ``gait_paces``) got the checker's ``report``, with the ``statics`` fields of PTINTO.md
    section 8, and the name of its trajectory file in ``out``: a run that fails the
    checker is ``check_failed`` and its rows go to ``trajectory_rejected.csv``. With
    ``out`` None the record lists no files (a run kept as numbers only, as a sweep's
    row)."""
    record = {
        "method": result.method,
        "terrain": result.terrain,
        "status": result.status,
        "reason": result.reason,
        "paces": result.paces,
        "distance_m": round(point_goal_distance(result, distance_m), 6),
        "path_length_m": round(path_m, 6),
        "heading_deg": rounded_heading(heading, 6),
        "mean_stride_m": round(float(advances.mean()), 6) if len(advances) else 0.0,
        "best_stride_m": round(float(advances.max()), 6) if len(advances) else 0.0,
        "gait_paces": gaits,
        "min_stability_margin_m": round(float(report.min_margin_m), 6),
        "wall_time_s": round(result.wall_time_s, 4),
        **(statics or {}),
        "rows": rows,
        "checker_ok": bool(report.ok),
        "checker_problems": list(report.problems),
        **result.extra,
    }
    name = "trajectory.csv" if report.ok else "trajectory_rejected.csv"
    if not report.ok:
        record["planner_status"] = record["status"]
        record["status"] = "check_failed"
    if out is not None:
        record["files"] = [str(out / name), str(out / "summary.json")]
    return record, name


def certify_and_export(result: RunResult, terrain, out_dir: str | Path,
                       into: str | Path | None = None, loads: Loads | None = None,
                       then: Callable[[Path, dict], None] | None = None) -> dict:
    """Check what will be written with the invariant checker, then export it.

    The checker reads the CSV text exactly as it is written (10 decimals), so the file on
    disk is what was certified. A trajectory that passes is written as ``trajectory.csv``;
    one that fails is never exported as a success: its summary says ``status:
    check_failed`` with the broken invariants, and the states go to
    ``trajectory_rejected.csv`` for inspection. The record's ``files`` lists what was
    written.

    ``out_dir`` is replaced as a unit (:func:`~ptinto_opt.fileio.output_set`): it holds
    this run's files and nothing else, or, when the export fails or is interrupted, what it
    held before. With ``into``, the files are written there instead, a staging directory
    that the caller swaps in as ``out_dir`` (``compare`` writes three runs that way), and
    are named as in ``out_dir``. ``then(where, record)``, where given, is called once the
    files are written there, to add more (as :func:`stream_and_export`'s).

    The states carry their statics (PTINTO.md section 8, with ``loads``: default no
    payload, mu 0.5), timed apart from the planning; see :func:`refuse_statics` for a
    state without static equilibrium.
    """
    out = Path(out_dir)
    record, name, text = _certified(result, terrain, out, loads)
    if into is None:
        with output_set(out, RUN_FILES) as stage:
            _export(stage, name, text, record)
            if then is not None:
                then(stage, record)
    else:
        Path(into).mkdir(parents=True, exist_ok=True)
        _export(Path(into), name, text, record)
        if then is not None:
            then(Path(into), record)
    return record


def certified_summary(result: RunResult, terrain, loads: Loads | None = None) -> dict:
    """The summary record :func:`certify_and_export` would write for ``result``, without
    writing anything: the checker reads the CSV text the export would write, so the numbers
    and the status (``check_failed`` included) are those of ``plan``'s summary.json."""
    return _certified(result, terrain, None, loads)[0]


def _certified(result: RunResult, terrain, out: Path | None, loads: Loads | None
               ) -> tuple[dict, str, str]:
    """The summary record, the trajectory file's name and the CSV text of ``result`` with
    its statics, the checker having read that text."""
    from ptinto_opt.runs.certify import refuse_statics  # deferred: pinocchio
    from ptinto_opt.statics.stream import StaticsStream
    from ptinto_opt.verify.checker import check_trajectory

    stream = StaticsStream(loads)
    text = trajectory_csv_text(stream.add(result.trajectory, strict=False))
    report = check_trajectory(parse_csv_text(text, "the exported trajectory"), terrain,
                              loads=stream.loads)
    refuse_statics(stream.failure, report)
    record, name = summary(result, report, result.pace_advances(), result.distance_m,
                           len(result.trajectory), out, result.path_length_m,
                           result.heading_deg, stream.summary(),
                           gait_paces(swing_legs(result.trajectory).values()))
    return record, name, text


def stream_and_export(run: Callable[[Callable[[Trajectory], None]], RunResult], terrain,
                      out_dir: str | Path, loads: Loads | None = None,
                      then: Callable[[Path, dict], None] | None = None) -> dict:
    """Run ``run(sink)``, a planner handing its final rows to ``sink`` as it goes, and
    export it as :func:`certify_and_export` would: the rows are certified and written into
    the output set part by part (:class:`~ptinto_opt.runs.certify.StreamCertifier`), so memory
    does not grow with the walk, each part with its statics (``loads``); a run that fails
    the checker is kept as ``trajectory_rejected.csv`` and its summary says
    ``check_failed``. ``then(stage, record)``, where given, is called once the files are
    in the staging directory ``stage`` and before it becomes ``out_dir``, to add more
    (an error there leaves ``out_dir`` as it was)."""
    from ptinto_opt.runs.certify import StreamCertifier, refuse_statics  # deferred: pinocchio

    out = Path(out_dir)
    with output_set(out, RUN_FILES) as stage:
        part = stage / "trajectory.csv"
        with open(part, "w", newline="") as fh:
            cert = StreamCertifier(terrain, fh.write, loads=loads)
            result = run(cert.add)
        report = cert.report
        refuse_statics(cert.statics.failure, report)
        record, name = summary(result, report, cert.pace_advances(), cert.distance_m,
                               cert.rows, out, cert.path_length_m, cert.heading_deg,
                               cert.statics.summary(), cert.gait_paces())
        if name != part.name:
            os.replace(part, stage / name)
        write_json(stage / "summary.json", record)
        if then is not None:
            then(stage, record)
    return record


def _export(where: Path, name: str, text: str, record: dict) -> None:
    atomic_write_text(where / name, text)
    write_json(where / "summary.json", record)
