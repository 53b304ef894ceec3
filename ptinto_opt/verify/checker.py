"""The invariant checker of PTINTO.md section 5, and the static stability margin
(:mod:`ptinto_opt.statics.margins`).

:data:`INVARIANTS` holds one small check per invariant, keyed by its number; each sees all
rows at once and reports a broken invariant with its first offending row (0-based, the
CSV's ``step``). :func:`check_trajectory` runs them in order. Invariant 8's depths are
exact (:mod:`ptinto_opt.verify.solids`), each block taken on its own: a point within 1 mm of a
side face shared with an equally tall block counts as on the face. Section 8's checks
(:mod:`ptinto_opt.statics.checks`) follow as 9-13 where the rows carry statics columns.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ptinto_opt.robot.frames import rotation_angle
from ptinto_opt.robot.geometry import (
    DEG,
    DEG_STEP,
    PTINTO,
    STEP,
    TRIPODS,
    LegPoints,
    RobotGeometry,
    leg_points_local,
)
from ptinto_opt.robot.trajectory import Trajectory
from ptinto_opt.statics.checks import CHECKS, StaticsRows
from ptinto_opt.statics.loads import Loads
from ptinto_opt.statics.margins import convex_hull as convex_hull
from ptinto_opt.statics.margins import stability_margins
from ptinto_opt.statics.margins import support_margin as support_margin
from ptinto_opt.statics.start import start_fault
from ptinto_opt.terrain.ground import Terrain, block_index
from ptinto_opt.verify.solids import BLOCK_TOL, SEGMENTS, intrusions, leg_points_world

ANGLE_TOL = 1e-9 * DEG  # [rad] invariant 1
POS_TOL = 1e-4  # [m] invariants 2-4 (0.1 mm)
MOVE_TOL = 1e-6  # invariant 6 [m] and [rad]


@dataclass(frozen=True)
class Violation:
    """A broken invariant: its first row, how many rows break it, what is wrong there;
    ``kind`` tells apart the ways one invariant can break (in the order they are checked)."""

    invariant: int
    first_row: int
    count: int
    detail: str
    kind: int = 0

    def __str__(self) -> str:
        return (f"invariant {self.invariant} ({INVARIANTS[self.invariant].text}): first "
                f"broken at row {self.first_row} ({self.count} rows): {self.detail}")


@dataclass(frozen=True)
class CheckReport:
    """Result of checking a trajectory.

    Attributes:
        violations: each broken invariant with its first row.
        min_margin_m: the smallest static stability margin over all rows [m].
        margin_row: the row where it occurs.
        rows: how many states were checked.
    """

    violations: tuple[Violation, ...]
    min_margin_m: float
    margin_row: int
    rows: int

    @property
    def ok(self) -> bool:
        return not self.violations

    @property
    def problems(self) -> list[str]:
        return [str(v) for v in self.violations]


# --- the invariants --------------------------------------------------------------------

class _Rows:
    """What the checks read: the trajectory, the terrain, and quantities several share."""

    def __init__(self, traj: Trajectory, terrain: Terrain, geo: RobotGeometry,
                 first_row: int = 0, loads: Loads | None = None,
                 work_j: float | None = None) -> None:
        self.traj, self.terrain, self.geo, self.n = traj, terrain, geo, len(traj)
        self.row0 = first_row  # the step of the first row (a part of a longer run)
        # Section 8's loads (default: the robot alone, mu 0.5) and the run's work.
        self.loads = Loads.of(geo) if loads is None else loads
        self.work_j = work_j

    @cached_property
    def com(self) -> np.ndarray:
        """The local centre of mass of every row, the payload included, (N, 3)."""
        return self.loads.com_local(self.pts)

    @cached_property
    def pts(self) -> LegPoints:
        """Leg points in the local frame from the recorded angles."""
        return leg_points_local(self.traj.angles, self.geo)

    @cached_property
    def legs_world(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """V1, K and F in the world from the recorded angles and body pose, (N, 6, 3)."""
        return leg_points_world(self.traj.body_pos, self.traj.body_rot, self.pts)

    @property
    def feet_from_angles(self) -> np.ndarray:
        return self.legs_world[2]

    @cached_property
    def feet_local(self) -> np.ndarray:
        """The recorded feet in the local frame, (N, 6, 3)."""
        return self.traj.feet_local


def _violation(r: _Rows, inv: int, mask: np.ndarray, detail: str, offset: int = 0,
               kind: int = 0) -> Violation:
    """The violation of invariant ``inv`` on the rows where ``mask`` (N,) holds (some do)."""
    idx = np.flatnonzero(mask)
    return Violation(inv, int(idx[0]) + offset + r.row0, len(idx), detail, kind)


def _first(mask: np.ndarray) -> tuple[int, ...]:
    """Index of the first True of ``mask`` in C order."""
    return tuple(int(x[0]) for x in np.nonzero(mask))


def _at_first(values: np.ndarray, bad: np.ndarray) -> float:
    """The largest of ``values`` (row, ...) in the first row where ``bad`` (row,) holds: a
    detail that a part of the rows reports as the whole would."""
    return float(np.max(values[int(np.argmax(bad))]))


def _norm(x: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis (of length 3), the squares summed in order."""
    return np.sqrt(x[..., 0] * x[..., 0] + x[..., 1] * x[..., 1] + x[..., 2] * x[..., 2])


