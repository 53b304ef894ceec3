"""Robot states, trajectories and their CSV export (PTINTO.md section 6).

Arrays are in SI units; the CSV gives angles in degrees, as its column names say, and is
written atomically. ``t_s`` is nominal: one step-motor increment per row, at
:data:`STEPS_PER_SECOND` increments per second.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ptinto_opt.errors import TrajectoryFormatError
from ptinto_opt.fileio import atomic_write_text, read_text_file
from ptinto_opt.input_limits import (
    MAX_TRAJECTORY_BYTES,
    MAX_TRAJECTORY_COORD_M,
    MAX_TRAJECTORY_ROWS,
    MIN_QUAT_NORM,
)
from ptinto_opt.robot.frames import quat_from_rot, rot_from_quat, to_local
from ptinto_opt.robot.geometry import LEG_NAMES, PTINTO, RobotGeometry, leg_points_local

STEPS_PER_SECOND = 10.0  # nominal step-motor rate [1/s]
SECTIONS = ("raise", "progress", "lower", "angles", "height", "turn")

HEAD = ["pace", "section", "step", "t_s", "body_x_m", "body_y_m", "body_z_m",
        "body_qw", "body_qx", "body_qy", "body_qz"]
LEG_COLS = ["supp_{j}", "foot_{j}_x_m", "foot_{j}_y_m", "foot_{j}_z_m", "a1_{j}_deg",
            "a2_{j}_deg", "a3_{j}_deg", "hip_act_{j}_m", "knee_act_{j}_m"]
COLUMNS = HEAD + [c.format(j=leg) for leg in LEG_NAMES for c in LEG_COLS]
# PTINTO.md section 8's columns, after section 6's (all of them or none).
STATICS_LEG_COLS = ["fx_{j}_N", "fy_{j}_N", "fz_{j}_N", "tau_a1_{j}_Nm", "hip_force_{j}_N",
                    "knee_force_{j}_N"]
STATICS_COLUMNS = [c.format(j=leg) for leg in LEG_NAMES for c in STATICS_LEG_COLS]
STATICS_FIELDS = ("foot_force", "a1_torque", "hip_force", "knee_force")
_OPTIONAL = ("hip_act", "knee_act", "quat_norm", *STATICS_FIELDS)


@dataclass(frozen=True)
class State:
    """One recorded robot state.

    Attributes:
        pace: pace number, from 1.
        section: one of :data:`SECTIONS`.
        body_pos: body centre Ol in the world [m], (3,).
        body_rot: B, whose columns are the local axes in world coordinates, (3, 3).
        angles: (A1, A2, A3) per leg [rad], (6, 3).
        feet_world: foot centres F in the world [m], (6, 3).
        supp: whether each foot is supported, (6,) bool.
    """

    pace: int
    section: str
    body_pos: np.ndarray
    body_rot: np.ndarray
    angles: np.ndarray
    feet_world: np.ndarray
    supp: np.ndarray


@dataclass
class Trajectory:
    """States in order, as arrays with a leading axis of length N (rows)."""

    pace: np.ndarray  # (N,) int
    section: np.ndarray  # (N,) str
    body_pos: np.ndarray  # (N, 3)
    body_rot: np.ndarray  # (N, 3, 3)
    angles: np.ndarray  # (N, 6, 3) [rad]
    feet_world: np.ndarray  # (N, 6, 3)
    supp: np.ndarray  # (N, 6) bool
    hip_act: np.ndarray | None = field(default=None)  # (N, 6) as read from a file
    knee_act: np.ndarray | None = field(default=None)
    quat_norm: np.ndarray | None = field(default=None)  # (N,) as read from a file
    # PTINTO.md section 8 (all four or none): ground forces on the feet (world) [N],
    # A1 torques [N m], hip and knee actuator forces [N].
    foot_force: np.ndarray | None = field(default=None)  # (N, 6, 3)
    a1_torque: np.ndarray | None = field(default=None)  # (N, 6)
    hip_force: np.ndarray | None = field(default=None)  # (N, 6)
    knee_force: np.ndarray | None = field(default=None)  # (N, 6)

    @classmethod
    def from_states(cls, states: list[State]) -> Trajectory:
        return cls(
            pace=np.array([s.pace for s in states], dtype=int),
            section=np.array([s.section for s in states], dtype=object),
            body_pos=np.array([s.body_pos for s in states], dtype=float).reshape(-1, 3),
            body_rot=np.array([s.body_rot for s in states], dtype=float).reshape(-1, 3, 3),
            angles=np.array([s.angles for s in states], dtype=float).reshape(-1, 6, 3),
            feet_world=np.array([s.feet_world for s in states], dtype=float).reshape(-1, 6, 3),
            supp=np.array([s.supp for s in states], dtype=bool).reshape(-1, 6),
        )

    def __len__(self) -> int:
        return len(self.pace)

    def state(self, k: int) -> State:
        return State(int(self.pace[k]), str(self.section[k]), self.body_pos[k],
                     self.body_rot[k], self.angles[k], self.feet_world[k], self.supp[k])

    @property
    def has_statics(self) -> bool:
        """Whether the states carry section 8's forces and actuator loads."""
        return self.foot_force is not None

    def with_statics(self, foot_force: np.ndarray, a1_torque: np.ndarray,
                     hip_force: np.ndarray, knee_force: np.ndarray) -> Trajectory:
        """A copy carrying section 8's columns."""
        return replace(self, foot_force=foot_force, a1_torque=a1_torque,
                       hip_force=hip_force, knee_force=knee_force)

    def slice(self, start: int, stop: int | None = None) -> Trajectory:
        sl = slice(start, stop)
        opt = {k: None if getattr(self, k) is None else getattr(self, k)[sl]
               for k in _OPTIONAL}
        return Trajectory(self.pace[sl], self.section[sl], self.body_pos[sl],
                          self.body_rot[sl], self.angles[sl], self.feet_world[sl],
                          self.supp[sl], **opt)

    @staticmethod
    def concatenate(parts: list[Trajectory]) -> Trajectory:
        """The parts in order; an optional column is kept where every part has it."""
        def cat(name: str) -> np.ndarray:
            return np.concatenate([getattr(p, name) for p in parts])

        opt = {k: cat(k) for k in _OPTIONAL
               if parts and all(getattr(p, k) is not None for p in parts)}
        return Trajectory(cat("pace"), cat("section"), cat("body_pos"), cat("body_rot"),
                          cat("angles"), cat("feet_world"), cat("supp"), **opt)

    @property
    def feet_local(self) -> np.ndarray:
        """Foot centres in the local frame [m], (N, 6, 3)."""
        return to_local(self.body_pos, self.body_rot, self.feet_world)

    def actuators(self, geo: RobotGeometry = PTINTO) -> tuple[np.ndarray, np.ndarray]:
        """Hip (V2-K) and knee (S-T) actuator lengths from the angles [m], (N, 6) each."""
        pts = leg_points_local(self.angles, geo)
        return pts.hip_actuator, pts.knee_actuator


