"""The invariant checker of PTINTO.md section 5, and the static stability margin.

Every trajectory either planner exports goes through :func:`check_trajectory`; the CLI's
``ptinto-opt check`` runs the same function on a CSV. Each invariant is evaluated on all
rows at once; a broken invariant is reported with its first offending row (0-based, the
CSV's ``step``).
"""

from __future__ import annotations

from collections.abc import Sequence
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


Point = Sequence[float]  # (x, y) [m]


def _hull_points(points: list[Point]) -> list[Point]:
    """Convex hull (counter-clockwise, Andrew's monotone chain) of 2-D points.

    In plain Python floats: a support polygon has at most six corners, too few for numpy
    to pay off, and the arithmetic is the same IEEE double arithmetic either way.
    """
    pts = sorted(points)
    if len(pts) <= 2:
        return pts
    return _half_hull(pts)[:-1] + _half_hull(pts[::-1])[:-1]


def _half_hull(pts: list[Point]) -> list[Point]:
    """One chain of Andrew's algorithm over sorted points: a corner is dropped while the
    turn o-a-p is not counter-clockwise (cross product <= 0; NaN keeps it)."""
    chain: list[Point] = []
    for p in pts:
        while len(chain) >= 2:
            o, a = chain[-2], chain[-1]
            cross = (a[0] - o[0]) * (p[1] - o[1]) - (a[1] - o[1]) * (p[0] - o[0])
            if not cross <= 0:
                break
            chain.pop()
        chain.append(p)
    return chain


def _hull(points: np.ndarray) -> np.ndarray:
    """Convex hull (counter-clockwise, Andrew's monotone chain) of 2-D points."""
    return np.array(_hull_points([tuple(p) for p in np.asarray(points).tolist()]))


def _edge_normals(hull: list[Point]) -> list[Point]:
    """Inward (not normalised) normal of each edge of a counter-clockwise polygon: the
    edge from corner i to corner i + 1 (the last back to the first) turned by +90 deg."""
    return [(-(b[1] - a[1]), b[0] - a[0])
            for a, b in zip(hull, hull[1:] + hull[:1], strict=True)]


def _unit_2d(x: np.ndarray, y: np.ndarray) -> None:
    """Scale the 2-D vectors (x, y) to unit length in place (x, y any equal shapes)."""
    length = np.sqrt(x * x + y * y)  # what np.linalg.norm gives for two components
    x /= length
    y /= length


def support_margin(com_xy: np.ndarray, feet_xy: np.ndarray) -> float:
    """Signed distance from ``com_xy`` to the nearest edge of the feet's hull [m].

    Positive inside the hull; with fewer than three non-collinear feet, -inf. (The
    margin of :func:`stability_margins`, for one point and one polygon.)
    """
    feet = np.asarray(feet_xy, dtype=float).reshape(-1, 2)
    return float(_margins(np.asarray(com_xy, dtype=float)[None], feet.T[:, :, None],
                          np.ones((1, len(feet)), dtype=bool))[0])


def stability_margins(traj: Trajectory, geo: RobotGeometry = PTINTO,
                      com: np.ndarray | None = None) -> np.ndarray:
    """Static stability margin of every row [m], (N,): CoM from the URDF masses.

    ``com``: the local centre of mass of every row, (N, 3), when the caller has it.
    """
    com = com_local(traj.angles, geo) if com is None else com
    return _margins(traj.body_pos + np.einsum("nij,nj->ni", traj.body_rot, com),
                    _by_component(traj.feet_world), traj.supp)


