"""The static stability margin (PTINTO.md section 5): the signed horizontal distance from
the centre of mass to the nearest edge of the supported feet's convex hull, positive inside.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ptinto_opt.robot.frames import to_world
from ptinto_opt.robot.geometry import PTINTO, RobotGeometry
from ptinto_opt.robot.model import com_local
from ptinto_opt.robot.trajectory import Trajectory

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


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Convex hull of 2-D points (k, 2), counter-clockwise, no repeated end, (m, 2);
    m < 3 when the points are fewer than three or collinear."""
    hull = _hull_points([tuple(p) for p in np.asarray(points, dtype=float).tolist()])
    return np.array(hull, dtype=float).reshape(-1, 2)


def support_margin(com_xy: np.ndarray, feet_xy: np.ndarray) -> float:
    """Signed distance from ``com_xy`` to the nearest edge of the feet's hull [m].

    Positive inside the hull; with fewer than three non-collinear feet, -inf. (The
    margin of :func:`stability_margins`, for one point and one polygon.)
    """
    feet = np.asarray(feet_xy, dtype=float).reshape(-1, 2)
    return float(_margins(np.asarray(com_xy, dtype=float)[None], feet[None],
                          np.ones((1, len(feet)), dtype=bool))[0])


def stability_margins(traj: Trajectory, geo: RobotGeometry = PTINTO,
                      com: np.ndarray | None = None) -> np.ndarray:
    """Static stability margin of every row [m], (N,): CoM from the URDF masses.

    ``com``: the local centre of mass of every row, (N, 3), when the caller has it.
    """
    com = com_local(traj.angles, geo) if com is None else com
    return _margins(to_world(traj.body_pos, traj.body_rot, com), traj.feet_world, traj.supp)


def _edge(a: Point, b: Point) -> tuple[float, float, float, float]:
    """The edge a -> b of a counter-clockwise polygon: its start corner and its unit
    inward normal (b - a turned by +90 deg)."""
    nx, ny = -(b[1] - a[1]), b[0] - a[0]
    norm = math.sqrt(nx * nx + ny * ny)
    return a[0], a[1], nx / norm, ny / norm


def _margins(com_w: np.ndarray, feet: np.ndarray, supp: np.ndarray) -> np.ndarray:
    """Static stability margin of every row [m], (N,), from the world CoM (N, 2 or 3), the
    world feet (N, k, 2 or 3) and the supports (N, k)."""
    n = len(supp)
    if n == 0:
        return np.empty(0)
    # Supported feet are fixed within a section: one hull per run of equal supports.
    feet_xy = np.where(supp[..., None], feet[..., :2], np.inf)  # unsupported: inf
    change = np.ones(n, dtype=bool)
    change[1:] = (feet_xy[1:] != feet_xy[:-1]).any(axis=(1, 2))
    starts = np.flatnonzero(change).tolist()
    hulls = [_hull_points([f for f, s in zip(row, on, strict=True) if s])
             for row, on in zip(feet_xy[starts].tolist(), supp[starts].tolist(), strict=True)]
    # One table of every run's edges (start corner x, y; inward normal x, y), padded to
    # the most edges by repeating the first edge, which leaves the minimum unchanged. A
    # run without a polygon gets a dummy edge, and -inf at the end. The inward normal of
    # the edge a -> b of a counter-clockwise polygon is b - a turned by +90 deg.
    # The normals made unit in Python floats: the same IEEE operations as numpy's on a
    # table this small, without its per-call cost.
    width = max(1, *(len(h) for h in hulls))
    table = []
    for h in hulls:
        if len(h) < 3:
            table.append([(0.0, 0.0, 1.0, 0.0)] * width)
        else:
            edges = [_edge(a, b) for a, b in zip(h, h[1:] + h[:1], strict=True)]
            table.append(edges + edges[:1] * (width - len(h)))
    edge = np.array(table)  # (run, edge, corner x y / unit normal x y)
    # Each row against its run's edges: the signed distances of its CoM along the normals.
    lengths = [b - a for a, b in zip(starts, [*starts[1:], n], strict=True)]
    e = np.repeat(edge, lengths, axis=0)  # (row, edge, 4)
    d = ((com_w[:, None, 0] - e[..., 0]) * e[..., 2]
         + (com_w[:, None, 1] - e[..., 1]) * e[..., 3])
    out = d.min(axis=1)
    no_polygon = np.array([len(h) < 3 for h in hulls])
    if no_polygon.any():
        out[np.repeat(no_polygon, lengths)] = -np.inf
    return out