Found = Iterator[Violation]


# How far from the body centre any point of the robot can be horizontally, whatever its
# angles: the leg edges' radius, the femur and the tibia (0.49 + 0.70 + 1.43), and a
# margin [m].
_REACH = 2.7
# How far below the body centre the body prism and V1 can reach, whatever the tilt
# (sqrt(0.2^2 + 0.49^2) = 0.53) [m].
_BODY_DEPTH = 0.6


def _through_blocks(r: _Rows) -> Found:
    t = r.traj
    # Every point it checks lies no lower than the lowest foot or knee (from the recorded
    # angles, as the points checked) or the body's reach below its centre, and within
    # the body's reach around its centre: no block top above that level there, and no
    # point can be inside a block. On flat ground that is every row, for one lookup.
    knees = r.legs_world[1]
    lo = t.body_pos.min(axis=0) - _REACH
    hi = t.body_pos.max(axis=0) + _REACH
    lowest = min(float(r.feet_from_angles[..., 2].min()), float(knees[..., 2].min()),
                 lo[2] + _REACH - _BODY_DEPTH)
    if r.terrain.max_height_in(lo[0], hi[0], lo[1], hi[1]) <= lowest + BLOCK_TOL:
        return
    hit = intrusions(t.body_pos, t.body_rot, r.legs_world, r.terrain, r.geo)
    for kind, (depth, block) in enumerate([(hit.legs, hit.leg_block), (hit.body, hit.body_block)]):
        bad = depth > BLOCK_TOL  # (row, leg, segment) or (row,)
        if bad.any():
            at = _first(bad)
            what = f"leg {at[1] + 1} {SEGMENTS[at[2]]}" if kind == 0 else "the body prism"
            i, j = (int(v) for v in block[at])
            yield _violation(r, 8, bad.reshape(r.n, -1).any(axis=1), kind=kind, detail=(
                f"{what} {100 * depth[at]:.2f} cm deep in block ({i}, {j}) (top "
                f"{100 * r.terrain.block_bounds(i, j)[4]:g} cm)"))


def _rest_pose(r: _Rows) -> Found:
    t = r.traj
    # B = Rz(psi0) for the start heading psi0 (PTINTO.md sections 7 and 9).
    fault = start_fault(t.body_pos[0], t.body_rot[0], t.angles[0], t.feet_world[0],
                        t.supp[0], r.terrain, r.geo)
    if fault is not None:
        yield Violation(0, 0, 1, fault)


def _angle_ranges(r: _Rows) -> Found:
    ang, geo = r.traj.angles, r.geo
    outside = ~((ang >= np.asarray(geo.angle_min) - ANGLE_TOL)
                & (ang <= np.asarray(geo.angle_max) + ANGLE_TOL))  # (row, leg, angle)
    if outside.any():
        k, j, a = _first(outside)
        yield _violation(r, 1, outside.any(axis=(1, 2)), f"leg {j + 1} A{a + 1} = "
                         f"{np.degrees(ang[k, j, a]):.6f} deg at row {k + r.row0}")


def _direct_geometry(r: _Rows) -> Found:
    t, n = r.traj, r.n
    # Every comparison is false for NaN: non-finite numbers are a violation first.
    recorded = [t.angles, t.body_rot, t.body_pos, t.feet_world] + [
        x for x in (t.hip_act, t.knee_act, t.quat_norm) if x is not None]
    if not all(np.isfinite(x).all() for x in recorded):
        finite = np.ones(n, dtype=bool)
        for x in recorded:
            finite &= np.isfinite(x.reshape(n, -1)).all(axis=1)
        yield _violation(r, 2, ~finite, "non-finite angles, pose, feet or actuator lengths")
    err = _norm(r.feet_from_angles - t.feet_world)  # (row, leg)
    bad = (err > POS_TOL).any(axis=1)
    if bad.any():
        yield _violation(r, 2, bad, f"foot off its direct geometry by "
                         f"{_at_first(err, bad):.3e} m", kind=1)
    if t.hip_act is not None and t.knee_act is not None:
        act_err = np.maximum(np.abs(t.hip_act - r.pts.hip_actuator),
                             np.abs(t.knee_act - r.pts.knee_actuator))
        bad = (act_err > POS_TOL).any(axis=1)
        if bad.any():
            yield _violation(r, 2, bad, f"actuator length off by "
                             f"{_at_first(act_err, bad):.3e} m", kind=2)


