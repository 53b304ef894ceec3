"""Goals of PTINTO.md section 7: a line x >= X, or a point with a radius and maybe a heading.

Goals are checked at the end of each pace. Headings are in radians here; degrees only at
the CLI and in summaries.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ptinto_opt.errors import GoalError
from ptinto_opt.input_limits import shown
from ptinto_opt.terrain.ground import MAX_COORD_M, Terrain, check_coordinates, line_goal

DEFAULT_RADIUS = 0.25  # [m] section 7
MAX_HEADING_DEG = 360.0  # as the start heading's
HEADING_TOL = math.radians(5.0)  # [rad] section 7


def wrap_angle(a: float) -> float:
    """``a`` [rad] wrapped into (-pi, pi]."""
    w = math.remainder(float(a), 2.0 * math.pi)
    return math.pi if w == -math.pi else w


def half_turn_error(target: float, yaw: float) -> float:
    """target - yaw wrapped to [-pi/2, pi/2) [rad]: the footprint is the same turned by
    a half turn, so a route heading is held either way round."""
    return (target - yaw + math.pi / 2) % math.pi - math.pi / 2


@dataclass(frozen=True)
class Goal:
    """A goal: ``y`` None is the line x >= ``x``; else the point (x, y), reached within
    ``radius`` [m] and, with a ``heading`` [rad], within 5 deg of it."""

    x: float
    y: float | None = None
    radius: float = DEFAULT_RADIUS
    heading: float | None = None

    @property
    def is_line(self) -> bool:
        return self.y is None

    @property
    def point(self) -> np.ndarray:
        if self.y is None:
            raise ValueError("a line goal has no point")
        return np.array([self.x, self.y])

    def distance(self, xy) -> float:
        """How far the body centre ``xy`` [m] is from the goal's region [m] (0 inside)."""
        if self.y is None:
            return max(0.0, self.x - float(xy[0]))
        return max(0.0, math.hypot(float(xy[0]) - self.x, float(xy[1]) - self.y) - self.radius)

    def heading_error(self, heading: float) -> float:
        """|heading - goal heading| wrapped [rad]; 0 without a goal heading."""
        return 0.0 if self.heading is None else abs(wrap_angle(heading - self.heading))

    def reached(self, xy, heading: float = 0.0) -> bool:
        if self.y is None:
            return float(xy[0]) >= self.x
        return (self.distance(xy) <= 0.0
                and self.heading_error(heading) <= HEADING_TOL)

    def record(self, start_xy) -> dict:
        """The summary's ``goal`` field of a run from ``start_xy`` (degrees for the
        heading, as summaries give it)."""
        return {"x_m": self.x, "y_m": self.y, "radius_m": self.radius,
                "heading_deg": None if self.heading is None else math.degrees(self.heading),
                "start_xy": [float(v) for v in start_xy]}

    def describe(self) -> str:
        if self.y is None:
            return f"x >= {self.x:.3f} m"
        out = f"({self.x:.3f} m, {self.y:.3f} m) within {100 * self.radius:g} cm"
        if self.heading is not None:
            out += f", heading {shown(math.degrees(self.heading))} deg"
        return out


def make_goal(terrain: Terrain, start_xy: tuple[float, float], x: float | None = None,
              y: float | None = None, radius: float | None = None,
              heading_deg: float | None = None) -> Goal:
    """The goal of a run from ``start_xy`` (section 7), or GoalError: a heading without a
    point, a y without an x, a radius without a point or not positive, non-finite values
    or values beyond the coordinate limit, a line goal at or behind the start."""
    if y is not None and x is None:
        raise GoalError("a goal y needs a goal x (--goal-x-m) as well")
    if y is None:
        if heading_deg is not None:
            raise GoalError("a goal heading needs a goal point (--goal-x-m and --goal-y-m)")
        if radius is not None:
            raise GoalError("a goal radius needs a goal point (--goal-x-m and --goal-y-m)")
        return Goal(line_goal(terrain, start_xy, x))
    check_coordinates(start_xy, "start", GoalError)
    gx, gy = check_coordinates((x, y), "goal point", GoalError)
    r = DEFAULT_RADIUS if radius is None else float(radius)
    if not (math.isfinite(r) and 0.0 < r <= MAX_COORD_M):
        raise GoalError(f"goal radius {r:g} m must be positive and at most "
                        f"{MAX_COORD_M:g} m")
    h = None
    if heading_deg is not None:
        hd = float(heading_deg)
        if not (math.isfinite(hd) and abs(hd) <= MAX_HEADING_DEG):
            raise GoalError(f"goal heading {shown(hd)} deg must be within "
                            f"+-{MAX_HEADING_DEG:g} deg")
        h = wrap_angle(math.radians(hd))
    return Goal(gx, gy, r, h)

