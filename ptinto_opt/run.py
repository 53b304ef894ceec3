"""The outcome of a planning run (either planner) and its export to a directory."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .fileio import atomic_write_text, output_set
from .metrics import heading_deg, pace_advances, path_length_m, rounded_heading
from .statics.loads import Loads
from .trajectory import Trajectory, parse_csv_text, trajectory_csv_text, write_json

# A run's --out (trajectory.mcap with --mcap: ptinto_opt.export.mcap).
RUN_FILES = ("trajectory.csv", "trajectory_rejected.csv", "summary.json", "trajectory.mcap")


@dataclass(frozen=True)
class RunResult:
    """What a planner returns.

    Attributes:
        method: ``baseline``, ``baseline_lift25`` style names or ``optimised``.
        terrain: the terrain's name.
        status: ``reached``, ``impassable`` (proven: docs/passability.md), ``blocked``
            or ``paces_exhausted`` (movement lists also
            ``completed``); an export that fails the checker becomes ``check_failed``.
        reason: a sentence saying why the run ended (where and why when blocked).
        paces: paces begun.
        trajectory: every recorded state.
        wall_time_s: planning (compute) time [s].
        pace_times_s: compute time of each pace [s].
        extra: method-specific numbers for the summary (parameters, counters).
    """

    method: str
    terrain: str
    status: str
    reason: str
    paces: int
    trajectory: Trajectory
    wall_time_s: float
    pace_times_s: tuple[float, ...] = ()
    extra: dict = field(default_factory=dict)

    @property
    def distance_m(self) -> float:
        """PTINTO.md section 7: body centre x at the end minus at the start [m]; for a
        point goal, the horizontal displacement from start to end."""
        x = self.trajectory.body_pos[:, 0]
        return point_goal_distance(self, float(x[-1] - x[0]))

    @property
    def path_length_m(self) -> float:
        """Horizontal length of the body centre's path [m]."""
        return path_length_m(self.trajectory)

    @property
    def heading_deg(self) -> float:
        """The final heading [deg] (PTINTO.md section 7)."""
        return heading_deg(self.trajectory)

    def pace_advances(self) -> np.ndarray:
        """Body x advance of each pace [m]."""
        return pace_advances(self.trajectory)


def point_goal_distance(result: RunResult, distance_m: float) -> float:
    """PTINTO.md section 7's distance: the horizontal displacement from the start (the
    goal record's ``start_xy``) to the end for a point goal; else ``distance_m`` (the x
    advance)."""
    goal = result.extra.get("goal")
    if not goal or goal.get("y_m") is None:
        return distance_m
    end = result.trajectory.body_pos[-1]
    x0, y0 = goal["start_xy"]
    return float(np.hypot(end[0] - x0, end[1] - y0))


def summary(result: RunResult, report, advances: np.ndarray, distance_m: float, rows: int,
            out: Path | None, path_m: float, heading: float, statics: dict | None = None
            ) -> tuple[dict, str]:
    """The summary.json record of a run whose rows (``rows`` of them, the body advancing
    ``advances`` per pace and ``distance_m`` in all, along a path of ``path_m``, ending at
    ``heading`` [deg]) got the checker's ``report``, with the ``statics`` fields of
    PTINTO.md section 8, and the name of its trajectory file in ``out``: a run that fails
    the checker is ``check_failed`` and its rows go to ``trajectory_rejected.csv``. With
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
                       into: str | Path | None = None, loads: Loads | None = None) -> dict:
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
    are named as in ``out_dir``.

    The states carry their statics (PTINTO.md section 8, with ``loads``: default no
    payload, mu 0.5), timed apart from the planning; see :func:`refuse_statics` for a
    state without static equilibrium.
    """
    out = Path(out_dir)
    record, name, text = _certified(result, terrain, out, loads)
    if into is None:
        with output_set(out, RUN_FILES) as stage:
            _export(stage, name, text, record)
    else:
        Path(into).mkdir(parents=True, exist_ok=True)
        _export(Path(into), name, text, record)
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
    from .certify import refuse_statics  # deferred: pinocchio
    from .checker import check_trajectory
    from .statics.stream import StaticsStream

    stream = StaticsStream(loads)
    text = trajectory_csv_text(stream.add(result.trajectory, strict=False))
    report = check_trajectory(parse_csv_text(text, "the exported trajectory"), terrain,
                              loads=stream.loads)
    refuse_statics(stream.failure, report)
    record, name = summary(result, report, result.pace_advances(), result.distance_m,
                           len(result.trajectory), out, result.path_length_m,
                           result.heading_deg, stream.summary())
    return record, name, text


def stream_and_export(run: Callable[[Callable[[Trajectory], None]], RunResult], terrain,
                      out_dir: str | Path, loads: Loads | None = None,
                      then: Callable[[Path, dict], None] | None = None) -> dict:
    """Run ``run(sink)``, a planner handing its final rows to ``sink`` as it goes, and
    export it as :func:`certify_and_export` would: the rows are certified and written into
    the output set part by part (:class:`~ptinto_opt.certify.StreamCertifier`), so memory
    does not grow with the walk, each part with its statics (``loads``); a run that fails
    the checker is kept as ``trajectory_rejected.csv`` and its summary says
    ``check_failed``. ``then(stage, record)``, where given, is called once the files are
    in the staging directory ``stage`` and before it becomes ``out_dir``, to add more
    (an error there leaves ``out_dir`` as it was)."""
    from .certify import StreamCertifier, refuse_statics  # deferred: pinocchio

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
                               cert.statics.summary())
        if name != part.name:
            os.replace(part, stage / name)
        write_json(stage / "summary.json", record)
        if then is not None:
            then(stage, record)
    return record


def _export(where: Path, name: str, text: str, record: dict) -> None:
    atomic_write_text(where / name, text)
    write_json(where / "summary.json", record)