def _supported_feet_fixed(r: _Rows) -> Found:
    t = r.traj
    if r.n < 2:
        return
    moved = _norm(t.feet_world[1:] - t.feet_world[:-1])  # (row - 1, leg)
    slip = t.supp[1:] & t.supp[:-1] & (moved > POS_TOL)
    if slip.any():
        k, j = _first(slip)
        k0 = k + r.row0
        yield _violation(r, 3, slip.any(axis=1), f"leg {j + 1} moved {moved[k, j]:.3e} m "
                         f"while supported (rows {k0}-{k0 + 1})", offset=1)


def _floor(r: _Rows) -> Found:
    feet, supp = r.traj.feet_world, r.traj.supp
    floor = r.terrain.floor(feet, r.geo.foot_half_width)
    z = feet[..., 2]
    below = z < floor - POS_TOL
    if below.any():
        k, j = _first(below)
        yield _violation(r, 4, below.any(axis=1), f"leg {j + 1} foot "
                         f"{floor[k, j] - z[k, j]:.3e} m below Floor")
    floating = supp & (np.abs(z - floor) > POS_TOL)
    if floating.any():
        k, j = _first(floating)
        yield _violation(r, 4, floating.any(axis=1), kind=1, detail=f"supported leg {j + 1} is "
                         f"{z[k, j] - floor[k, j]:+.3e} m off Floor")
    if r.terrain.restricted:  # PTINTO.md section 9: no foot on a no-foothold block
        off = supp & r.terrain.off_foothold(feet, r.geo.foot_half_width)
        if off.any():
            k, j = _first(off)
            i, jj = (int(v) for v in block_index(feet[k, j, :2]))
            yield _violation(r, 4, off.any(axis=1), kind=2, detail=(
                f"supported leg {j + 1}'s footprint at block ({i}, {jj}) lies on a block "
                "without a foothold or outside the survey"))


# A support as a six-bit code (bit j: leg j supported), and for each of the 64 codes
# whether it breaks invariant 5: fewer than three feet, or three that are not a tripod.
_LEG_BIT = 1 << np.arange(6)
_TRIPOD_CODES = {sum(1 << j for j in tri) for tri in TRIPODS}
_SUPPORT_BROKEN = np.array([c.bit_count() < 3 or (c.bit_count() == 3 and c not in _TRIPOD_CODES)
                            for c in range(64)])


def _support(r: _Rows) -> Found:
    bad = _SUPPORT_BROKEN[r.traj.supp @ _LEG_BIT]
    if bad.any():
        yield _violation(r, 5, bad, "fewer than three feet, or three that are not a tripod")


def _step_sizes(r: _Rows) -> Found:
    t = r.traj
    if r.n < 2:
        return
    dp = _norm(t.body_pos[1:] - t.body_pos[:-1])
    turn = rotation_angle(t.body_rot[:-1], t.body_rot[1:])
    feet_l = r.feet_local
    df = _norm(feet_l[1:] - feet_l[:-1])  # (row - 1, leg)
    radius = _norm(feet_l)
    reach = np.maximum(radius[:-1], radius[1:])
    too_far = df > STEP + reach * turn[:, None] + MOVE_TOL
    bad = dp > STEP + MOVE_TOL
    if bad.any():
        yield _violation(r, 6, bad, f"body moved {_at_first(dp, bad):.6f} m in one state",
                         offset=1)
    bad = turn > DEG_STEP + MOVE_TOL
    if bad.any():
        yield _violation(r, 6, bad, f"body turned {np.degrees(_at_first(turn, bad)):.4f} deg "
                         "in one state", offset=1, kind=1)
    bad = too_far.any(axis=1)
    if bad.any():
        yield _violation(r, 6, bad, f"a foot moved {_at_first(df, bad):.6f} m in the local "
                         "frame in one state", offset=1, kind=2)