# --- files -----------------------------------------------------------------------------

def _strict(value):
    """``value`` with every non-finite float (NaN, infinities) replaced by None."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _strict(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_strict(v) for v in value]
    return value


def write_json(path: str | Path, data: dict) -> None:
    """Write ``data`` as strict JSON (null where a figure is undefined, never NaN)."""
    text = json.dumps(_strict(data), indent=2, sort_keys=False, allow_nan=False)
    atomic_write_text(path, text + "\n")


def trajectory_csv_text(traj: Trajectory, geo: RobotGeometry = PTINTO, first_row: int = 0,
                        header: bool = True) -> str:
    """The trajectory in the CSV schema of PTINTO.md section 6, followed by section 8's
    columns where it carries them; ``first_row``: the step of its first row (a part of a
    longer run, streamed), ``header``: begin with the header."""
    n = len(traj)
    quat = quat_from_rot(traj.body_rot)
    hip, knee = traj.actuators(geo)
    deg = np.degrees(traj.angles)
    loads = _statics_values(traj)
    names = COLUMNS + (STATICS_COLUMNS if loads is not None else [])
    lines = [",".join(names)] if header else []
    # One %-format per row (the same conversions as f"{v:.10f}" and the like).
    legs = np.concatenate([traj.supp[..., None].astype(float), traj.feet_world, deg,
                           hip[..., None], knee[..., None]], axis=2).reshape(n, 6 * 9)
    parts = [traj.body_pos, quat, legs] + ([] if loads is None else [loads])
    decimals = np.array([10] * 3 + [12] * 4 + ([0] + [10] * 8) * 6
                        + [6] * (0 if loads is None else len(STATICS_COLUMNS)))
    values = np.concatenate(parts, axis=1)
    # A value that prints as zero prints unsigned: "-0.000000000000" reads as a sign flip.
    values = np.where(np.abs(values) < 0.5 * 10.0 ** -decimals, 0.0, values).tolist()
    fmt = ",".join(["%d,%s,%d,%.1f"] + ["%.10f"] * 3 + ["%.12f"] * 4
                   + ["%d"] + ["%.10f"] * 8 + (["%d"] + ["%.10f"] * 8) * 5
                   + ["%.6f"] * (0 if loads is None else len(STATICS_COLUMNS)))
    pace, section = traj.pace.tolist(), traj.section.tolist()
    for i in range(n):
        k = first_row + i
        lines.append(fmt % (pace[i], section[i], k, k / STEPS_PER_SECOND, *values[i]))
    return "\n".join(lines) + "\n" if lines else ""


def _statics_values(traj: Trajectory) -> np.ndarray | None:
    """Section 8's values of every row in column order, (N, 36), or None."""
    if not traj.has_statics:
        return None
    per_leg = np.concatenate([traj.foot_force, traj.a1_torque[..., None],
                              traj.hip_force[..., None], traj.knee_force[..., None]], axis=2)
    return (per_leg + 0.0).reshape(len(traj), 6 * 6)  # + 0.0: -0.0 becomes 0.0