def _margins(com_w: np.ndarray, feet_c: np.ndarray, supp: np.ndarray) -> np.ndarray:
    """Static stability margin of every row [m], (N,), from the world CoM (N, 3), the
    world feet by component (3, 6, N) and the supports (N, 6)."""
    n = len(supp)
    if n == 0:
        return np.empty(0)
    # Supported feet are fixed within a section: one hull per run of equal supports.
    feet_xy = np.where(supp.T, feet_c[:2], np.inf)  # (xy, leg, row); unsupported: inf
    change = np.ones(n, dtype=bool)
    change[1:] = (feet_xy[..., 1:] != feet_xy[..., :-1]).any(axis=(0, 1))
    starts = np.flatnonzero(change).tolist()
    hulls = [_hull_points([f for f, s in zip(feet, on, strict=True) if s])
             for feet, on in zip(feet_xy[..., starts].T.tolist(), supp[starts].tolist(),
                                 strict=True)]
    # One table of every run's edges (start corner x, y; inward normal x, y), padded to
    # the most edges by repeating the first edge, which leaves the minimum unchanged. A
    # run without a polygon gets a dummy edge, and -inf at the end.
    width = max(1, *(len(h) for h in hulls))
    table = []
    for h in hulls:
        if len(h) < 3:
            table.append([(0.0, 0.0, 1.0, 0.0)] * width)
        else:
            edges = [(*a, *b) for a, b in zip(h, _edge_normals(h), strict=True)]
            table.append(edges + edges[:1] * (width - len(h)))
    edge = np.array(table).T  # (corner x, y, normal x, y; edge; run)
    _unit_2d(edge[2], edge[3])
    # Each row against its run's edges: the signed distances of its CoM along the normals.
    lengths = [b - a for a, b in zip(starts, [*starts[1:], n], strict=True)]
    e = np.repeat(edge, lengths, axis=-1)  # (4, edge, row)
    d = (com_w[:, 0] - e[0]) * e[2] + (com_w[:, 1] - e[1]) * e[3]  # (edge, row)
    # The nearest edge of each row, reduced over a contiguous last axis as before: that
    # reduction and numpy's elementwise minimum differ in the sign bit of a NaN margin.
    out = np.ascontiguousarray(d.T).min(axis=1)
    no_polygon = np.array([len(h) < 3 for h in hulls])
    if no_polygon.any():
        out[np.repeat(no_polygon, lengths)] = -np.inf
    return out


def _by_component(a: np.ndarray) -> np.ndarray:
    """(N, 6, 3) per-leg points or angles as a contiguous (3, 6, N) array.

    The checker computes on this layout: numpy then runs each elementwise operation over
    contiguous rows instead of thousands of triples (the values are the same).
    """
    return np.ascontiguousarray(a.transpose(2, 1, 0))


def _norm(x: np.ndarray) -> np.ndarray:
    """Euclidean norm over the first axis (the components): the squares summed in order,
    as ``np.linalg.norm`` sums them over a last axis."""
    return np.sqrt((x * x).sum(axis=0))


def _violation(inv: int, mask: np.ndarray, detail: str, offset: int = 0) -> Violation:
    """The violation of invariant ``inv`` on the rows where ``mask`` (N,) holds (some do)."""
    idx = np.flatnonzero(mask)
    return Violation(inv, int(idx[0]) + offset, len(idx), detail)


def _first(mask: np.ndarray) -> tuple[int, ...]:
    """Index of the first True of ``mask`` in C order."""
    return tuple(int(x[0]) for x in np.nonzero(mask))


_EYE = np.eye(3)
# Entries of B (flattened) whose products give the cofactors of its first row.
_COF = np.array([[4, 5, 3], [8, 6, 7], [5, 3, 4], [7, 8, 6]])
# A support as a six-bit code (bit j: leg j supported), and for each of the 64 codes
# whether it breaks invariant 5: fewer than three feet, or three that are not a tripod.
_LEG_BIT = 1 << np.arange(6)
_TRIPOD_CODES = {sum(1 << j for j in tri) for tri in TRIPODS}
_SUPPORT_BROKEN = np.array([c.bit_count() < 3 or (c.bit_count() == 3 and c not in _TRIPOD_CODES)
                            for c in range(64)])