def _rigid(r: _Rows) -> Found:
    t, geo = r.traj, r.geo
    rot = t.body_rot
    ortho = np.abs(np.einsum("nki,nkj->nij", rot, rot) - np.eye(3)).max(axis=(1, 2))
    # Only det's sign counts, where B is orthonormal to 1e-6 (so det = +-1 to 2e-6): by
    # cofactors along the first row.
    (b00, b01, b02), (b10, b11, b12), (b20, b21, b22) = np.moveaxis(rot, 0, -1)
    det = (b00 * (b11 * b22 - b12 * b21) + b01 * (b12 * b20 - b10 * b22)
           + b02 * (b10 * b21 - b11 * b20))
    bad = ~((ortho <= 1e-6) & (det > 0))
    if bad.any():
        yield _violation(r, 7, bad, "B not orthonormal with det +1")
    if t.quat_norm is not None:
        bad = ~(np.abs(t.quat_norm - 1.0) <= 1e-6)
        if bad.any():
            yield _violation(r, 7, bad, "body quaternion is not a unit quaternion (norm "
                             f"{_at_first(t.quat_norm, bad):.6g})", kind=1)
    # Each leg's plane is vertical through V1 at the azimuth psi: normal (-sin, cos) psi.
    v1 = r.pts.v1  # (row, leg, xyz)
    psi = np.asarray(geo.edge_azimuths) + geo.a1_sign * t.angles[..., 0]  # (row, leg)
    feet_l = r.feet_local
    off_plane = np.abs((feet_l[..., 0] - v1[..., 0]) * -np.sin(psi)
                       + (feet_l[..., 1] - v1[..., 1]) * np.cos(psi))
    bad = (off_plane > POS_TOL).any(axis=1)
    if bad.any():
        yield _violation(r, 7, bad, f"a foot lies {_at_first(off_plane, bad):.2e} m off its "
                         "leg plane", kind=2)


def _statics(number: int) -> Callable[[_Rows], Found]:
    """Section 8's check ``number`` (:mod:`ptinto_opt.statics.checks`), on a trajectory
    with its statics columns (none without them)."""

    def check(r: _Rows) -> Found:
        if not r.traj.has_statics:
            return
        rows = StaticsRows(r.traj, r.loads, r.com, r.row0, r.work_j, r.geo)
        for f in CHECKS[number].check(rows):
            yield _violation(r, number, f.mask, f.detail, kind=f.kind)

    return check


@dataclass(frozen=True)
class Invariant:
    text: str
    check: Callable[[_Rows], Found]


INVARIANTS: dict[int, Invariant] = {
    0: Invariant("first row is the start pose (the rest pose: angles 0/75/75 deg, B = "
                 "Rz(start heading), all feet supported; on a survey, section 9's)",
                 _rest_pose),
    1: Invariant("all 18 angles inside Table I", _angle_ranges),
    2: Invariant("feet, actuators and body pose agree with the direct geometry",
                 _direct_geometry),
    3: Invariant("a foot supported in two consecutive states has not moved",
                 _supported_feet_fixed),
    4: Invariant("no foot below Floor; supported feet on Floor, on footholds", _floor),
    5: Invariant("at least three feet supported; exactly three form one tripod", _support),
    6: Invariant("per state: body moves <= Step, turns <= Deg; feet move locally <= Step + "
                 "|f| turn", _step_sizes),
    7: Invariant("body rigid (B orthonormal, det +1) and each leg planar", _rigid),
    8: Invariant("no femur, tibia or body point inside a block", _through_blocks),
    **{k: Invariant(c.text, _statics(k)) for k, c in CHECKS.items()},
}


def check_trajectory(traj: Trajectory, terrain: Terrain, geo: RobotGeometry = PTINTO,
                     check_start: bool = True, first_row: int = 0,
                     skip: frozenset[int] = frozenset(), loads: Loads | None = None,
                     work_j: float | None = None) -> CheckReport:
    """Check every invariant of PTINTO.md section 5 on ``traj`` over ``terrain``
    (invariant 0, the start in the rest pose, only with ``check_start``; none in ``skip``),
    and section 8's checks (9-13) where it has statics columns, with ``loads`` (default:
    no payload, mu 0.5; the stability margin counts the payload too) and the run's work
    ``work_j`` [J] when known (check 13); rows are reported from ``first_row`` on (``traj``
    a part of a longer run)."""
    if len(traj) == 0:
        return CheckReport((Violation(0, 0, 0, "no states"),), -np.inf, 0, 0)
    rows = _Rows(traj, terrain, geo, first_row, loads, work_j)
    found = tuple(v for number, inv in INVARIANTS.items()
                  if (number or check_start) and number not in skip for v in inv.check(rows))
    margins = stability_margins(traj, geo, com=rows.com)
    k = int(np.argmin(margins))
    return CheckReport(found, float(margins[k]), k + first_row, rows.n)