def write_csv(path: str | Path, traj: Trajectory, geo: RobotGeometry = PTINTO) -> None:
    atomic_write_text(path, trajectory_csv_text(traj, geo))


def read_csv(path: str | Path) -> Trajectory:
    """Read a trajectory CSV; anything off the schema raises TrajectoryFormatError.

    Args:
        path: the file, at most :data:`~ptinto_opt.input_limits.MAX_TRAJECTORY_BYTES` bytes and a
            header and :data:`~ptinto_opt.input_limits.MAX_TRAJECTORY_ROWS` rows (counted before
            any row is split).

    Returns:
        Its states, checked as :func:`parse_csv_text` says.
    """
    text = read_text_file(path, "trajectory file", TrajectoryFormatError,
                          MAX_TRAJECTORY_BYTES)
    lines = text.count("\n") + (not text.endswith("\n"))
    if lines > MAX_TRAJECTORY_ROWS + 1:
        raise TrajectoryFormatError(f"{path}: {lines} lines, beyond the limit of a header and "
                                    f"{MAX_TRAJECTORY_ROWS} rows")
    return parse_csv_text(text, str(path))


def parse_csv_text(text: str, source: str = "<trajectory>", first_row: int = 0) -> Trajectory:
    """Parse the CSV of PTINTO.md section 6 (what :func:`trajectory_csv_text` writes), with
    or without section 8's columns after it (all of them or none).

    Checks the header, the field count, that every number is finite, ``pace`` an integer
    >= 1 that never decreases, ``section`` one of :data:`SECTIONS`, ``step`` the row index,
    ``t_s`` non-negative and non-decreasing, each ``supp_j`` 0 or 1, every position within
    +-:data:`~ptinto_opt.input_limits.MAX_TRAJECTORY_COORD_M` and every quaternion's norm finite
    and at least :data:`~ptinto_opt.input_limits.MIN_QUAT_NORM`. The quaternions' norms are kept
    (``quat_norm``) so the checker can flag non-unit ones. ``first_row`` > 0: the text is
    the part of a file from that step on, without the header (section 8's columns are there
    when its first row has their fields).
    """
    lines = text.splitlines()
    if not lines:
        raise TrajectoryFormatError(f"{source}: empty trajectory file")
    if first_row == 0:
        header = [h.strip() for h in lines[0].split(",")]
        columns = _columns_of(header, source)
        lines = lines[1:]
    rows = [(r, ln.split(",")) for r, ln in enumerate(lines, start=first_row + 2)
            if ln.strip()]
    if not rows:
        raise TrajectoryFormatError(f"{source}: no states after the header")
    if first_row:
        full = len(rows[0][1]) == len(COLUMNS) + len(STATICS_COLUMNS)
        columns = COLUMNS + STATICS_COLUMNS if full else COLUMNS
    for r, row in rows:
        if len(row) != len(columns):
            raise TrajectoryFormatError(f"{source}: line {r}: {len(row)} fields, expected "
                                        f"{len(columns)}")
        if row[1] not in SECTIONS:
            raise TrajectoryFormatError(f"{source}: line {r}: unknown section {row[1]!r}")
    try:  # every field at once (numpy converts as float() does) ...
        values = np.array([row[:1] + row[2:] for _, row in rows], dtype=float)
        ok = bool(np.isfinite(values).all())
    except ValueError:
        ok = False
    if not ok:  # ... and field by field to name the first bad one
        _first_bad_number(rows, columns, source)
    line_of = np.array([r for r, _ in rows])
    # values drops the section column: pace, step, t, body(3), quat(4), then 6 x 9.
    pace, step, t = values[:, 0], values[:, 1], values[:, 2]
    end = len(COLUMNS) - 1
    legs = values[:, 10:end].reshape(-1, 6, 9)
    problems = [
        (pace != np.round(pace)) | (pace < 1), np.diff(pace, prepend=pace[0]) < 0,
        step != first_row + np.arange(len(rows)), (t < 0) | (np.diff(t, prepend=t[0]) < 0),
        np.any((legs[:, :, 0] != 0) & (legs[:, :, 0] != 1), axis=1),
    ]
    what = ["pace is not an integer >= 1", "pace decreases", "step is not the row index",
            "t_s is negative or decreases", "a supp_j is neither 0 nor 1"]
    for bad, message in zip(problems, what, strict=True):
        if np.any(bad):
            raise TrajectoryFormatError(f"{source}: line {line_of[np.argmax(bad)]}: "
                                        f"{message}")
    quat = values[:, 6:10]
    _check_ranges(values[:, 3:6], legs[:, :, 1:4], quat, line_of, source)
    traj = Trajectory(
        pace=pace.astype(int),
        section=np.array([row[1] for _, row in rows], dtype=object),
        body_pos=values[:, 3:6],
        body_rot=rot_from_quat(quat),
        angles=np.radians(legs[:, :, 4:7]),
        feet_world=legs[:, :, 1:4],
        supp=legs[:, :, 0] > 0.5,
        hip_act=legs[:, :, 7],
        knee_act=legs[:, :, 8],
        quat_norm=np.linalg.norm(quat, axis=1),
    )
    if len(columns) == len(COLUMNS):
        return traj
    loads = values[:, end:].reshape(-1, 6, 6)
    return traj.with_statics(loads[..., 0:3], loads[..., 3], loads[..., 4], loads[..., 5])


