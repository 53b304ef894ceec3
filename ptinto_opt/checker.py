"""The invariant checker of PTINTO.md section 5, and the static stability margin.

Every trajectory either planner exports goes through :func:`check_trajectory`; the CLI's
``ptinto-opt check`` runs the same function on a CSV. Each invariant is evaluated on all
rows at once; a broken invariant is reported with its first offending row (0-based, the
CSV's ``step``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import DEG, DEG_STEP, PTINTO, STEP, TRIPODS, RobotGeometry, leg_points_local
from .ground import Terrain
from .model import com_from_points, com_local
from .trajectory import Trajectory

ANGLE_TOL = 1e-9 * DEG  # [rad] invariant 1
POS_TOL = 1e-4  # [m] invariants 2-4 (0.1 mm)
MOVE_TOL = 1e-6  # invariant 6 [m] and [rad]

INVARIANTS = {
    0: "first row is the rest pose (angles 0/75/75 deg, B = I, all feet supported)",
    1: "all 18 angles inside Table I",
    2: "feet, actuators and body pose agree with the direct geometry",
    3: "a foot supported in two consecutive states has not moved",
    4: "no foot below Floor; supported feet on Floor",
    5: "at least three feet supported; exactly three form one tripod",
    6: "per state: body moves <= Step, turns <= Deg; feet move locally <= Step + |f| turn",
    7: "body rigid (B orthonormal, det +1) and each leg planar",
}


@dataclass(frozen=True)
class Violation:
    invariant: int
    first_row: int
    count: int
    detail: str

    def __str__(self) -> str:
        return (f"invariant {self.invariant} ({INVARIANTS[self.invariant]}): first broken at "
                f"row {self.first_row} ({self.count} rows): {self.detail}")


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


def _hull(points: np.ndarray) -> np.ndarray:
    """Convex hull (counter-clockwise, Andrew's monotone chain) of 2-D points."""
    pts = sorted(map(tuple, points))
    if len(pts) <= 2:
        return np.array(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def _hull_edges(feet_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """Start points and inward unit normals of the hull's edges, or None if degenerate."""
    hull = _hull(feet_xy)
    if len(hull) < 3:
        return None
    edge = np.roll(hull, -1, axis=0) - hull
    # The inward normal of a counter-clockwise polygon is the edge turned by +90 deg.
    normal = np.stack([-edge[:, 1], edge[:, 0]], axis=1)
    return hull, normal / np.linalg.norm(normal, axis=1)[:, None]


def support_margin(com_xy: np.ndarray, feet_xy: np.ndarray) -> float:
    """Signed distance from ``com_xy`` to the nearest edge of the feet's hull [m].

    Positive inside the hull; with fewer than three non-collinear feet, -inf.
    """
    edges = _hull_edges(feet_xy)
    if edges is None:
        return -np.inf
    a, normal = edges
    return float(np.min(np.einsum("ij,ij->i", com_xy - a, normal)))


def stability_margins(traj: Trajectory, geo: RobotGeometry = PTINTO,
                      com: np.ndarray | None = None) -> np.ndarray:
    """Static stability margin of every row [m], (N,): CoM from the URDF masses.

    ``com``: the local centre of mass of every row, (N, 3), when the caller has it.
    """
    com = com_local(traj.angles, geo) if com is None else com
    com_w = traj.body_pos + np.einsum("nij,nj->ni", traj.body_rot, com)
    n = len(traj)
    out = np.empty(n)
    # Supported feet are fixed within a section: one hull per run of equal supports.
    feet_xy = np.where(traj.supp[..., None], traj.feet_world[..., :2], np.inf)
    change = np.ones(n, dtype=bool)
    change[1:] = np.any(feet_xy[1:] != feet_xy[:-1], axis=(1, 2))
    starts = np.flatnonzero(change)
    for a, b in zip(starts, np.append(starts[1:], n), strict=True):
        edges = _hull_edges(traj.feet_world[a][traj.supp[a], :2])
        if edges is None:
            out[a:b] = -np.inf
        else:
            d = np.einsum("kij,ij->ki", com_w[a:b, None, :2] - edges[0][None], edges[1])
            out[a:b] = d.min(axis=1)
    return out


def _first(mask: np.ndarray, offset: int = 0) -> tuple[int, int]:
    idx = np.nonzero(mask)[0]
    return int(idx[0]) + offset, len(idx)


def check_trajectory(traj: Trajectory, terrain: Terrain, geo: RobotGeometry = PTINTO,
                     check_start: bool = True) -> CheckReport:
    """Check every invariant of PTINTO.md section 5 on ``traj`` over ``terrain``."""
    v: list[Violation] = []
    n = len(traj)

    def flag(inv: int, mask: np.ndarray, detail: str, offset: int = 0) -> None:
        if np.any(mask):
            row, count = _first(mask, offset)
            v.append(Violation(inv, row, count, detail))

    if n == 0:
        return CheckReport((Violation(0, 0, 0, "no states"),), -np.inf, 0, 0)
    ang = traj.angles
    rot = traj.body_rot

    # Every comparison below is false for NaN: non-finite numbers are a violation first.
    finite = (np.isfinite(ang).all(axis=(1, 2)) & np.isfinite(rot).all(axis=(1, 2))
              & np.isfinite(traj.body_pos).all(axis=1)
              & np.isfinite(traj.feet_world).all(axis=(1, 2)))
    for extra in (traj.hip_act, traj.knee_act, traj.quat_norm):
        if extra is not None:
            finite &= np.isfinite(extra.reshape(n, -1)).all(axis=1)
    flag(2, ~finite, "non-finite angles, pose, feet or actuator lengths")

    # 0. rest row
    if check_start:
        rest_err = max(np.abs(ang[0] - np.asarray(geo.rest_angles)).max(),
                       np.abs(rot[0] - np.eye(3)).max())
        if not (rest_err < 1e-6 and traj.supp[0].all()):
            v.append(Violation(0, 0, 1, "the first row is not the rest pose"))

    # 7. rigid body, planar legs
    ortho = np.abs(np.einsum("nki,nkj->nij", rot, rot) - np.eye(3)).max(axis=(1, 2))
    det = np.linalg.det(rot)
    flag(7, ~((ortho <= 1e-6) & (det > 0)), "B not orthonormal with det +1")
    if traj.quat_norm is not None:
        flag(7, ~(np.abs(traj.quat_norm - 1.0) <= 1e-6), "body quaternion is not a unit "
             f"quaternion (norm up to {np.nanmax(traj.quat_norm):.6g})")
    pts = leg_points_local(ang, geo)
    feet_l = traj.feet_local
    psi = np.asarray(geo.edge_azimuths) + geo.a1_sign * ang[..., 0]
    normal = np.stack([-np.sin(psi), np.cos(psi)], axis=-1)
    off_plane = np.abs(np.einsum("nji,nji->nj", feet_l[..., :2] - geo.v1_local[:, :2], normal))
    flag(7, np.any(off_plane > POS_TOL, axis=1), f"a foot lies {off_plane.max():.2e} m "
         "off its leg plane")

    # 1. angle ranges
    lo = np.asarray(geo.angle_min) - ANGLE_TOL
    hi = np.asarray(geo.angle_max) + ANGLE_TOL
    bad = ~((ang >= lo) & (ang <= hi))
    if np.any(bad):
        k, j, a = (int(x[0]) for x in np.nonzero(bad))
        flag(1, np.any(bad, axis=(1, 2)),
             f"leg {j + 1} A{a + 1} = {np.degrees(ang[k, j, a]):.6f} deg at row {k}")

    # 2. direct geometry
    feet_expected = traj.body_pos[:, None, :] + np.einsum("nij,nkj->nki", rot, pts.foot)
    err = np.linalg.norm(feet_expected - traj.feet_world, axis=-1)
    flag(2, np.any(err > POS_TOL, axis=1), f"foot off its direct geometry by up to "
         f"{err.max():.3e} m")
    if traj.hip_act is not None and traj.knee_act is not None:
        act_err = np.maximum(np.abs(traj.hip_act - pts.hip_actuator),
                             np.abs(traj.knee_act - pts.knee_actuator))
        flag(2, np.any(act_err > POS_TOL, axis=1), f"actuator length off by up to "
             f"{act_err.max():.3e} m")

    # 3. supported feet fixed
    if n > 1:
        both = traj.supp[1:] & traj.supp[:-1]
        moved = np.linalg.norm(np.diff(traj.feet_world, axis=0), axis=-1)
        slip = both & (moved > POS_TOL)
        if np.any(slip):
            k, j = (int(x[0]) for x in np.nonzero(slip))
            flag(3, np.any(slip, axis=1), f"leg {j + 1} moved {moved[k, j]:.3e} m while "
                 f"supported (rows {k}-{k + 1})", offset=1)

    # 4. floor
    floor = terrain.floor(traj.feet_world, geo.foot_half_width)
    z = traj.feet_world[..., 2]
    below = z < floor - POS_TOL
    if np.any(below):
        k, j = (int(x[0]) for x in np.nonzero(below))
        flag(4, np.any(below, axis=1), f"leg {j + 1} foot {floor[k, j] - z[k, j]:.3e} m "
             "below Floor")
    floating = traj.supp & (np.abs(z - floor) > POS_TOL)
    if np.any(floating):
        k, j = (int(x[0]) for x in np.nonzero(floating))
        flag(4, np.any(floating, axis=1), f"supported leg {j + 1} is "
             f"{z[k, j] - floor[k, j]:+.3e} m off Floor")

    # 5. support
    count = traj.supp.sum(axis=1)
    tripod_ok = np.zeros(n, dtype=bool)
    for tri in TRIPODS:
        mask = np.zeros(6, dtype=bool)
        mask[list(tri)] = True
        tripod_ok |= np.all(traj.supp == mask, axis=1)
    flag(5, (count < 3) | ((count == 3) & ~tripod_ok), "fewer than three feet, or three "
         "that are not a tripod")

    # 6. step sizes
    if n > 1:
        dp = np.linalg.norm(np.diff(traj.body_pos, axis=0), axis=1)
        turn = np.arccos(np.clip((np.einsum("nij,nij->n", rot[:-1], rot[1:]) - 1) / 2, -1, 1))
        df = np.linalg.norm(np.diff(feet_l, axis=0), axis=-1)
        reach = np.maximum(np.linalg.norm(feet_l[:-1], axis=-1),
                           np.linalg.norm(feet_l[1:], axis=-1))
        too_far = df > STEP + reach * turn[:, None] + MOVE_TOL
        flag(6, dp > STEP + MOVE_TOL, f"body moved up to {dp.max():.6f} m in one state",
             offset=1)
        flag(6, turn > DEG_STEP + MOVE_TOL, f"body turned up to {np.degrees(turn.max()):.4f}"
             " deg in one state", offset=1)
        flag(6, np.any(too_far, axis=1), f"a foot moved up to {df.max():.6f} m in the local "
             "frame in one state", offset=1)

    margins = stability_margins(traj, geo, com_from_points(pts, geo))
    k = int(np.argmin(margins))
    return CheckReport(tuple(sorted(v, key=lambda x: x.invariant)), float(margins[k]), k, n)
