"""Where the robot fits (PTINTO.md section 11): its horizontal footprint and its widths,
computed from the model of :mod:`ptinto_opt.robot.geometry`.

- :func:`rest_extent`: the rest pose's bounding box of body, knees and foot centres.
- :func:`width_bound`: a guaranteed lower bound of the robot's extent along a body-frame
  direction over every posture of Table I, from the body prism's corners and the knees
  (each knee's range along the direction is exact, in closed form).
- :func:`smallest_width`: the least of :func:`width_bound` over every direction that is
  horizontal in the world when the body is tilted by at most a given angle.
- :func:`route_footprint`: the convex polygon (local xy) routes keep clear of what the
  robot can neither stand on nor step over.

Lengths in m, angles in rad.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ptinto_opt.robot.geometry import PTINTO, RobotGeometry, leg_points_local, rest_angles


def _sin_max(p: np.ndarray, q: np.ndarray, x0: float, x1: float) -> np.ndarray:
    """max of p sin x + q cos x over x in [x0, x1] (x1 - x0 < 2 pi), elementwise."""
    ends = np.maximum(p * math.sin(x0) + q * math.cos(x0), p * math.sin(x1) + q * math.cos(x1))
    inside = np.mod(np.arctan2(p, q) - x0, 2 * np.pi) <= x1 - x0
    return np.where(inside, np.hypot(p, q), ends)


def body_corners(geo: RobotGeometry = PTINTO) -> np.ndarray:
    """The body prism's 12 corners (the leg edges' ends), local, (12, 3) [m]."""
    az = np.asarray(geo.edge_azimuths)
    top = np.stack([geo.edge_radius * np.cos(az), geo.edge_radius * np.sin(az),
                    np.full(6, geo.body_half_height)], axis=1)
    bottom = top.copy()
    bottom[:, 2] = -geo.body_half_height
    return np.concatenate([top, bottom])


def knee_range(d: np.ndarray, geo: RobotGeometry = PTINTO) -> tuple[np.ndarray, np.ndarray]:
    """The exact range [lo, hi] of d . K over each leg's knees K (Table I), for body-frame
    unit vectors d (..., 3); each (..., 6) [m].

    K = V1 + L1 (sin A2 e(psi), cos A2) with psi = az + s A1: d . K is linear in
    c = d_xy . e(psi), whose range over the A1 arc is exact, and for fixed c a sinusoid
    of A2, whose range over [A2min, A2max] is exact.
    """
    d = np.asarray(d, dtype=float)
    flat = d.reshape(-1, 3)
    az = np.asarray(geo.edge_azimuths)
    lim = np.array([geo.angle_min[0], geo.angle_max[0]])
    a2lo, a2hi = geo.angle_min[1], geo.angle_max[1]
    v1 = geo.v1_local
    lo = np.empty((len(flat), 6))
    hi = np.empty((len(flat), 6))
    dz = geo.femur * flat[:, 2]
    for j in range(6):
        p0, p1 = np.sort(az[j] + geo.a1_sign[j] * lim)
        c_hi = _sin_max(flat[:, 1], flat[:, 0], p0, p1)
        c_lo = -_sin_max(-flat[:, 1], -flat[:, 0], p0, p1)
        base = flat @ v1[j]
        hi[:, j] = base + np.maximum(_sin_max(geo.femur * c_hi, dz, a2lo, a2hi),
                                     _sin_max(geo.femur * c_lo, dz, a2lo, a2hi))
        lo[:, j] = base - np.maximum(_sin_max(-geo.femur * c_hi, -dz, a2lo, a2hi),
                                     _sin_max(-geo.femur * c_lo, -dz, a2lo, a2hi))
    shape = d.shape[:-1] + (6,)
    return lo.reshape(shape), hi.reshape(shape)


def width_bound(d: np.ndarray, geo: RobotGeometry = PTINTO) -> np.ndarray:
    """A lower bound of the robot's extent [m] along body-frame unit vectors d (..., 3)
    over every posture: the largest least value of d . p over its points (the body's
    corners and the six knees, each over its range) less the smallest greatest one."""
    lo, hi = knee_range(d, geo)
    corners = np.asarray(d, dtype=float) @ body_corners(geo).T
    top = np.maximum(lo.max(axis=-1), corners.max(axis=-1))
    bottom = np.minimum(hi.min(axis=-1), corners.min(axis=-1))
    return top - bottom


def knee_radius(geo: RobotGeometry = PTINTO) -> float:
    """A bound of any knee's (and body corner's) distance from the body centre [m]:
    |V1| + L1 for the knees."""
    v1 = float(np.linalg.norm(geo.v1_local[0]))
    corner = float(np.linalg.norm(body_corners(geo)[0]))
    return max(v1 + geo.femur, corner)


@lru_cache(maxsize=16)
def smallest_width(max_tilt: float = 0.0, geo: RobotGeometry = PTINTO,
                   samples: int = 1440) -> float:
    """A guaranteed lower bound [m] of the robot's horizontal extent along any horizontal
    direction, over every posture of Table I and every body tilt of at most ``max_tilt``.

    A world-horizontal direction is, in the body frame, a unit d with |d_z| <=
    sin(max_tilt). :func:`width_bound` is taken over ``samples`` azimuths times the
    elevations of that band (at the same spacing), less its Lipschitz slack: the bound
    changes by at most 2 rho |d - d'| (rho: :func:`knee_radius`), and every d lies within
    a chord of h / sqrt(2) of a sample, h the spacing.
    """
    step = 2 * math.pi / samples
    phi = np.arange(samples) * step
    top = min(max(0.0, max_tilt), math.pi / 2)
    beta = np.linspace(-top, top, max(1, math.ceil(2 * top / step)) + 1)
    h = max(step, float(beta[1] - beta[0]) if len(beta) > 1 else 0.0)
    pp, bb = np.meshgrid(phi, beta, indexing="ij")
    d = np.stack([np.cos(bb) * np.cos(pp), np.cos(bb) * np.sin(pp), np.sin(bb)], axis=-1)
    w = width_bound(d, geo)
    return float(w.min() - 2 * knee_radius(geo) * h / math.sqrt(2))


def level_widths(geo: RobotGeometry = PTINTO) -> tuple[float, float]:
    """The level body's least extents [m] across its local x and across its local y over
    every posture (:func:`width_bound` along (1, 0, 0) and (0, 1, 0))."""
    w = width_bound(np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]), geo)
    return float(w[0]), float(w[1])


def rest_points(geo: RobotGeometry = PTINTO) -> np.ndarray:
    """The rest pose's body corners, knees and foot centres, local, (24, 3) [m]."""
    pts = leg_points_local(rest_angles(geo), geo)
    return np.concatenate([body_corners(geo), pts.knee, pts.foot])