def _check_ranges(body: np.ndarray, feet: np.ndarray, quat: np.ndarray, line_of: np.ndarray,
                  source: str) -> None:
    """Raise the format error of the first position beyond the coordinate limit or the first
    quaternion that cannot be normalised (whatever reads the states divides by its norm).

    Args:
        body: body centres [m], (N, 3); feet: foot centres [m], (N, 6, 3).
        quat: body quaternions (w, x, y, z), (N, 4).
        line_of: the file line of each row, (N,).
        source: what the messages name.
    """
    pos = np.concatenate([body, feet.reshape(len(body), -1)], axis=1)
    far = np.abs(pos) > MAX_TRAJECTORY_COORD_M
    if far.any():
        r, c = np.unravel_index(np.argmax(far), far.shape)
        name = COLUMNS[4 + c] if c < 3 else LEG_COLS[1 + (c - 3) % 3].format(
            j=LEG_NAMES[(c - 3) // 3])
        raise TrajectoryFormatError(f"{source}: line {line_of[r]} ({name}): "
                                    f"{_plain(pos[r, c])} m is beyond the limit of "
                                    f"+-{MAX_TRAJECTORY_COORD_M:g} m")
    with np.errstate(over="ignore", under="ignore"):
        norm = np.linalg.norm(quat, axis=1)
    bad = ~(np.isfinite(norm) & (norm >= MIN_QUAT_NORM))
    if bad.any():
        r = int(np.argmax(bad))
        raise TrajectoryFormatError(f"{source}: line {line_of[r]}: the body quaternion "
                                    f"({', '.join(_plain(v) for v in quat[r])}) cannot be "
                                    f"normalised (its norm is {_plain(norm[r])}, not a finite "
                                    f"number of at least {MIN_QUAT_NORM:g})")


def _plain(value: float) -> str:
    """``value`` in a message: 10 significant digits, never ``-0``."""
    return f"{value + 0.0:.10g}"


def _first_bad_number(rows: list, columns: list[str], source: str) -> None:
    """Raise the format error of the first field of ``rows`` that is not a finite number."""
    for r, row in rows:
        for c in [0, *range(2, len(columns))]:
            try:
                v = float(row[c])
            except ValueError:
                v = np.nan
            if not np.isfinite(v):
                raise TrajectoryFormatError(f"{source}: line {r}, column {c + 1} "
                                            f"({columns[c]}): {row[c]!r} is not a finite "
                                            "number")


def _columns_of(header: list[str], source: str) -> list[str]:
    """The columns a header names: section 6's, with section 8's or without."""
    if header == COLUMNS or header == COLUMNS + STATICS_COLUMNS:
        return header
    extra = header[len(COLUMNS):]
    if header[:len(COLUMNS)] == COLUMNS and set(extra) <= set(STATICS_COLUMNS):
        raise TrajectoryFormatError(f"{source}: line 1: {len(extra)} of PTINTO.md section "
                                    f"8's {len(STATICS_COLUMNS)} statics columns (give all "
                                    "of them, in order, or none)")
    raise TrajectoryFormatError(f"{source}: line 1: header does not follow PTINTO.md "
                                "section 6")