def check_trajectory(traj: Trajectory, terrain: Terrain, geo: RobotGeometry = PTINTO,
                     check_start: bool = True) -> CheckReport:
    """Check every invariant of PTINTO.md section 5 on ``traj`` over ``terrain``.

    Each invariant is evaluated on all rows at once, mostly on arrays by component
    (:func:`_by_component`: first axis x/y/z or A1/A2/A3, then leg, then row); a detail
    text is only formatted when its invariant is broken.
    """
    v: list[Violation] = []
    n = len(traj)
    if n == 0:
        return CheckReport((Violation(0, 0, 0, "no states"),), -np.inf, 0, 0)
    ang = traj.angles
    rot = traj.body_rot
    pos = traj.body_pos
    feet_w = traj.feet_world
    supp = traj.supp

    # Every comparison below is false for NaN: non-finite numbers are a violation first.
    recorded = [ang, rot, pos, feet_w] + [x for x in (traj.hip_act, traj.knee_act,
                                                        traj.quat_norm) if x is not None]
    if not all(np.isfinite(x).all() for x in recorded):
        finite = np.ones(n, dtype=bool)
        for x in recorded:
            finite &= np.isfinite(x.reshape(n, -1)).all(axis=1)
        v.append(_violation(2, ~finite, "non-finite angles, pose, feet or actuator lengths"))

    # 0. rest row
    if check_start:
        rest_err = max(np.abs(ang[0] - np.asarray(geo.rest_angles)).max(),
                       np.abs(rot[0] - np.eye(3)).max())
        if not (rest_err < 1e-6 and supp[0].all()):
            v.append(Violation(0, 0, 1, "the first row is not the rest pose"))

    ang_c = _by_component(ang)  # (A1 A2 A3, leg, row)
    feet_c = _by_component(feet_w)  # (x y z, leg, row)
    pos_c = np.ascontiguousarray(pos.T)  # (x y z, row)
    rot_c = np.ascontiguousarray(rot.transpose(1, 2, 0))  # B_ij as (i, j, row)
    supp_c = np.ascontiguousarray(supp.T)  # (leg, row)

    # 7. rigid body, planar legs. (B^T B)_ij = sum over k of B_ki B_kj, summed in order.
    prod = rot_c[:, :, None, :] * rot_c[:, None, :, :]  # (k, i, j, row)
    ortho = np.abs(prod[0] + prod[1] + prod[2] - _EYE[:, :, None]).max(axis=(0, 1))
    # det B by cofactors along the first row (b[3 i + j] = B_ij). Only its sign counts,
    # and only where B is orthonormal to 1e-6, so det = +-1 to 2e-6: any way of
    # computing it (np.linalg.det before) decides the same.
    b = rot_c.reshape(9, n)
    cofactor = b[_COF[0]] * b[_COF[1]] - b[_COF[2]] * b[_COF[3]]  # B_1j x B_2j
    det = (b[:3] * cofactor).sum(axis=0)
    bad = ~((ortho <= 1e-6) & (det > 0))
    if bad.any():
        v.append(_violation(7, bad, "B not orthonormal with det +1"))
    if traj.quat_norm is not None:
        bad = ~(np.abs(traj.quat_norm - 1.0) <= 1e-6)
        if bad.any():
            v.append(_violation(7, bad, "body quaternion is not a unit quaternion (norm up "
                                f"to {np.nanmax(traj.quat_norm):.6g})"))
    pts = leg_points_local(ang, geo)
    # Feet in the local frame, B^T (F - Ol) (Trajectory.feet_local, component-major):
    # component k is the sum over i of (F - Ol)_i B_ik.
    rel = feet_c - pos_c[:, None, :]
    feet_l = (rel[0] * rot_c[0, :, None, :] + rel[1] * rot_c[1, :, None, :]
              + rel[2] * rot_c[2, :, None, :])  # (x y z, leg, row)
    # Each leg's plane is vertical through V1 at the azimuth psi: normal (-sin, cos) psi.
    v1 = pts.v1[0]  # (leg, xyz), the same in every row
    psi = np.asarray(geo.edge_azimuths)[:, None] + geo.a1_sign[:, None] * ang_c[0]
    off_plane = np.abs((feet_l[0] - v1[:, 0, None]) * -np.sin(psi)
                       + (feet_l[1] - v1[:, 1, None]) * np.cos(psi))  # (leg, row)
    bad = (off_plane > POS_TOL).any(axis=0)
    if bad.any():
        v.append(_violation(7, bad, f"a foot lies {off_plane.max():.2e} m off its leg "
                            "plane"))

    # 1. angle ranges
    lo = np.asarray(geo.angle_min) - ANGLE_TOL
    hi = np.asarray(geo.angle_max) + ANGLE_TOL
    outside = ~((ang_c >= lo[:, None, None]) & (ang_c <= hi[:, None, None]))
    if outside.any():
        bad = outside.transpose(2, 1, 0)  # (row, leg, angle)
        k, j, a = _first(bad)
        v.append(_violation(1, bad.any(axis=(1, 2)), f"leg {j + 1} A{a + 1} = "
                            f"{np.degrees(ang[k, j, a]):.6f} deg at row {k}"))

    # 2. direct geometry: F = Ol + B F_local, component i is Ol_i + sum over j of
    # B_ij F_local_j, summed in order (np.einsum, before, summed in its own order: the
    # error then differed in its last bit, 1e-15 m at most, against a tolerance of 1e-4).
    foot_c = _by_component(pts.foot)
    feet_expected = pos_c[:, None, :] + (rot_c[:, 0, None, :] * foot_c[0]
                                         + rot_c[:, 1, None, :] * foot_c[1]
                                         + rot_c[:, 2, None, :] * foot_c[2])
    err = _norm(feet_expected - feet_c)  # (leg, row)
    bad = (err > POS_TOL).any(axis=0)
    if bad.any():
        v.append(_violation(2, bad, f"foot off its direct geometry by up to {err.max():.3e}"
                            " m"))
    if traj.hip_act is not None and traj.knee_act is not None:
        act_err = np.maximum(np.abs(traj.hip_act - pts.hip_actuator),
                             np.abs(traj.knee_act - pts.knee_actuator))
        bad = (act_err > POS_TOL).any(axis=1)
        if bad.any():
            v.append(_violation(2, bad, f"actuator length off by up to {act_err.max():.3e}"
                                " m"))

    # 3. supported feet fixed
    if n > 1:
        moved = _norm(feet_c[:, :, 1:] - feet_c[:, :, :-1])  # (leg, row - 1)
        slip = supp_c[:, 1:] & supp_c[:, :-1] & (moved > POS_TOL)
        if slip.any():
            k, j = _first(slip.T)
            v.append(_violation(3, slip.any(axis=0), f"leg {j + 1} moved "
                                f"{moved[j, k]:.3e} m while supported (rows {k}-{k + 1})",
                                offset=1))

    # 4. floor
    floor = terrain.floor(feet_w, geo.foot_half_width)
    z = feet_w[..., 2]
    below = z < floor - POS_TOL
    if below.any():
        k, j = _first(below)
        v.append(_violation(4, below.any(axis=1), f"leg {j + 1} foot "
                            f"{floor[k, j] - z[k, j]:.3e} m below Floor"))
    floating = supp & (np.abs(z - floor) > POS_TOL)
    if floating.any():
        k, j = _first(floating)
        v.append(_violation(4, floating.any(axis=1), f"supported leg {j + 1} is "
                            f"{z[k, j] - floor[k, j]:+.3e} m off Floor"))

    # 5. support
    bad = _SUPPORT_BROKEN[supp @ _LEG_BIT]
    if bad.any():
        v.append(_violation(5, bad, "fewer than three feet, or three that are not a "
                            "tripod"))

    # 6. step sizes
    if n > 1:
        dp = _norm(pos_c[:, 1:] - pos_c[:, :-1])
        # The turn between rows from trace(B_k^T B_k+1), by np.einsum as before: its sum of
        # nine products is in an order of its own, kept so that the turn is unchanged.
        cos_turn = (np.einsum("nij,nij->n", rot[:-1], rot[1:]) - 1) / 2
        turn = np.arccos(np.minimum(np.maximum(cos_turn, -1), 1))  # clipped to [-1, 1]
        df = _norm(feet_l[:, :, 1:] - feet_l[:, :, :-1])  # (leg, row - 1)
        radius = _norm(feet_l)
        reach = np.maximum(radius[:, :-1], radius[:, 1:])
        too_far = df > STEP + reach * turn + MOVE_TOL
        bad = dp > STEP + MOVE_TOL
        if bad.any():
            v.append(_violation(6, bad, f"body moved up to {dp.max():.6f} m in one state",
                                offset=1))
        bad = turn > DEG_STEP + MOVE_TOL
        if bad.any():
            v.append(_violation(6, bad, "body turned up to "
                                f"{np.degrees(turn.max()):.4f} deg in one state", offset=1))
        bad = too_far.any(axis=0)
        if bad.any():
            v.append(_violation(6, bad, f"a foot moved up to {df.max():.6f} m in the local "
                                "frame in one state", offset=1))

    margins = stability_margins(traj, geo, com=com_from_points(pts, geo))
    k = int(np.argmin(margins))
    return CheckReport(tuple(sorted(v, key=lambda x: x.invariant)), float(margins[k]), k, n)