def rest_extent(geo: RobotGeometry = PTINTO) -> tuple[float, float]:
    """The rest pose's extent [m] along local x and local y (PTINTO.md section 1)."""
    p = rest_points(geo)
    return float(np.ptp(p[:, 0])), float(np.ptp(p[:, 1]))


def _hull(pts: np.ndarray) -> np.ndarray:
    """Convex hull of 2-D points, counter-clockwise, (m, 2) (monotone chain)."""
    p = sorted(map(tuple, np.round(pts, 12)))

    def half(seq):
        out: list = []
        for q in seq:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (q[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (q[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(q)
        return out

    lower, upper = half(p), half(reversed(p))
    return np.array(lower[:-1] + upper[:-1])


def route_footprint(margin: float, geo: RobotGeometry = PTINTO, sides: int = 16
                    ) -> np.ndarray:
    """The convex polygon (local xy, counter-clockwise, (m, 2) [m]) a route keeps clear:
    the rest pose's body corners, knees and footprints (the foot squares), grown by
    ``margin`` (a circumscribed ``sides``-gon round each corner, so at least ``margin``).
    """
    p = rest_points(geo)[:, :2]
    hw = geo.foot_half_width
    feet = p[-6:]
    squares = [feet + np.array([sx * hw, sy * hw]) for sx in (-1, 1) for sy in (-1, 1)]
    base = _hull(np.concatenate([p, *squares]))
    if margin <= 0.0:
        return base
    a = (np.arange(sides) + 0.5) * (2 * np.pi / sides)
    ring = (margin / math.cos(math.pi / sides)) * np.stack([np.cos(a), np.sin(a)], axis=1)
    return _hull((base[:, None, :] + ring[None, :, :]).reshape(-1, 2))
