"""Certification of a run streamed part by part: each part is formatted as CSV, read back
(so what is checked is what is written), checked together with the row before it, and
handed on; memory stays flat however long the walk (docs/reliability.md)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from ptinto_opt.errors import StaticsError
from ptinto_opt.robot.geometry import PTINTO, RobotGeometry
from ptinto_opt.robot.trajectory import Trajectory, parse_csv_text, trajectory_csv_text
from ptinto_opt.runs.metrics import gait_paces, heading_deg, swing_legs
from ptinto_opt.statics.checks import CHECKS
from ptinto_opt.statics.loads import Loads
from ptinto_opt.statics.stream import StaticsStream
from ptinto_opt.terrain.ground import Terrain
from ptinto_opt.verify.checker import CheckReport, Violation, check_trajectory


def refuse_statics(failure: str | None, report) -> None:
    """Raise :class:`StaticsError` for a state without static equilibrium (``failure``)
    in rows that keep every invariant of section 5: a plan the robot cannot stand in.
    Where an invariant breaks too, the rows are rejected anyway and are written with
    the least-squares forces there, the summary's ``statics_error`` naming the state."""
    if failure is not None and all(v.invariant in CHECKS for v in report.violations):
        raise StaticsError(failure)


class StreamCertifier:
    """Checks and writes a trajectory given in consecutive parts.

    ``write`` receives the CSV text of each part in order (the header with the first);
    :attr:`report` is the checker's report of the whole trajectory, as
    :func:`~ptinto_opt.verify.checker.check_trajectory` would give it for the rows at once
    (the same broken invariants with their first rows, counts and the minimum margin),
    and :meth:`pace_advances`, :meth:`gait_paces`, :attr:`rows`, :attr:`distance_m`,
    :attr:`path_length_m` and :attr:`heading_deg` what a summary needs. Each part gets its
    statics (PTINTO.md section 8, with ``loads``) before it is written; :attr:`statics`
    holds the run's work, peaks, time and first state without equilibrium (for
    :func:`refuse_statics` once the whole run is known).
    """

    def __init__(self, terrain: Terrain, write: Callable[[str], None],
                 geo: RobotGeometry = PTINTO, check_start: bool = True,
                 loads: Loads | None = None):
        self.terrain, self.write, self.geo, self.check_start = terrain, write, geo, check_start
        self.statics = StaticsStream(loads, geo)
        self.rows = 0
        self._last: Trajectory | None = None  # the row before the next part
        self._found: dict[tuple[int, int], Violation] = {}
        self._margin = (np.inf, 0)
        self._x0 = self._x1 = 0.0
        self.heading_deg = 0.0  # of the last row [deg]
        self._pace_x: dict[int, float] = {}  # x at the last row of each pace
        self._swings: dict[int, np.ndarray] = {}  # the legs each pace swings, (6,) bool

    def add(self, part: Trajectory) -> None:
        if len(part) == 0:
            return
        part = self.statics.add(part, strict=False)
        text = trajectory_csv_text(part, self.geo, self.rows, header=self.rows == 0)
        rows = parse_csv_text(text, "the exported trajectory", self.rows)
        context = 0 if self._last is None else 1
        checked = rows if self._last is None else Trajectory.concatenate([self._last, rows])
        report = check_trajectory(checked, self.terrain, self.geo,
                                  check_start=self.check_start and self.rows == 0,
                                  first_row=self.rows - context, loads=self.statics.loads)
        for v in report.violations:
            # The row before the part was counted with the part before.
            count = v.count - (context and v.first_row == self.rows - 1)
            key = (v.invariant, v.kind)
            old = self._found.get(key)
            self._found[key] = (replace(v, count=count) if old is None
                                else replace(old, count=old.count + count))
        if report.min_margin_m < self._margin[0]:
            self._margin = (report.min_margin_m, report.margin_row)
        x = rows.body_pos[:, 0]
        if self._last is None:
            self._x0 = float(x[0])
        self._x1 = float(x[-1])
        self.heading_deg = heading_deg(rows)
        for p in np.unique(rows.pace):
            self._pace_x[int(p)] = float(x[np.flatnonzero(rows.pace == p)[-1]])
        for p, legs in swing_legs(rows).items():  # a pace may span parts
            self._swings[p] = self._swings.get(p, np.zeros(6, dtype=bool)) | legs
        self.write(text)
        self._last = rows.slice(len(rows) - 1)
        self.rows += len(rows)

    @property
    def report(self) -> CheckReport:
        if self.rows == 0:
            return CheckReport((Violation(0, 0, 0, "no states"),), -np.inf, 0, 0)
        found = [self._found[k] for k in sorted(self._found)]
        return CheckReport(tuple(found), float(self._margin[0]), self._margin[1], self.rows)

    @property
    def path_length_m(self) -> float:
        """Horizontal length of the body centre's path [m] (the statics stream sums it
        for the cost of transport)."""
        return self.statics.path_length_m

    @property
    def distance_m(self) -> float:
        """Body centre x at the end minus at the start [m]."""
        return self._x1 - self._x0

    def gait_paces(self) -> dict[str, int]:
        """The count of paces by the size of their swing set, as
        :func:`ptinto_opt.runs.metrics.gait_paces` of the whole trajectory."""
        return gait_paces(self._swings.values())

    def pace_advances(self) -> np.ndarray:
        """Body x advance of each pace [m], as :func:`ptinto_opt.runs.metrics.pace_advances`."""
        out, prev = [], self._x0
        for p in range(1, max(self._pace_x, default=0) + 1):
            if p not in self._pace_x:
                out.append(0.0)
                continue
            out.append(self._pace_x[p] - prev)
            prev = self._pace_x[p]
        return np.array(out)
